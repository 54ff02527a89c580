//! Sample support of polygon vertices: how many samples lie within a radius of each vertex.
//!
//! A hull can have as many vertices as there are samples (a slow sweep along the edge of the
//! reach puts nearly every sample on the hull), and then each sample lies near hundreds of
//! vertices, so counting pair by pair is quadratic. Here the work is a grid of cells over
//! [-1, 1]² and runs of consecutive vertices:
//!
//! - the samples are sorted into their cells once (`Placed`), for every polygon counted against
//!   them, leaving out those in a disk that is clear of every vertex's reach (`Clear`: where a
//!   recording spends most of its time, well inside the reach);
//! - per occupied cell, the vertices within the radius of some point of the cell, as runs of
//!   consecutive indices;
//! - a run whose vertices are within the radius of every point of the cell counts the cell's
//!   samples at the end (one difference-array update per run);
//! - the vertices of short runs whose disk edge crosses the cell are tested one by one against
//!   the cell's samples. Longer runs are cut where the distance from the cell to the vertices
//!   may stop being monotone along the run: the squared distance to consecutive vertices
//!   differs by a linear function of the sample, so its sign over the cell is decided at the
//!   cell's corners. Along a monotone run the vertices within the radius are a prefix or a
//!   suffix, found by bisection. Runs that are not monotone (near the foot of a dense rim,
//!   hundreds of vertices) are mostly valleys, the distance falling to the sample's foot and
//!   rising after it for every point of the cell (decided at the corners too): the foot and
//!   both ends are found by bisection. The rest are searched through bounding boxes of aligned
//!   blocks of vertices.
//!
//! Counts are exact: every decision is the same `dx² + dy² <= r²` a single pair gets, or a bound
//! with room far beyond rounding. Cells and vertices are prepared only where samples are, and a
//! polygon visits only the cells its vertices reach, so the work is linear in the samples (a
//! bisection per crossing run) whatever the hull's shape.

use crate::hull::P2;

/// Cells per radius: finer cells leave fewer vertices whose disk edge crosses a cell.
const CELLS_PER_RADIUS: f64 = 2.0;

/// Relative margin on the cell classification, far beyond the rounding of a squared distance:
/// a cell counts as wholly inside (or outside) a disk only when it is so with room to spare.
const MARGIN: f64 = 1e-12;

/// Least difference of squared distances (over a cell) that counts as monotone: far beyond the
/// rounding of the squared distances (below 1e-14 for points in [-1, 1]²), so the computed
/// distances are strictly monotone along a run whenever the exact ones are by this much.
const MONOTONE: f64 = 1e-12;

/// The square grid over [-1, 1]² that support is counted on (points outside are clamped into
/// the border cells, so every point must lie in [-1, 1]²).
#[derive(Clone, Debug)]
pub struct SupportGrid {
    radius: f64,
    per_cell: f64,
    side: usize,
    /// Bounds of each row (and column) of cells, widened well past the rounding of `index`.
    bounds: Vec<(f64, f64)>,
}

impl SupportGrid {
    pub fn new(radius: f64) -> Self {
        let cell = radius / CELLS_PER_RADIUS;
        let side = (2.0 / cell).ceil().max(1.0) as usize;
        let bounds = (0..side)
            .map(|i| {
                (
                    i as f64 * cell - 1.0 - 1e-9,
                    (i + 1) as f64 * cell - 1.0 + 1e-9,
                )
            })
            .collect();
        SupportGrid {
            radius,
            per_cell: 1.0 / cell,
            side,
            bounds,
        }
    }

    pub fn cells(&self) -> usize {
        self.side * self.side
    }

    /// Cell index along one axis (clamped into the grid).
    #[inline]
    fn index(&self, v: f64) -> usize {
        // Clamped as a float, which the cast's own saturation folds in, so a value left of the
        // grid (a disk's reach past -1) gives cell 0; through i32 (one instruction on x86-64,
        // where a cast to usize is a dozen).
        let last = (self.side - 1) as f64;
        (((v + 1.0) * self.per_cell).max(0.0).min(last) as i32) as usize
    }

    #[inline]
    pub fn cell(&self, p: P2) -> usize {
        self.index(p[0]) * self.side + self.index(p[1])
    }

    /// The points sorted into their cells, except those in `clear` (which count toward no
    /// vertex of the polygons it was made for).
    pub fn place(&self, points: &[P2], clear: &Clear) -> Placed {
        // One short loop a step (each keeps its values in registers, the cells' in vectors).
        let mut kept = Vec::with_capacity(points.len());
        kept.extend(points.iter().filter(|&&p| !clear.holds(p)));
        let cells: Vec<u32> = kept.iter().map(|&p| self.cell(p) as u32).collect();
        Placed {
            samples: CellLists::group(self.cells(), &cells, &kept),
        }
    }

    /// The first row (or column) of cells that disks around [q0, q1] reach along one axis,
    /// how many, and the squared nearest and farthest distances from [q0, q1] to each.
    #[inline]
    fn reach(&self, q0: f64, q1: f64) -> (usize, usize, [(f64, f64); REACHED]) {
        let (from, to) = (self.index(q0 - self.radius), self.index(q1 + self.radius));
        let mut out = [(0.0, 0.0); REACHED];
        let rows = (to - from + 1).min(REACHED);
        for (o, &(lo, hi)) in out.iter_mut().zip(&self.bounds[from..from + rows]) {
            let near = (lo - q1).max(q0 - hi).max(0.0);
            let far = (q1 - lo).abs().max((q0 - hi).abs());
            *o = (near * near, far * far);
        }
        (from, rows, out)
    }
}

/// A disk farther than the radius from every vertex of some polygons, found in a few
/// instructions a sample: samples there count toward none of those vertices, and most samples of
/// a recording lie there (a person rests and moves well inside their reach).
#[derive(Clone, Copy, Debug)]
pub struct Clear {
    centre: P2,
    /// Squared radius of the disk (negative when there is none).
    r2: f64,
}

/// Room left between the clear disk and the vertices' disks, far beyond the rounding of any
/// distance in [-1, 1]², so a sample in the disk is beyond the radius as computed too.
const CLEAR_ROOM: f64 = 1e-9;

impl Clear {
    /// The disk around the vertices' mean, out to `radius` short of the nearest vertex.
    pub fn new(radius: f64, polygons: &[&[P2]]) -> Self {
        let vertices = || polygons.iter().flat_map(|p| p.iter());
        let n = vertices().count() as f64;
        let sum = vertices().fold([0.0, 0.0], |s, v| [s[0] + v[0], s[1] + v[1]]);
        let centre = [sum[0] / n, sum[1] / n];
        let nearest = vertices()
            .map(|v| (v[0] - centre[0]).hypot(v[1] - centre[1]))
            .fold(f64::INFINITY, f64::min);
        let reach = nearest - radius - CLEAR_ROOM;
        // No vertices (or a NaN among them, or too near): nothing is clear.
        let r2 = if n > 0.0 && reach > 0.0 {
            reach * reach
        } else {
            -1.0
        };
        Clear { centre, r2 }
    }

