//! Sample support of hull vertices: how many samples lie within a radius of each vertex.
//!
//! A hull can have as many vertices as there are samples (a slow sweep along the edge of the
//! reach puts every sample on the hull), and then each sample lies near thousands of vertices,
//! so counting vertex by vertex is quadratic. The vertices of a hull form a chain in which
//! neighbours are close, so a tree of bounding boxes over runs of consecutive vertices answers
//! each sample with a few box tests: a run whose box lies wholly inside the sample's disk is
//! counted at once (a +1 on the run in a difference array), a run whose box lies wholly outside
//! is skipped, and only runs that the disk's edge crosses are opened. Counts are exact: the box
//! tests are monotone in the same squared distance that decides a single vertex.
//!
//! Most hulls are short (up to FEW vertices). For them the work moves from samples to grid
//! cells: a cell wholly inside a vertex's disk counts its samples for that vertex at the end
//! (one increment a sample), and only the vertices whose disk edge crosses the sample's cell
//! are tested one by one.

use crate::hull::P2;

/// Vertices a leaf of the tree tests one by one.
const LEAF: usize = 8;

/// Up to this many vertices (most reach hulls) the grid of cells does the counting; beyond it,
/// the tree over the chain.
const FEW: usize = 256;

/// Cells per radius in the short chains' grid: finer cells leave fewer vertices to test.
const CELLS_PER_RADIUS: f64 = 2.0;

/// Relative margin on the cell classification, far beyond the rounding of a squared distance:
/// a cell counts as wholly inside (or outside) a disk only when it is so with room to spare.
const MARGIN: f64 = 1e-12;

/// Counts, for every vertex of a polygon, the samples within `radius` of it.
#[derive(Clone, Debug)]
pub enum SupportCounter {
    Cells(CellCounter),
    Tree(TreeCounter),
}

impl SupportCounter {
    pub fn new(vertices: &[P2], radius: f64) -> Self {
        if vertices.len() <= FEW {
            SupportCounter::Cells(CellCounter::new(vertices, radius))
        } else {
            SupportCounter::Tree(TreeCounter::new(vertices, radius))
        }
    }

    /// Counts sample `p` toward every vertex within the radius.
    #[inline]
    pub fn add(&mut self, p: P2) {
        match self {
            SupportCounter::Cells(c) => c.add(p),
            SupportCounter::Tree(t) => t.add(p),
        }
    }

    /// The count for each vertex, in vertex order.
    pub fn counts(&self) -> Vec<usize> {
        match self {
            SupportCounter::Cells(c) => c.counts(),
            SupportCounter::Tree(t) => t.counts(),
        }
    }
}

/// A square grid over [-1, 1]²: cell of a point, and a cell's bounds.
#[derive(Clone, Copy, Debug)]
struct Grid {
    per_cell: f64,
    side: usize,
}

impl Grid {
    fn new(cell: f64) -> Self {
        Grid {
            per_cell: 1.0 / cell,
            side: (2.0 / cell).ceil().max(1.0) as usize,
        }
    }

    /// Cell index along one axis (clamped into the grid).
    #[inline]
    fn index(&self, v: f64) -> usize {
        // Saturating: a negative value gives cell 0.
        (((v + 1.0) * self.per_cell) as usize).min(self.side - 1)
    }

    #[inline]
    fn cell(&self, p: P2) -> usize {
        self.index(p[0]) * self.side + self.index(p[1])
    }

    /// Bounds of cell i along one axis, widened well past the rounding of `index`.
    fn bounds(&self, i: usize) -> (f64, f64) {
        let w = 1.0 / self.per_cell;
        (i as f64 * w - 1.0 - 1e-9, (i + 1) as f64 * w - 1.0 + 1e-9)
    }
}

/// Per-cell lists: cell c holds `members[starts[c]..starts[c + 1]]`.
#[derive(Clone, Debug, Default)]
struct CellLists {
    starts: Vec<u32>,
    members: Vec<u32>,
}

impl CellLists {
    fn from_pairs(cells: usize, mut pairs: Vec<(u32, u32)>) -> Self {
        pairs.sort_unstable();
        let mut starts = vec![0u32; cells + 1];
        pairs.iter().for_each(|&(c, _)| starts[c as usize + 1] += 1);
        for c in 0..cells {
            starts[c + 1] += starts[c];
        }
        CellLists {
            starts,
            members: pairs.into_iter().map(|(_, v)| v).collect(),
        }
    }

    #[inline]
    fn of(&self, c: usize) -> &[u32] {
        &self.members[self.starts[c] as usize..self.starts[c + 1] as usize]
    }
}

