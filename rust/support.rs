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

use crate::hull::P2;

/// Vertices a leaf of the tree tests one by one.
const LEAF: usize = 8;

/// Up to this many vertices (most reach hulls), a sample tests the vertices of the grid cells
/// around it directly: cheaper than walking the tree, and never more than this many tests.
const FEW: usize = 256;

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

/// Counts, for every vertex of a polygon, the samples within `radius` of it.
#[derive(Clone, Debug)]
pub struct SupportCounter {
    vertices: Vec<P2>,
    r2: f64,
    nodes: Vec<Node>,
    /// Coarse grid over [-1, 1]² (cells of `radius`): whether any vertex is within one cell, so
    /// most samples, far from every vertex, stop at one look-up.
    per_cell: f64,
    side: usize,
    near_any: Vec<bool>,
    /// Vertices bucketed by grid cell: cell c holds `members[starts[c]..starts[c + 1]]`.
    starts: Vec<u32>,
    members: Vec<u32>,
    /// Difference array over vertex indices: the running sum is the count.
    diff: Vec<i64>,
}

impl SupportCounter {
    pub fn new(vertices: &[P2], radius: f64) -> Self {
        let side = (2.0 / radius).ceil().max(1.0) as usize;
        let mut c = SupportCounter {
            vertices: vertices.to_vec(),
            r2: radius * radius,
            nodes: Vec::new(),
            per_cell: 1.0 / radius,
            side,
            near_any: vec![false; side * side],
            starts: Vec::new(),
            members: Vec::new(),
            diff: vec![0; vertices.len() + 1],
        };
        if !vertices.is_empty() {
            c.build(0, vertices.len());
        }
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); side * side];
        for (v, p) in vertices.iter().enumerate() {
            buckets[c.cell_of(p[0]) * side + c.cell_of(p[1])].push(v as u32);
        }
        c.starts.push(0);
        for b in buckets {
            c.members.extend(b);
            c.starts.push(c.members.len() as u32);
        }
        for p in vertices {
            let (gx, gy) = (c.cell_of(p[0]), c.cell_of(p[1]));
            for x in gx.saturating_sub(1)..=(gx + 1).min(side - 1) {
                for y in gy.saturating_sub(1)..=(gy + 1).min(side - 1) {
                    c.near_any[x * side + y] = true;
                }
            }
        }
        c
    }

    /// Grid cell of a coordinate (clamped into the grid).
    #[inline]
    fn cell_of(&self, v: f64) -> usize {
        (((v + 1.0) * self.per_cell).max(0.0) as usize).min(self.side - 1)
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
    pub fn add(&mut self, p: P2) {
        if self.nodes.is_empty()
            || !self.near_any[self.cell_of(p[0]) * self.side + self.cell_of(p[1])]
        {
            return;
        }
        if self.vertices.len() <= FEW {
            return self.add_near(p);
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

    /// `add` for a short chain: the vertices of the 3×3 cells around p, one by one.
    fn add_near(&mut self, p: P2) {
        let (cx, cy) = (self.cell_of(p[0]), self.cell_of(p[1]));
        for gx in cx.saturating_sub(1)..=(cx + 1).min(self.side - 1) {
            for gy in cy.saturating_sub(1)..=(cy + 1).min(self.side - 1) {
                let b = gx * self.side + gy;
                for &v in &self.members[self.starts[b] as usize..self.starts[b + 1] as usize] {
                    let q = self.vertices[v as usize];
                    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
                    if dx * dx + dy * dy <= self.r2 {
                        self.diff[v as usize] += 1;
                        self.diff[v as usize + 1] -= 1;
                    }
                }
            }
        }
    }

    /// The count for each vertex, in vertex order.
    pub fn counts(&self) -> Vec<usize> {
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