    #[inline]
    fn holds(&self, p: P2) -> bool {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        dx * dx + dy * dy < self.r2
    }
}

/// Samples sorted into the cells of a grid (in their order within a cell), once for every
/// polygon counted against them (a bin's hull and the pooled one): a polygon visits only the
/// cells its vertices reach.
#[derive(Clone, Debug)]
pub struct Placed {
    samples: CellLists<P2>,
}

/// Whether each cell holds any of the placed samples, so a vertex visits only the occupied cells
/// near it (for several sets, their union, found once).
fn occupied<'a>(cells: usize, placed: &'a [Placed]) -> impl Fn(usize) -> bool + 'a {
    let union = (placed.len() != 1).then(|| {
        let mut union = vec![false; cells];
        for p in placed {
            let starts = p.samples.starts.windows(2);
            union
                .iter_mut()
                .zip(starts)
                .for_each(|(o, w)| *o |= w[1] > w[0]);
        }
        union
    });
    move |c| match &union {
        Some(union) => union[c],
        None => !placed[0].samples.of(c).is_empty(),
    }
}

/// Rows of cells the disks of a block can reach along one axis: 2·CELLS_PER_RADIUS + 1, one
/// more where the disks' ends round into the next row, one more for the block's width.
const REACHED: usize = 2 * CELLS_PER_RADIUS as usize + 3;

/// A block of consecutive vertices is at most this many, within BLOCK_SPAN of a cell side.
const BLOCK: usize = 32;
const BLOCK_SPAN: f64 = 0.25;

/// How the squared distance from a cell's points changes along a run of vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Order {
    /// Not known to be monotone: test vertex by vertex.
    Each,
    Rising,
    Falling,
    /// Falls then rises along the run, for every point of the cell (see `Valleys`).
    Valley,
}

/// Vertices lo..hi whose disk edge may cross a cell.
#[derive(Clone, Copy, Debug)]
struct Piece {
    lo: u32,
    hi: u32,
    order: Order,
    /// Where the near vertices ended (or began) for the last sample: consecutive samples of a
    /// recording are close, so the search starts there. A valley keeps three (`Valley`).
    last: [u32; 3],
}

/// Pieces this short cost less tested vertex by vertex than searched, whatever their order.
const SHORT: usize = 8;

/// No run or piece (an index no vertex has).
const NONE: u32 = u32::MAX;

impl Piece {
    fn none() -> Self {
        Piece::single(NONE)
    }

    fn single(v: u32) -> Self {
        Piece {
            lo: v,
            hi: v.saturating_add(1),
            order: Order::Each,
            last: [v; 3],
        }
    }
}

/// Per-cell lists: cell c holds `items[starts[c]..starts[c + 1]]`.
#[derive(Clone, Debug)]
struct CellLists<T> {
    starts: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy> CellLists<T> {
    /// Item i in cell `keys[i]` (keys in any order), each cell's items in their order.
    fn group(cells: usize, keys: &[u32], items: &[T]) -> Self {
        let mut starts = vec![0u32; cells + 1];
        keys.iter().for_each(|&c| starts[c as usize + 1] += 1);
        let mut sum = 0;
        for start in &mut starts {
            sum += *start;
            *start = sum;
        }
        let mut fill = starts.clone();
        // Every place is written once below; the first item stands in until then.
        let mut sorted = items.first().map_or(Vec::new(), |&f| vec![f; items.len()]);
        for (&c, &item) in keys.iter().zip(items) {
            sorted[fill[c as usize] as usize] = item;
            fill[c as usize] += 1;
        }
        CellLists {
            starts,
            items: sorted,
        }
    }

    /// From (cell, item) pairs.
    fn group_pairs(cells: usize, pairs: &[(u32, T)]) -> Self {
        let (keys, items): (Vec<u32>, Vec<T>) = pairs.iter().copied().unzip();
        CellLists::group(cells, &keys, &items)
    }

    #[inline]
    fn range(&self, c: usize) -> std::ops::Range<usize> {
        self.starts[c] as usize..self.starts[c + 1] as usize
    }

    #[inline]
    fn of(&self, c: usize) -> &[T] {
        &self.items[self.range(c)]
    }
}

/// Counts, for every vertex of a polygon, the samples within the grid's radius of it: built
/// for the cells the placed samples occupy, fed them with `add_placed`, read with `counts`.
#[derive(Clone, Debug)]
struct SupportCounter {
    vertices: Vec<P2>,
    r2: f64,
    /// Runs within the radius of every point of a cell (cell, run), counted in `counts`.
    inside: Vec<(u32, (u32, u32))>,
    /// The cells some vertex reaches, by slot, and the runs whose disk edge crosses each:
    /// structures the size of the cells the polygon reaches, not of the grid.
    cells: Vec<u32>,
    crossing: CellLists<Piece>,
    /// The vertices of the short crossing runs (SHORT), with their index, tested one by one
    /// straight from this list, and how many samples each of them was near.
    singles: CellLists<(P2, u32)>,
    near: Vec<u32>,
    /// Bounding boxes of aligned blocks of consecutive vertices, for the pieces whose order
    /// is not known.
    boxes: ChainBoxes,
    valleys: Valleys,
    /// Difference array over vertex indices: the running sum is the count.
    diff: Vec<i64>,
    /// Squared distances computed one by one, to vertices or boxes (the work `add_placed`
    /// does beyond the runs wholly within reach).
    distance_tests: u64,
}

impl SupportCounter {
    /// Prepares the cells that the placed samples occupy.
    fn new(vertices: &[P2], grid: &SupportGrid, placed: &[Placed]) -> Self {
        let r2 = grid.radius * grid.radius;
        let cells = grid.cells();
        let occupied = occupied(cells, placed);
        let centres: Vec<f64> = grid.bounds.iter().map(|b| 0.5 * (b.0 + b.1)).collect();
        let half = 0.5 * (grid.bounds[0].1 - grid.bounds[0].0);
        // Vertices arrive in order, so each cell's runs grow at their end: the open run and
        // piece of every cell, and those already closed (with their cell). Room for a typical
        // polygon's from the start.
        let mut b = Builder {
            slot: vec![NONE; cells],
            cells: Vec::with_capacity(256),
            open_run: Vec::with_capacity(256),
            open_piece: Vec::with_capacity(256),
            runs: Vec::with_capacity(256),
            pieces: Vec::with_capacity(256),
        };
        // Blocks of consecutive vertices that lie close together (a dense chain) are placed in
        // a cell at once when the cell is wholly within reach of all of them, or wholly out of
        // reach, or the distance is monotone over the cell along the whole block; otherwise,
        // and for lone vertices, vertex by vertex.
        let span = BLOCK_SPAN / grid.per_cell;
        let mut lo = 0;
        while lo < vertices.len() {
            let (mut min, mut max) = (vertices[lo], vertices[lo]);
            let mut hi = lo + 1;
            while hi < vertices.len() && hi - lo < BLOCK {
                let q = vertices[hi];
                let (a, z) = (
                    [min[0].min(q[0]), min[1].min(q[1])],
                    [max[0].max(q[0]), max[1].max(q[1])],
                );
                if z[0] - a[0] > span || z[1] - a[1] > span {
                    break;
                }
                (min, max) = (a, z);
                hi += 1;
            }
            let (x0, nxs, xs) = grid.reach(min[0], max[0]);
            let (y0, nys, ys) = grid.reach(min[1], max[1]);
            for (x, &(nx, fx)) in xs[..nxs].iter().enumerate() {
                let row = x0 + x;
                for (y, &(ny, fy)) in ys[..nys].iter().enumerate() {
                    let c = row * grid.side + y0 + y;
                    if !occupied(c) {
                        continue;
                    }
                    if fx + fy <= r2 * (1.0 - MARGIN) {
                        let s = b.slot_of(c);
                        b.inside(s, lo as u32, hi as u32);
                    } else if nx + ny <= r2 * (1.0 + MARGIN) {
                        let cell = Cell {
                            slot: b.slot_of(c),
                            bounds: [grid.bounds[row], grid.bounds[y0 + y]],
                            centre: [centres[row], centres[y0 + y]],
                            half,
                        };
                        b.crossing_block(vertices, lo, hi, &cell, r2);
                    }
                }
            }
            lo = hi;
        }
        let Builder {
            cells,
            open_run,
            open_piece,
            mut runs,
            mut pieces,
            ..
        } = b;
        for (s, &c) in cells.iter().enumerate() {
            if open_run[s].1 != NONE {
                runs.push((c, open_run[s]));
            }
            if open_piece[s].hi != NONE {
                pieces.push((s as u32, open_piece[s]));
            }
        }
        let (short, long): (Vec<_>, Vec<_>) = pieces
            .into_iter()
            .partition(|(_, p)| (p.hi - p.lo) as usize <= SHORT);
        let singles: Vec<(u32, (P2, u32))> = short
            .iter()
            .flat_map(|&(s, p)| (p.lo..p.hi).map(move |v| (s, (vertices[v as usize], v))))
            .collect();
        let mut pieces = long;
        let valleys = Valleys::new(vertices, grid, &cells, &mut pieces);
        SupportCounter {
            vertices: vertices.to_vec(),
            r2,
            inside: runs,
            crossing: CellLists::group_pairs(cells.len(), &pieces),
            singles: CellLists::group_pairs(cells.len(), &singles),
            cells,
            near: vec![0; vertices.len()],
            boxes: ChainBoxes::new(vertices),
            valleys,
            diff: vec![0; vertices.len() + 1],
            distance_tests: 0,
        }
    }

