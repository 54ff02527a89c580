//! Small statistics the bias profile needs: moments, a quantile, and sample support near points.

use crate::hull::P2;

/// Mean and population standard deviation of `values` (0, 0 when empty).
pub fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let (n, sum) = values
        .clone()
        .fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
    if n == 0 {
        return (0.0, 0.0);
    }
    let mean = sum / n as f64;
    let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
    (mean, var.sqrt())
}

/// The q-quantile (0 ≤ q ≤ 1) with linear interpolation between order statistics, as numpy's
/// default; 0 for no values. Reorders `values`. Linear time: two selections, no sort.
pub fn quantile(values: &mut [f64], q: f64) -> f64 {
    let n = values.len();
    if n == 0 {
        return 0.0;
    }
    let pos = q * (n - 1) as f64;
    let k = pos as usize; // pos >= 0
    let frac = pos - k as f64;
    let (_, &mut lo, upper) = values.select_nth_unstable_by(k, f64::total_cmp);
    if frac == 0.0 || upper.is_empty() {
        return lo;
    }
    let hi = upper.iter().copied().fold(f64::INFINITY, f64::min);
    lo + (hi - lo) * frac
}

/// Hull vertices bucketed on a square grid over [-1, 1]², to count the samples near each vertex
/// in one pass over the samples (there are few vertices and many samples, most far from any).
pub struct VertexGrid {
    cell: f64,
    side: usize,
    /// Bucket b lists `entries[starts[b]..starts[b + 1]]`: (hull, vertex index, position).
    starts: Vec<usize>,
    entries: Vec<(usize, usize, P2)>,
    /// Whether any vertex lies in the 3×3 buckets around bucket b: most samples are far from
    /// every vertex and stop at this one look-up.
    near_any: Vec<bool>,
}

impl VertexGrid {
    /// Buckets every vertex of every hull; `cell` must be at least the search radius.
    pub fn new(hulls: &[&[P2]], cell: f64) -> Self {
        let side = (2.0 / cell).ceil() as usize;
        let bucket = |p: &P2| {
            let c = |v: f64| (((v + 1.0) / cell) as usize).min(side - 1); // v >= -1
            c(p[0]) * side + c(p[1])
        };
        let mut members: Vec<Vec<(usize, usize, P2)>> = vec![Vec::new(); side * side];
        for (h, hull) in hulls.iter().enumerate() {
            for (v, p) in hull.iter().enumerate() {
                members[bucket(p)].push((h, v, *p));
            }
        }
        let mut near_any = vec![false; side * side];
        for (b, m) in members.iter().enumerate() {
            if m.is_empty() {
                continue;
            }
            let (gx, gy) = (b / side, b % side);
            for x in gx.saturating_sub(1)..=(gx + 1).min(side - 1) {
                for y in gy.saturating_sub(1)..=(gy + 1).min(side - 1) {
                    near_any[x * side + y] = true;
                }
            }
        }
        let mut starts = Vec::with_capacity(side * side + 1);
        let mut entries = Vec::new();
        starts.push(0);
        for m in members {
            entries.extend(m);
            starts.push(entries.len());
        }
        VertexGrid {
            cell,
            side,
            starts,
            entries,
            near_any,
        }
    }

    /// Calls `f(hull, vertex)` for every vertex within `radius` (≤ the cell) of `p`.
    #[inline]
    pub fn near(&self, p: P2, radius: f64, mut f: impl FnMut(usize, usize)) {
        let c = |v: f64| (((v + 1.0) / self.cell) as isize).min(self.side as isize - 1); // v >= -1
        let (cx, cy) = (c(p[0]), c(p[1]));
        if !self.near_any[cx as usize * self.side + cy as usize] {
            return;
        }
        let r2 = radius * radius;
        for gx in (cx - 1).max(0)..=(cx + 1).min(self.side as isize - 1) {
            for gy in (cy - 1).max(0)..=(cy + 1).min(self.side as isize - 1) {
                let b = gx as usize * self.side + gy as usize;
                for &(h, v, q) in &self.entries[self.starts[b]..self.starts[b + 1]] {
                    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
                    if dx * dx + dy * dy <= r2 {
                        f(h, v);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_population_std_of_a_worked_set() {
        let (m, s) = mean_std([2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0].into_iter());
        assert_eq!((m, s), (5.0, 2.0));
    }

    #[test]
    fn quantile_interpolates_like_numpy() {
        let mut v = vec![4.0, 1.0, 3.0, 2.0];
        // numpy.percentile([1,2,3,4], 90) = 3.7
        assert!((quantile(&mut v, 0.9) - 3.7).abs() < 1e-12);
        assert_eq!(quantile(&mut vec![5.0], 0.999), 5.0);
        assert_eq!(quantile(&mut [], 0.5), 0.0);
        let mut w: Vec<f64> = (0..1001).map(|i| i as f64).rev().collect();
        assert!((quantile(&mut w, 0.999) - 999.0).abs() < 1e-9);
    }

    #[test]
    fn vertex_grid_finds_exactly_the_vertices_within_the_radius() {
        let spiral = |n: usize, scale: f64| -> Vec<P2> {
            (0..n)
                .map(|i| {
                    let a = i as f64 * 2.399_963_229_728_653;
                    let r = (i as f64 / n as f64).sqrt() * scale;
                    [r * a.cos(), r * a.sin()]
                })
                .collect()
        };
        let (h0, h1) = (spiral(300, 1.0), spiral(200, 0.7));
        let grid = VertexGrid::new(&[&h0, &h1], 0.05);
        for p in spiral(700, 0.99) {
            let mut found = Vec::new();
            grid.near(p, 0.05, |h, v| found.push((h, v)));
            found.sort();
            let mut brute = Vec::new();
            for (h, hull) in [&h0, &h1].iter().enumerate() {
                for (v, q) in hull.iter().enumerate() {
                    if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) <= 0.05 * 0.05 {
                        brute.push((h, v));
                    }
                }
            }
            assert_eq!(found, brute, "at {p:?}");
        }
    }
}
