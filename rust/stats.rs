//! Small statistics the bias profile needs: moments, a quantile, and sample support near points.

use crate::hull::P2;

/// Mean and population standard deviation of `values` (0, 0 when empty).
pub fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let (n, sum) = values.clone().fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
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
    let k = pos.floor() as usize;
    let frac = pos - k as f64;
    let (_, &mut lo, upper) = values.select_nth_unstable_by(k, f64::total_cmp);
    if frac == 0.0 || upper.is_empty() {
        return lo;
    }
    let hi = upper.iter().copied().fold(f64::INFINITY, f64::min);
    lo + (hi - lo) * frac
}

/// Points bucketed on a square grid over [-1, 1]², for counting points near a location.
pub struct PointGrid<'a> {
    points: &'a [P2],
    cell: f64,
    side: usize,
    /// Start of each bucket in `order` (counting sort), one extra entry at the end.
    starts: Vec<usize>,
    order: Vec<usize>,
}

impl<'a> PointGrid<'a> {
    pub fn new(points: &'a [P2], cell: f64) -> Self {
        let side = (2.0 / cell).ceil() as usize;
        let bucket = |p: &P2| {
            let c = |v: f64| (((v + 1.0) / cell).floor().max(0.0) as usize).min(side - 1);
            c(p[0]) * side + c(p[1])
        };
        let mut starts = vec![0usize; side * side + 1];
        for p in points {
            starts[bucket(p) + 1] += 1;
        }
        for i in 0..side * side {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut order = vec![0usize; points.len()];
        for (i, p) in points.iter().enumerate() {
            let b = bucket(p);
            order[fill[b]] = i;
            fill[b] += 1;
        }
        PointGrid { points, cell, side, starts, order }
    }

    /// How many points lie within `radius` (≤ the grid cell) of `at`.
    pub fn count_within(&self, at: P2, radius: f64) -> usize {
        let c = |v: f64| ((v + 1.0) / self.cell).floor() as isize;
        let (cx, cy) = (c(at[0]), c(at[1]));
        let r2 = radius * radius;
        let mut n = 0;
        for gx in cx - 1..=cx + 1 {
            for gy in cy - 1..=cy + 1 {
                if gx < 0 || gy < 0 || gx >= self.side as isize || gy >= self.side as isize {
                    continue;
                }
                let b = gx as usize * self.side + gy as usize;
                n += self.order[self.starts[b]..self.starts[b + 1]]
                    .iter()
                    .filter(|&&i| {
                        let p = self.points[i];
                        let (dx, dy) = (p[0] - at[0], p[1] - at[1]);
                        dx * dx + dy * dy <= r2
                    })
                    .count();
            }
        }
        n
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
    fn grid_counts_match_a_brute_force_count() {
        let pts: Vec<P2> = (0..2000)
            .map(|i| {
                let a = i as f64 * 2.399_963_229_728_653;
                let r = (i as f64 / 2000.0).sqrt();
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let grid = PointGrid::new(&pts, 0.05);
        for at in [[0.0, 0.0], [0.7, -0.7], [1.0, 0.0], [-0.33, 0.41], [-1.0, -1.0]] {
            let brute = pts.iter().filter(|p| (p[0] - at[0]).powi(2) + (p[1] - at[1]).powi(2) <= 0.05 * 0.05).count();
            assert_eq!(grid.count_within(at, 0.05), brute, "at {at:?}");
        }
    }
}