    /// Counts the placed samples toward the vertices whose disk edge crosses their cell, cell
    /// by cell; the cells' wholly-inside runs count them in `counts`.
    fn add_placed(&mut self, placed: &Placed) {
        for s in 0..self.cells.len() {
            let points = placed.samples.of(self.cells[s] as usize);
            for &(q, v) in self.singles.of(s) {
                let near = points.iter().filter(|p| {
                    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
                    dx * dx + dy * dy <= self.r2
                });
                self.near[v as usize] += near.count() as u32;
            }
            self.distance_tests += (self.singles.range(s).len() * points.len()) as u64;
            for k in self.crossing.range(s) {
                for &p in points {
                    match self.crossing.items[k].order {
                        Order::Rising | Order::Falling => self.count_monotone(p, k),
                        Order::Valley | Order::Each => self.count_unordered(p, k),
                    }
                }
            }
        }
    }

    /// A monotone piece: the near vertices are a prefix (rising distance) or a suffix (falling),
    /// found from where they ended (or began) for the last sample.
    #[inline]
    fn count_monotone(&mut self, p: P2, k: usize) {
        let piece = &mut self.crossing.items[k];
        let (lo, hi) = (piece.lo as usize, piece.hi as usize);
        let (run, r2) = (&self.vertices[lo..hi], self.r2);
        let falling = piece.order == Order::Falling;
        // True before the boundary, false from it on.
        let before = |v: usize| {
            let (dx, dy) = (p[0] - run[v][0], p[1] - run[v][1]);
            (dx * dx + dy * dy <= r2) != falling
        };
        let (at, tests) = first_false(run.len(), piece.last[0] as usize - lo, before);
        piece.last[0] = (lo + at) as u32;
        self.distance_tests += tests;
        let (from, to) = if falling {
            (lo + at, hi)
        } else {
            (lo, lo + at)
        };
        if from < to {
            self.diff[from] += 1;
            self.diff[to] -= 1;
        }
    }

    /// A piece without an order: a valley, or searched through the boxes.
    fn count_unordered(&mut self, p: P2, k: usize) {
        let piece = self.crossing.items[k];
        let (lo, hi) = (piece.lo as usize, piece.hi as usize);
        let (vertices, r2) = (&self.vertices, self.r2);
        let tests = if piece.order == Order::Valley {
            let mut last = piece.last;
            let tests = self
                .valleys
                .count(&vertices[lo..hi], lo, p, r2, &mut last, &mut self.diff);
            self.crossing.items[k].last = last;
            tests
        } else {
            let level = self.boxes.levels_within(hi - lo);
            self.boxes
                .count_near(vertices, p, r2, lo, hi, level, &mut self.diff)
        };
        self.distance_tests += tests;
    }

    /// The count for each vertex, in vertex order; `placed` as given to `new`, once added.
    fn counts(&self, placed: &[Placed]) -> Vec<usize> {
        let mut diff = self.diff.clone();
        for &(c, (lo, hi)) in &self.inside {
            let h: usize = placed.iter().map(|p| p.samples.of(c as usize).len()).sum();
            let h = h as i64;
            diff[lo as usize] += h;
            diff[hi as usize] -= h;
        }
        let mut run = 0i64;
        diff[..self.vertices.len()]
            .iter()
            .zip(&self.near)
            .map(|(d, &near)| {
                run += d;
                run as usize + near as usize
            })
            .collect()
    }
}

/// Vertices per block at the finest level of `ChainBoxes`, and the factor between levels
/// (a power of two, so a block index is a shift).
const FAN_BITS: u32 = 3;
const FAN: usize = 1 << FAN_BITS;

/// Bounding boxes of aligned blocks of FAN, FAN², … consecutive vertices. A piece whose
/// distance to a cell is not monotone (near the foot of a dense chain, it can hold hundreds of
/// vertices) is searched through them: a block wholly out of or within reach of the sample is
/// decided at once, the others are opened, so the work is logarithmic in the piece's length
/// where the disk edge meets the chain and nothing elsewhere.
#[derive(Clone, Debug)]
struct ChainBoxes {
    /// levels[l][b]: [min x, min y, max x, max y] of vertices b·FAN^(l+1) .. (b + 1)·FAN^(l+1).
    levels: Vec<Vec<[f64; 4]>>,
}

impl ChainBoxes {
    fn new(vertices: &[P2]) -> Self {
        let points: Vec<[f64; 4]> = vertices.iter().map(|v| [v[0], v[1], v[0], v[1]]).collect();
        let mut levels: Vec<Vec<[f64; 4]>> = Vec::new();
        loop {
            let below = levels.last().unwrap_or(&points);
            if below.len() <= FAN {
                break;
            }
            let level: Vec<[f64; 4]> = below
                .chunks(FAN)
                .map(|c| {
                    c.iter().fold(c[0], |a, b| {
                        [
                            a[0].min(b[0]),
                            a[1].min(b[1]),
                            a[2].max(b[2]),
                            a[3].max(b[3]),
                        ]
                    })
                })
                .collect();
            levels.push(level);
        }
        ChainBoxes { levels }
    }