/// The short chains' counter: per sample one cell increment, and exact tests only against the
/// vertices whose disk edge crosses the sample's cell.
#[derive(Clone, Debug)]
pub struct CellCounter {
    vertices: Vec<P2>,
    r2: f64,
    grid: Grid,
    /// Vertices whose disk wholly holds the cell, and those whose disk edge crosses it.
    inside: CellLists,
    crossing: CellLists,
    hits: Vec<u32>,
    counts: Vec<usize>,
}

impl CellCounter {
    fn new(vertices: &[P2], radius: f64) -> Self {
        let grid = Grid::new(radius / CELLS_PER_RADIUS);
        let r2 = radius * radius;
        let (mut inside, mut crossing) = (Vec::new(), Vec::new());
        for (v, q) in vertices.iter().enumerate() {
            let (x0, x1) = (grid.index(q[0] - radius), grid.index(q[0] + radius));
            let (y0, y1) = (grid.index(q[1] - radius), grid.index(q[1] + radius));
            for x in x0..=x1 {
                let (lo, hi) = grid.bounds(x);
                let (nx, fx) = axis_reach(q[0], lo, hi);
                for y in y0..=y1 {
                    let (lo, hi) = grid.bounds(y);
                    let (ny, fy) = axis_reach(q[1], lo, hi);
                    let c = (x * grid.side + y) as u32;
                    if fx * fx + fy * fy <= r2 * (1.0 - MARGIN) {
                        inside.push((c, v as u32));
                    } else if nx * nx + ny * ny <= r2 * (1.0 + MARGIN) {
                        crossing.push((c, v as u32));
                    }
                }
            }
        }
        let cells = grid.side * grid.side;
        CellCounter {
            vertices: vertices.to_vec(),
            r2,
            grid,
            inside: CellLists::from_pairs(cells, inside),
            crossing: CellLists::from_pairs(cells, crossing),
            hits: vec![0; cells],
            counts: vec![0; vertices.len()],
        }
    }

    #[inline]
    fn add(&mut self, p: P2) {
        let c = self.grid.cell(p);
        self.hits[c] += 1;
        for &v in self.crossing.of(c) {
            let q = self.vertices[v as usize];
            let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
            if dx * dx + dy * dy <= self.r2 {
                self.counts[v as usize] += 1;
            }
        }
    }

    fn counts(&self) -> Vec<usize> {
        let mut counts = self.counts.clone();
        for (c, &h) in self.hits.iter().enumerate() {
            if h > 0 {
                self.inside
                    .of(c)
                    .iter()
                    .for_each(|&v| counts[v as usize] += h as usize);
            }
        }
        counts
    }
}

/// Nearest and farthest distance from q to [lo, hi] along one axis.
#[inline]
fn axis_reach(q: f64, lo: f64, hi: f64) -> (f64, f64) {
    let near = (lo - q).max(q - hi).max(0.0);
    (near, (q - lo).abs().max((q - hi).abs()))
}

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: u32,
    hi: u32,
    /// Children (0 for a leaf: the root is never a child).
    left: u32,
    right: u32,
    min: P2,
    max: P2,
}

/// The long chains' counter: a tree of bounding boxes over runs of consecutive vertices.
#[derive(Clone, Debug)]
pub struct TreeCounter {
    vertices: Vec<P2>,
    r2: f64,
    nodes: Vec<Node>,
    /// Coarse grid over [-1, 1]² (cells of `radius`): whether any vertex is within one cell, so
    /// most samples, far from every vertex, stop at one look-up.
    grid: Grid,
    near_any: Vec<bool>,
    /// Difference array over vertex indices: the running sum is the count.
    diff: Vec<i64>,
}

impl TreeCounter {
    fn new(vertices: &[P2], radius: f64) -> Self {
        let grid = Grid::new(radius);
        let side = grid.side;
        let mut c = TreeCounter {
            vertices: vertices.to_vec(),
            r2: radius * radius,
            nodes: Vec::new(),
            grid,
            near_any: vec![false; side * side],
            diff: vec![0; vertices.len() + 1],
        };
        if !vertices.is_empty() {
            c.build(0, vertices.len());
        }
        for p in vertices {
            let (gx, gy) = (grid.index(p[0]), grid.index(p[1]));
            for x in gx.saturating_sub(1)..=(gx + 1).min(side - 1) {
                for y in gy.saturating_sub(1)..=(gy + 1).min(side - 1) {
                    c.near_any[x * side + y] = true;
                }
            }
        }
        c
    }

