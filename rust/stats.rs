//! Small statistics the bias profile needs: moments and a quantile.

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
        assert_eq!(quantile(&mut [5.0], 0.999), 5.0);
        assert_eq!(quantile(&mut [], 0.5), 0.0);
        let mut w: Vec<f64> = (0..1001).map(|i| i as f64).rev().collect();
        assert!((quantile(&mut w, 0.999) - 999.0).abs() < 1e-9);
    }
}