    /// How many levels a range of `len` vertices can use: those whose blocks fit in it.
    fn levels_within(&self, len: usize) -> usize {
        let (mut levels, mut size) = (0, FAN);
        while levels < self.levels.len() && size <= len {
            levels += 1;
            size *= FAN;
        }
        levels
    }

    /// Adds one to `diff` over every vertex of lo..hi within sqrt(r2) of p, through the first
    /// `levels` levels of boxes; returns the distances computed. A box is decided at once only
    /// with room (MARGIN) to spare, so every vertex gets the answer its own distance gives.
    #[allow(clippy::too_many_arguments)]
    fn count_near(
        &self,
        vertices: &[P2],
        p: P2,
        r2: f64,
        lo: usize,
        hi: usize,
        levels: usize,
        diff: &mut [i64],
    ) -> u64 {
        if levels == 0 {
            return count_each(vertices, p, r2, lo, hi, diff);
        }
        let shift = FAN_BITS * levels as u32;
        let size = 1 << shift;
        let boxes = &self.levels[levels - 1];
        let mut tests = 0;
        let mut v = lo;
        while v < hi {
            let b = v >> shift;
            let end = ((b + 1) * size).min(hi);
            if v != b * size || end != (b + 1) * size {
                // Part of a block: the finer levels.
                tests += self.count_near(vertices, p, r2, v, end, levels - 1, diff);
            } else {
                let [x0, y0, x1, y1] = boxes[b];
                let (nx, ny) = (
                    (x0 - p[0]).max(p[0] - x1).max(0.0),
                    (y0 - p[1]).max(p[1] - y1).max(0.0),
                );
                let (fx, fy) = (
                    (p[0] - x0).abs().max((p[0] - x1).abs()),
                    (p[1] - y0).abs().max((p[1] - y1).abs()),
                );
                tests += 1;
                if nx * nx + ny * ny > r2 * (1.0 + MARGIN) {
                    // Out of reach.
                } else if fx * fx + fy * fy <= r2 * (1.0 - MARGIN) {
                    diff[v] += 1;
                    diff[end] -= 1;
                } else {
                    tests += self.count_near(vertices, p, r2, v, end, levels - 1, diff);
                }
            }
            v = end;
        }
        tests
    }
}

/// Each run without an order is this long at least before it is tried as a valley: shorter
/// ones cost as little vertex by vertex.
const VALLEY_MIN: usize = 16;

/// Half width of the band of `h` (below) around 0 where a valley's vertices are tested one by
/// one: outside it, for an edge at least VALLEY_EDGE long, the squared distance changes by more
/// than MONOTONE along the edge.
const VALLEY_BAND: f64 = 1e-6;
const VALLEY_EDGE: f64 = MONOTONE / VALLEY_BAND;

/// Runs without an order over a cell that are valleys: along a dense convex chain seen from
/// within its curvature (a sample one radius inside the rim of a slow sweep), the squared
/// distance falls to the foot of the sample and rises after it.
///
/// Along edge e (vertex e to e + 1, direction u_e, midpoint m_e) the squared distance from p
/// changes by 2 |e| h_e(p), with h_e(p) = u_e·(m_e - p). A run is a valley over a cell when
/// h_e(p) < h_(e+1)(p) by more than MONOTONE at every corner of the cell (it is linear in p),
/// for every pair of consecutive edges of the run, so h is strictly increasing along the run as
/// computed for every sample in the cell. Then, for each sample, the edges with h below
/// -VALLEY_BAND make a prefix (found by bisection) along which the computed distance strictly
/// falls, so the near vertices there are a suffix; the edges with h above VALLEY_BAND make a
/// suffix along which it rises, so the near vertices are a prefix; the few between are tested
/// one by one.
#[derive(Clone, Debug, Default)]
struct Valleys {
    /// [u_e, u_e·m_e] of every edge, when some run is a valley.
    edges: Vec<[f64; 3]>,
}

impl Valleys {
    /// Marks the runs of `pieces` (slot, piece) that are valleys over their cells (`cells[slot]`).
    fn new(
        vertices: &[P2],
        grid: &SupportGrid,
        cells: &[u32],
        pieces: &mut [(u32, Piece)],
    ) -> Self {
        let long = |p: &Piece| p.order == Order::Each && (p.hi - p.lo) as usize >= VALLEY_MIN;
        if !pieces.iter().any(|(_, p)| long(p)) {
            return Valleys::default();
        }
        let edges: Vec<[f64; 3]> = vertices
            .windows(2)
            .map(|w| {
                let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
                let len = d[0].hypot(d[1]);
                let u = [d[0] / len, d[1] / len];
                let m = [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])];
                [u[0], u[1], u[0] * m[0] + u[1] * m[1]]
            })
            .collect();
        let half = 0.5 * (grid.bounds[0].1 - grid.bounds[0].0);
        for (s, piece) in pieces.iter_mut().filter(|(_, p)| long(p)) {
            let c = cells[*s as usize] as usize;
            let (x, y) = (c / grid.side, c % grid.side);
            let centre = [
                0.5 * (grid.bounds[x].0 + grid.bounds[x].1),
                0.5 * (grid.bounds[y].0 + grid.bounds[y].1),
            ];
            let (lo, hi) = (piece.lo as usize, piece.hi as usize);
            let edge_long = |e: usize| {
                let d = [
                    vertices[e + 1][0] - vertices[e][0],
                    vertices[e + 1][1] - vertices[e][1],
                ];
                d[0] * d[0] + d[1] * d[1] >= VALLEY_EDGE * VALLEY_EDGE
            };
            let rising = |e: usize| {
                let (a, b) = (edges[e], edges[e + 1]);
                let du = [b[0] - a[0], b[1] - a[1]];
                let at_centre = (b[2] - a[2]) - (centre[0] * du[0] + centre[1] * du[1]);
                at_centre - half * (du[0].abs() + du[1].abs()) > MONOTONE
            };
            if (lo..hi - 1).all(edge_long) && (lo..hi - 2).all(rising) {
                piece.order = Order::Valley;
                piece.last = [0; 3];
            }
        }
        Valleys { edges }
    }

    /// Adds one to `diff` over the vertices of the valley `run` (vertex lo onward) within
    /// sqrt(r2) of p; `last` holds the previous sample's answers (where the falling edges end,
    /// where the near vertices begin, where they end past the band) and gets this one's.
    /// Returns the distances computed.
    fn count(
        &self,
        run: &[P2],
        lo: usize,
        p: P2,
        r2: f64,
        last: &mut [u32; 3],
        diff: &mut [i64],
    ) -> u64 {
        let edges = &self.edges[lo..lo + run.len() - 1];
        let h = |e: usize| along(edges[e], p);
        let near = |v: usize| {
            let (dx, dy) = (p[0] - run[v][0], p[1] - run[v][1]);
            dx * dx + dy * dy <= r2
        };
        // Edges 0..fall fall, vertices 0..=fall with them; edges from rise on rise.
        let (fall, t0) = first_false(edges.len(), last[0] as usize, |e| h(e) < -VALLEY_BAND);
        let (band, t1) = first_false(edges.len() - fall, 0, |e| h(fall + e) <= VALLEY_BAND);
        let rise = (fall + band).max(fall + 1);
        let (from, t2) = first_false(fall + 1, last[1] as usize, |v| !near(v));
        let mut add = |a: usize, b: usize| {
            if a < b {
                diff[lo + a] += 1;
                diff[lo + b] -= 1;
            }
        };
        add(from, fall + 1);
        for v in fall + 1..rise {
            if near(v) {
                add(v, v + 1);
            }
        }
        let (to, t3) = first_false(
            run.len() - rise,
            (last[2] as usize).saturating_sub(rise),
            |v| near(rise + v),
        );
        add(rise, rise + to);
        *last = [fall as u32, from as u32, (rise + to) as u32];
        t0 + t1 + t2 + t3 + (rise - fall - 1) as u64
    }
}