    /// Builds the node for vertices lo..hi and returns its index.
    fn build(&mut self, lo: usize, hi: usize) -> u32 {
        let at = self.nodes.len();
        let run = &self.vertices[lo..hi];
        let min = run
            .iter()
            .fold([f64::INFINITY; 2], |m, p| [m[0].min(p[0]), m[1].min(p[1])]);
        let max = run.iter().fold([f64::NEG_INFINITY; 2], |m, p| {
            [m[0].max(p[0]), m[1].max(p[1])]
        });
        self.nodes.push(Node {
            lo: lo as u32,
            hi: hi as u32,
            left: 0,
            right: 0,
            min,
            max,
        });
        if hi - lo > LEAF {
            let mid = lo + (hi - lo) / 2;
            let left = self.build(lo, mid);
            let right = self.build(mid, hi);
            self.nodes[at].left = left;
            self.nodes[at].right = right;
        }
        at as u32
    }

    /// Counts sample `p` toward every vertex within the radius.
    fn add(&mut self, p: P2) {
        if self.nodes.is_empty() || !self.near_any[self.grid.cell(p)] {
            return;
        }
        let r2 = self.r2;
        let mut stack = [0u32; 64];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let n = self.nodes[stack[depth] as usize];
            // Nearest and farthest points of the box from p, per axis.
            let near = |a: usize| p[a] - p[a].clamp(n.min[a], n.max[a]);
            let far = |a: usize| (p[a] - n.min[a]).abs().max((p[a] - n.max[a]).abs());
            let (nx, ny) = (near(0), near(1));
            if nx * nx + ny * ny > r2 {
                continue;
            }
            let (fx, fy) = (far(0), far(1));
            if fx * fx + fy * fy <= r2 {
                self.diff[n.lo as usize] += 1;
                self.diff[n.hi as usize] -= 1;
            } else if n.left == 0 {
                for v in n.lo as usize..n.hi as usize {
                    let q = self.vertices[v];
                    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
                    if dx * dx + dy * dy <= r2 {
                        self.diff[v] += 1;
                        self.diff[v + 1] -= 1;
                    }
                }
            } else {
                stack[depth] = n.left;
                stack[depth + 1] = n.right;
                depth += 2;
            }
        }
    }

    fn counts(&self) -> Vec<usize> {
        let mut run = 0i64;
        self.diff[..self.vertices.len()]
            .iter()
            .map(|d| {
                run += d;
                run as usize
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn counts_equal_brute_force_on_scattered_vertices() {
        let vertices = spiral(300, 1.0);
        let samples = spiral(2000, 0.99);
        let mut c = SupportCounter::new(&vertices, 0.05);
        samples.iter().for_each(|&p| c.add(p));
        assert_eq!(c.counts(), brute(&vertices, &samples, 0.05));
    }

    #[test]
    fn counts_equal_brute_force_on_a_dense_chain() {
        // Every sample near hundreds of vertices: whole runs are counted at once.
        let vertices = circle(5000, 0.6);
        let mut samples = circle(3000, 0.6);
        samples.extend(circle(1000, 0.57));
        samples.extend(circle(500, 0.05)); // near the origin: far from every vertex
        let mut c = SupportCounter::new(&vertices, 0.05);
        samples.iter().for_each(|&p| c.add(p));
        let counts = c.counts();
        assert_eq!(counts, brute(&vertices, &samples, 0.05));
        assert!(counts.iter().all(|&k| k > 0));
    }

    #[test]
    fn short_and_long_chains_count_alike() {
        let samples = spiral(3000, 0.9);
        for n in [3, FEW, FEW + 1, 500] {
            let vertices = circle(n, 0.62);
            let mut c = SupportCounter::new(&vertices, 0.05);
            samples.iter().for_each(|&p| c.add(p));
            assert_eq!(c.counts(), brute(&vertices, &samples, 0.05), "{n} vertices");
        }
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
        let mut c = SupportCounter::new(&vertices, 0.05);
        samples.iter().for_each(|&p| c.add(p));
        assert!(matches!(c, SupportCounter::Cells(_)));
        assert_eq!(c.counts(), brute(&vertices, &samples, 0.05));
    }

    #[test]
    fn a_sample_exactly_at_the_radius_counts() {
        let mut c = SupportCounter::new(&[[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]], 0.25);
        c.add([0.25, 0.0]);
        c.add([0.0, 0.0]);
        assert_eq!(c.counts(), vec![1, 0, 0]);
    }

    #[test]
    fn no_vertices_count_nothing() {
        let mut c = SupportCounter::new(&[], 0.05);
        c.add([0.0, 0.0]);
        assert!(c.counts().is_empty());
    }
}