/// Adds one to `diff` over every vertex of lo..hi within sqrt(r2) of p, testing each; returns
/// the distances computed.
#[inline]
fn count_each(vertices: &[P2], p: P2, r2: f64, lo: usize, hi: usize, diff: &mut [i64]) -> u64 {
    for (v, q) in vertices.iter().enumerate().take(hi).skip(lo) {
        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
        if dx * dx + dy * dy <= r2 {
            diff[v] += 1;
            diff[v + 1] -= 1;
        }
    }
    (hi - lo) as u64
}

/// h_e(p) of an edge [u_e, u_e·m_e] (see `Valleys`).
#[inline]
fn along(edge: [f64; 3], p: P2) -> f64 {
    edge[2] - (edge[0] * p[0] + edge[1] * p[1])
}

/// The first index in 0..len where `pred` is false, `pred` being true then false along it;
/// with the number of `pred` calls. Gallops out from `guess` (the last answer), then halves.
#[inline]
fn first_false(len: usize, guess: usize, pred: impl Fn(usize) -> bool) -> (usize, u64) {
    let guess = guess.min(len);
    let mut tests = 1;
    // pred is true below `lo` and false from `hi` on; the answer is in lo..=hi.
    let (mut lo, mut hi) = if guess < len && pred(guess) {
        let (mut lo, mut step) = (guess + 1, 1);
        loop {
            let probe = guess + step;
            if probe >= len {
                break (lo, len);
            }
            tests += 1;
            if !pred(probe) {
                break (lo, probe);
            }
            lo = probe + 1;
            step *= 2;
        }
    } else {
        let (mut hi, mut step) = (guess.min(len), 1);
        loop {
            if step > guess {
                break (0, hi);
            }
            let probe = guess - step;
            tests += 1;
            if pred(probe) {
                break (probe + 1, hi);
            }
            hi = probe;
            step *= 2;
        }
    };
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        tests += 1;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    (lo, tests)
}

/// One cell as a block of vertices meets it.
struct Cell {
    slot: usize,
    bounds: [(f64, f64); 2],
    centre: P2,
    half: f64,
}

/// The runs and pieces of every cell while the vertices are placed in order. The cells some
/// vertex reaches get slots as they are met, for their open run and piece.
struct Builder {
    slot: Vec<u32>,
    /// The cell of each slot.
    cells: Vec<u32>,
    open_run: Vec<(u32, u32)>,
    open_piece: Vec<Piece>,
    /// Closed runs (with their cell) and pieces (with their slot).
    runs: Vec<(u32, (u32, u32))>,
    pieces: Vec<(u32, Piece)>,
}

impl Builder {
    /// The slot of cell c, given it now if it has none.
    fn slot_of(&mut self, c: usize) -> usize {
        if self.slot[c] == NONE {
            self.slot[c] = self.cells.len() as u32;
            self.cells.push(c as u32);
            self.open_run.push((NONE, NONE));
            self.open_piece.push(Piece::none());
        }
        self.slot[c] as usize
    }

    /// Vertices lo..hi are within reach of every point of the cell in slot s.
    fn inside(&mut self, s: usize, lo: u32, hi: u32) {
        let run = &mut self.open_run[s];
        if run.1 == lo {
            run.1 = hi;
        } else {
            if run.1 != NONE {
                self.runs.push((self.cells[s], *run));
            }
            *run = (lo, hi);
        }
    }

    /// Vertex v may be within reach of some points of the cell in slot s; `step` is how the
    /// distance changes from vertex v - 1 to v over the cell.
    fn crossing(&mut self, s: usize, v: u32, step: impl FnOnce() -> Order) {
        let piece = &mut self.open_piece[s];
        if piece.hi == v {
            let step = step();
            if piece.hi - piece.lo == 1 && step != Order::Each {
                piece.order = step;
            } else if step != piece.order {
                self.pieces.push((s as u32, *piece));
                *piece = Piece::single(v);
            }
            piece.hi = v + 1;
        } else {
            if piece.hi != NONE {
                self.pieces.push((s as u32, *piece));
            }
            *piece = Piece::single(v);
        }
    }

    /// The block lo..hi meets the cell but is not wholly within or out of reach of it: placed
    /// at once when the distance changes the same way at every step inside the block (the
    /// same pieces as vertex by vertex, since every vertex of a monotone piece may be in it),
    /// or else vertex by vertex.
    fn crossing_block(&mut self, vertices: &[P2], lo: usize, hi: usize, cell: &Cell, r2: f64) {
        let s = cell.slot;
        let step = |v: usize| order(vertices[v - 1], vertices[v], cell.centre, cell.half);
        let common = if hi - lo >= 3 {
            let first = step(lo + 1);
            let same = first != Order::Each && (lo + 2..hi).all(|v| step(v) == first);
            same.then_some(first)
        } else {
            None
        };
        if let Some(along) = common {
            // Vertex by vertex until the open piece runs this way, then the rest at once.
            for v in lo..hi {
                self.crossing(s, v as u32, || {
                    if v == lo {
                        step_or_each(v, &step)
                    } else {
                        along
                    }
                });
                let piece = &mut self.open_piece[s];
                if piece.order == along && piece.hi == v as u32 + 1 {
                    piece.hi = hi as u32;
                    return;
                }
            }
            return;
        }
        for (v, q) in vertices.iter().enumerate().take(hi).skip(lo) {
            let (nx, fx) = axis_reach(q[0], cell.bounds[0].0, cell.bounds[0].1);
            let (ny, fy) = axis_reach(q[1], cell.bounds[1].0, cell.bounds[1].1);
            if fx * fx + fy * fy <= r2 * (1.0 - MARGIN) {
                self.inside(s, v as u32, v as u32 + 1);
            } else if nx * nx + ny * ny <= r2 * (1.0 + MARGIN) {
                self.crossing(s, v as u32, || step(v));
            }
        }
    }
}

/// The order of the step into vertex v (none into vertex 0).
fn step_or_each(v: usize, step: &impl Fn(usize) -> Order) -> Order {
    if v == 0 {
        Order::Each
    } else {
        step(v)
    }
}

/// How the squared distance from every point of a cell (centre, half width) changes from
/// vertex a to vertex b: |b|² - |a|² - 2 p·(b - a), linear in p, so its extremes over the cell
/// are at the corners.
#[inline]
fn order(a: P2, b: P2, centre: P2, half: f64) -> Order {
    let d = [b[0] - a[0], b[1] - a[1]];
    let at_centre = (b[0] * b[0] + b[1] * b[1])
        - (a[0] * a[0] + a[1] * a[1])
        - 2.0 * (centre[0] * d[0] + centre[1] * d[1]);
    let span = 2.0 * half * (d[0].abs() + d[1].abs());
    if at_centre - span > MONOTONE {
        Order::Rising
    } else if at_centre + span < -MONOTONE {
        Order::Falling
    } else {
        Order::Each
    }
}

/// Nearest and farthest distance from q to [lo, hi] along one axis.
#[inline]
fn axis_reach(q: f64, lo: f64, hi: f64) -> (f64, f64) {
    let near = (lo - q).max(q - hi).max(0.0);
    (near, (q - lo).abs().max((q - hi).abs()))
}

/// How many of the placed samples (in any number of sets) lie within the grid's radius of
/// each of `vertices`.
pub fn count(vertices: &[P2], grid: &SupportGrid, placed: &[Placed]) -> Vec<usize> {
    counter(vertices, grid, placed).counts(placed)
}

/// The counter of `vertices` with the placed samples added.
fn counter(vertices: &[P2], grid: &SupportGrid, placed: &[Placed]) -> SupportCounter {
    let mut counter = SupportCounter::new(vertices, grid, placed);
    placed.iter().for_each(|p| counter.add_placed(p));
    counter
}

/// How many of the samples (in any number of slices, all in [-1, 1]²) lie within `radius` of
/// each of `vertices`.
pub fn support(vertices: &[P2], radius: f64, samples: &[&[P2]]) -> Vec<usize> {
    let grid = SupportGrid::new(radius);
    let clear = Clear::new(radius, &[vertices]);
    let placed: Vec<Placed> = samples.iter().map(|s| grid.place(s, &clear)).collect();
    count(vertices, &grid, &placed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::uniform;

    /// No disk: every sample is placed.
    const NOTHING_CLEAR: Clear = Clear {
        centre: [0.0, 0.0],
        r2: -1.0,
    };

    fn brute(vertices: &[P2], samples: &[P2], r: f64) -> Vec<usize> {
        vertices
            .iter()
            .map(|q| {
                samples
                    .iter()
                    .filter(|p| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) <= r * r)
                    .count()
            })
            .collect()
    }

    fn spiral(n: usize, scale: f64) -> Vec<P2> {
        (0..n)
            .map(|i| {
                let a = i as f64 * 2.399_963_229_728_653;
                let r = (i as f64 / n as f64).sqrt() * scale;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    }

    fn circle(n: usize, r: f64) -> Vec<P2> {
        (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    }

    /// The counts, and the squared distances the counter computed one by one.
    fn counted(vertices: &[P2], samples: &[P2], r: f64) -> (Vec<usize>, u64) {
        let grid = SupportGrid::new(r);
        let placed = [grid.place(samples, &Clear::new(r, &[vertices]))];
        let c = counter(vertices, &grid, &placed);
        (c.counts(&placed), c.distance_tests)
    }

    #[test]
    fn counts_equal_brute_force_on_scattered_vertices() {
        let vertices = spiral(300, 1.0);
        let samples = spiral(2000, 0.99);
        assert_eq!(
            support(&vertices, 0.05, &[&samples]),
            brute(&vertices, &samples, 0.05)
        );
    }

    #[test]
    fn counts_equal_brute_force_on_a_dense_chain() {
        // Every sample near hundreds of vertices: whole runs are counted at once.
        let vertices = circle(5000, 0.6);
        let mut samples = circle(3000, 0.6);
        samples.extend(circle(1000, 0.57));
        samples.extend(circle(500, 0.05)); // near the origin: far from every vertex
        let (counts, tests) = counted(&vertices, &samples, 0.05);
        assert_eq!(counts, brute(&vertices, &samples, 0.05));
        assert!(counts.iter().all(|&k| k > 0));
        // Bisection along monotone runs: a few dozen distances a sample, not hundreds.
        assert!(tests < 60 * samples.len() as u64, "{tests}");
    }

    #[test]
    fn dense_blocks_count_like_single_vertices() {
        // A chain far denser than the cells (blocks of vertices placed at once), a small one
        // whose curvature turns the distance within a cell, and samples on, inside and around.
        for (n, radius) in [(20_000, 0.3), (3000, 0.04)] {
            let vertices = circle(n, radius);
            let mut samples = spiral(5000, 0.5);
            samples.extend(circle(3000, radius * 1.03));
            samples.extend(circle(1000, radius * 0.9));
            let (counts, _) = counted(&vertices, &samples, 0.05);
            assert_eq!(counts, brute(&vertices, &samples, 0.05), "{n} on {radius}");
        }
    }

    #[test]
    fn samples_split_across_slices_count_as_one_set() {
        let vertices = circle(700, 0.62);
        let samples = spiral(3000, 0.9);
        let (a, b) = samples.split_at(1234);
        assert_eq!(
            support(&vertices, 0.05, &[a, b]),
            brute(&vertices, &samples, 0.05)
        );
    }

    #[test]
    fn counts_are_exact_in_any_vertex_order() {
        // Vertices in scrambled order: few monotone runs, so most are tested one by one.
        let mut vertices = circle(600, 0.6);
        let n = vertices.len();
        for i in 0..n {
            vertices.swap(i, (i * 7919) % n);
        }
        let samples: Vec<P2> = circle(4000, 0.6)
            .into_iter()
            .chain(spiral(2000, 0.8))
            .collect();
        assert_eq!(
            support(&vertices, 0.05, &[&samples]),
            brute(&vertices, &samples, 0.05)
        );
    }

    #[test]
    fn cells_count_exactly_on_a_lattice_of_cell_edges_and_radius_ties() {
        // Vertices and samples on a lattice of 1/80 (the grid's cell edges at radius 0.05), so
        // many samples sit exactly on a cell edge or exactly at the radius from a vertex.
        let step = 1.0 / 80.0;
        let vertices: Vec<P2> = (0..40)
            .map(|i| {
                [
                    ((i * 7) % 41) as f64 * step - 0.25,
                    ((i * 3) % 37) as f64 * step - 0.2,
                ]
            })
            .collect();
        let samples: Vec<P2> = (0..60)
            .flat_map(|i| (0..60).map(move |j| [i as f64 * step - 0.4, j as f64 * step - 0.4]))
            .collect();
        assert_eq!(
            support(&vertices, 0.05, &[&samples]),
            brute(&vertices, &samples, 0.05)
        );
        // A dense lattice chain: consecutive vertices one lattice step apart, with radius ties.
        let chain: Vec<P2> = (0..200)
            .map(|i| [-0.4 + i as f64 * step / 4.0, -0.3 + i as f64 * step / 8.0])
            .collect();
        assert_eq!(
            support(&chain, 0.05, &[&samples]),
            brute(&chain, &samples, 0.05)
        );
    }

    #[test]
    fn a_sample_exactly_at_the_radius_counts() {
        let vertices = [[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]];
        assert_eq!(
            support(&vertices, 0.25, &[&[[0.25, 0.0], [0.0, 0.0]]]),
            vec![1, 0, 0]
        );
    }

    #[test]
    fn no_vertices_or_no_samples_count_nothing() {
        assert!(support(&[], 0.05, &[&[[0.0, 0.0]]]).is_empty());
        assert_eq!(support(&[[0.1, 0.1]], 0.05, &[]), vec![0]);
    }

    /// How many runs of `vertices` (VALLEY_MIN long at least) are searched as valleys, and how
    /// many without an order, over the cells `samples` occupy.
    fn valleys(vertices: &[P2], samples: &[P2], r: f64) -> (usize, usize) {
        let grid = SupportGrid::new(r);
        let c = SupportCounter::new(vertices, &grid, &[grid.place(samples, &NOTHING_CLEAR)]);
        let long = c
            .crossing
            .items
            .iter()
            .filter(|p| (p.hi - p.lo) as usize >= VALLEY_MIN);
        let count = |order: Order| long.clone().filter(|p| p.order == order).count();
        (count(Order::Valley), count(Order::Each))
    }

    #[test]
    fn valleys_count_like_single_vertices() {
        // Dense rims (ellipses of random size and aspect, vertices at jittered angles) and
        // samples crowding one radius inside them, where the distance to the rim has no order
        // over a cell: those runs are searched as valleys, in recording order (a slow sweep, so
        // each search starts near its answer) and in random order (so it starts far from it).
        let mut next = uniform(0x2545_f491_4f6c_dd1d);
        let r = 0.05;
        for case in 0..16 {
            let (a, b) = (0.25 + 0.6 * next(), 0.15 + 0.6 * next());
            let n = 2000 + (30_000.0 * next()) as usize;
            let rim: Vec<P2> = (0..n)
                .map(|i| {
                    let t = std::f64::consts::TAU * (i as f64 + 0.9 * next()) / n as f64;
                    [a * t.cos(), b * t.sin()]
                })
                .collect();
            let inside = |t: f64, depth: f64| {
                let (x, y) = (a * t.cos(), b * t.sin());
                let normal = [x / (a * a), y / (b * b)];
                let len = normal[0].hypot(normal[1]);
                [x - depth * normal[0] / len, y - depth * normal[1] / len]
            };
            let sweep = (0..4000).map(|i| {
                let t = std::f64::consts::TAU * 1.3 * i as f64 / 4000.0;
                inside(t, r * (0.9 + 0.2 * (i as f64 * 0.01).sin()))
            });
            let scattered: Vec<P2> = (0..2000)
                .map(|_| inside(std::f64::consts::TAU * next(), r * (0.8 + 0.4 * next())))
                .collect();
            let samples: Vec<P2> = sweep.chain(scattered).collect();
            assert!(valleys(&rim, &samples, r).0 > 0, "case {case}: no valleys");
            check_valleys(&rim, &samples, r);
            let (counts, _) = counted(&rim, &samples, r);
            assert_eq!(counts, brute(&rim, &samples, r), "case {case}");
        }
        // An arc so dense that several edges round a sample's foot are within VALLEY_BAND of
        // it, so the vertices between them are tested one by one.
        let step = 1.5 * VALLEY_EDGE / 0.6;
        let arc: Vec<P2> = (0..20_000)
            .map(|i| {
                let t = 1.0 + step * (i as f64 + 0.3 * next());
                [0.6 * t.cos(), 0.6 * t.sin()]
            })
            .collect();
        let samples: Vec<P2> = (0..5000)
            .map(|_| {
                let (t, d) = (
                    1.0 + 20_000.0 * step * next(),
                    0.6 - r * (0.999 + 0.002 * next()),
                );
                [d * t.cos(), d * t.sin()]
            })
            .collect();
        assert!(valleys(&arc, &samples, r).0 > 0);
        check_valleys(&arc, &samples, r);
        assert_eq!(counted(&arc, &samples, r).0, brute(&arc, &samples, r));
    }

    /// Checks what the search of every valley relies on, at the corners of its cell and at
    /// points inside: h strictly increasing along the run as computed, and the computed
    /// squared distance strictly falling (rising) along the edges below (above) the band.
    fn check_valleys(vertices: &[P2], samples: &[P2], r: f64) {
        let grid = SupportGrid::new(r);
        let c = SupportCounter::new(vertices, &grid, &[grid.place(samples, &NOTHING_CLEAR)]);
        let mut next = uniform(11);
        let f = |p: P2, q: P2| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
        for (slot, &cell) in c.cells.iter().enumerate() {
            let cell = cell as usize;
            let (x, y) = (grid.bounds[cell / grid.side], grid.bounds[cell % grid.side]);
            for piece in c
                .crossing
                .of(slot)
                .iter()
                .filter(|p| p.order == Order::Valley)
            {
                let (lo, hi) = (piece.lo as usize, piece.hi as usize);
                for k in 0..24 {
                    let (s, t) = if k < 4 {
                        ((k % 2) as f64, (k / 2) as f64)
                    } else {
                        (next(), next())
                    };
                    let p = [x.0 + s * (x.1 - x.0), y.0 + t * (y.1 - y.0)];
                    let h: Vec<f64> = (lo..hi - 1).map(|e| along(c.valleys.edges[e], p)).collect();
                    assert!(
                        h.windows(2).all(|w| w[0] < w[1]),
                        "h not increasing at {p:?}"
                    );
                    for (e, &h) in (lo..).zip(&h) {
                        let (a, b) = (f(p, vertices[e]), f(p, vertices[e + 1]));
                        assert!(h >= -VALLEY_BAND || b < a, "not falling at {p:?}, edge {e}");
                        assert!(h <= VALLEY_BAND || b > a, "not rising at {p:?}, edge {e}");
                    }
                }
            }
        }
    }

    #[test]
    fn runs_seen_from_beyond_their_curvature_are_no_valleys() {
        // A dense circle smaller than the radius: seen from past its centre the distance rises
        // to the far side and falls after, so those runs keep the box search; runs seen from
        // within the curvature are valleys. Counts are exact either way.
        for n in [3000, 20_000] {
            let ring = circle(n, 0.04);
            let mut samples = spiral(6000, 0.12);
            samples.extend(circle(2000, 0.045));
            let (valleys, unordered) = valleys(&ring, &samples, 0.05);
            assert!(
                valleys > 0 && unordered > 0,
                "{valleys} valleys, {unordered} without"
            );
            check_valleys(&ring, &samples, 0.05);
            assert_eq!(
                counted(&ring, &samples, 0.05).0,
                brute(&ring, &samples, 0.05)
            );
        }
    }

    #[test]
    fn samples_one_radius_inside_a_dense_rim_cost_few_distance_tests() {
        // A slow sweep: samples at about the radius inside a dense hull, where the distance
        // to the rim turns within a cell, so the vertices there have no order over the cell
        // (hundreds in a piece). Boxes of vertices keep that to dozens of tests a sample.
        let rim = circle(40_000, 0.6);
        let samples: Vec<P2> = (0..2000)
            .map(|i| {
                let a = i as f64 * 2.399_963_229_728_653;
                let r = 0.54 + 0.02 * (i as f64 / 2000.0);
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let (counts, tests) = counted(&rim, &samples, 0.05);
        assert_eq!(counts, brute(&rim, &samples, 0.05));
        assert!(counts.iter().any(|&k| k > 0));
        assert!(tests < 150 * samples.len() as u64, "{tests} distance tests");
    }

    #[test]
    fn work_on_a_dense_circle_grows_linearly_with_the_samples() {
        // The hardest shape: every sample on the hull, near hundreds of vertices. Four times
        // the samples (and vertices) may cost four times the distance tests and a little more
        // for the longer bisections, never the sixteen times of pair-by-pair counting.
        let work = |n: usize| {
            let ring = circle(n, 0.6);
            let (counts, tests) = counted(&ring, &ring, 0.05);
            assert!(counts.iter().all(|&k| k > 1));
            tests as f64
        };
        let (small, large) = (work(20_000), work(80_000));
        assert!(large / small < 5.0, "{small} → {large}");
        assert!(large < 40.0 * 80_000.0, "{large} distance tests");
    }

    /// Recording-like samples for a polygon of reach `a` × `b` (rests near the centre, reaches
    /// out to the rim and part way, a slow sweep along the rim) and sets of them split like the
    /// twist bins, with duplicates and samples on a line of cell edges.
    fn recording(next: &mut impl FnMut() -> f64, a: f64, b: f64, n: usize) -> Vec<P2> {
        let mut samples: Vec<P2> = (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * next();
                let reach = match i % 4 {
                    0 => 0.1 * next(),
                    1 => 1.0 - 0.02 * next(),
                    _ => next(),
                };
                [a * reach * t.cos(), b * reach * t.sin()]
            })
            .collect();
        samples.extend((0..n / 4).map(|i| {
            let t = std::f64::consts::TAU * i as f64 / (n / 4) as f64;
            [a * t.cos(), b * t.sin()]
        }));
        samples.extend_from_within(..n / 10);
        samples.extend((0..40).map(|i| [0.0125 * (i - 20) as f64, 0.25]));
        samples
    }

    #[test]
    fn placed_sets_count_like_brute_force_for_bins_and_the_pool() {
        // As the profile counts them: each set placed once with the disk clear of both its own
        // hull and the pooled one, counted against its hull alone and, with the other sets,
        // against the pooled hull. Random reaches, from tiny to the whole square.
        let mut next = uniform(0x9e37_79b9_7f4a_7c15);
        let r = 0.05;
        let grid = SupportGrid::new(r);
        for case in 0..24 {
            let (a, b) = (0.02 + 0.98 * next(), 0.02 + 0.98 * next());
            let sets: Vec<Vec<P2>> = (0..1 + case % 5)
                .map(|_| {
                    let scale = 0.5 + 0.5 * next();
                    let n = 50 + (3000.0 * next()) as usize;
                    recording(&mut next, a * scale, b * scale, n)
                })
                .collect();
            let hulls: Vec<Vec<P2>> = sets
                .iter()
                .map(|s| crate::hull::convex_hull_ccw(s))
                .collect();
            let all: Vec<P2> = sets.concat();
            let pooled = crate::hull::convex_hull_ccw(&all);
            let placed: Vec<Placed> = sets
                .iter()
                .zip(&hulls)
                .map(|(s, h)| grid.place(s, &Clear::new(r, &[h, &pooled])))
                .collect();
            assert_eq!(
                count(&pooled, &grid, &placed),
                brute(&pooled, &all, r),
                "case {case}"
            );
            for (j, (s, h)) in sets.iter().zip(&hulls).enumerate() {
                let counts = count(h, &grid, &placed[j..=j]);
                assert_eq!(counts, brute(h, s, r), "case {case}, set {j}");
            }
        }
    }

    #[test]
    fn the_clear_disk_holds_only_samples_beyond_every_vertex() {
        let mut next = uniform(7);
        let r = 0.05;
        let beyond = |p: P2, vertices: &[P2]| {
            vertices
                .iter()
                .all(|q| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) > r * r)
        };
        let mut held = 0;
        for case in 0..32 {
            let (a, b) = (0.05 + 0.9 * next(), 0.05 + 0.9 * next());
            let vertices = crate::hull::convex_hull_ccw(&recording(&mut next, a, b, 400));
            let clear = Clear::new(r, &[&vertices]);
            // Samples everywhere, and crowding the disk's edge and the vertices' reach.
            let mut samples: Vec<P2> = (0..4000)
                .map(|_| [2.0 * next() - 1.0, 2.0 * next() - 1.0])
                .collect();
            let edge = clear.r2.max(0.0).sqrt();
            for k in 0..2000 {
                let t = std::f64::consts::TAU * next();
                let d = edge * (1.0 + 1e-12 * (k as f64 - 1000.0));
                samples.push([clear.centre[0] + d * t.cos(), clear.centre[1] + d * t.sin()]);
            }
            for &q in vertices.iter().take(50) {
                let t = std::f64::consts::TAU * next();
                samples.push([q[0] + r * t.cos(), q[1] + r * t.sin()]);
            }
            for &p in &samples {
                if clear.holds(p) {
                    held += 1;
                    assert!(beyond(p, &vertices), "case {case}: {p:?} held");
                }
            }
        }
        // The disk is no empty promise: a good share of the square is in it.
        assert!(held > 10_000, "{held} held");
    }

    #[test]
    fn nothing_is_clear_without_vertices_or_with_a_nan_or_a_vertex_at_the_centre() {
        let r = 0.05;
        let nan = [[0.5, 0.0], [f64::NAN, 0.1], [-0.5, 0.2]];
        let centred = [[0.5, 0.0], [0.0, 0.0], [-0.5, 0.0]];
        for clear in [
            Clear::new(r, &[]),
            Clear::new(r, &[&[], &[]]),
            Clear::new(r, &[&nan]),
            Clear::new(r, &[&centred]),
        ] {
            assert!(
                !clear.holds([0.0, 0.0]) && !clear.holds([0.01, -0.01]),
                "{clear:?}"
            );
        }
        // Support counts the same, clear disk or none.
        let samples: Vec<P2> = (0..500)
            .map(|i| [(i % 25) as f64 * 0.04 - 0.5, (i / 25) as f64 * 0.04 - 0.4])
            .collect();
        assert_eq!(
            support(&centred, r, &[&samples]),
            brute(&centred, &samples, r)
        );
        assert_eq!(support(&nan, r, &[&samples]), brute(&nan, &samples, r));
    }
}
