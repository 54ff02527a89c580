//! Small statistics the bias profile needs: moments and a quantile.

/// Mean and population standard deviation of each column of `rows` (0, 0 when empty). Each
/// column is summed in row order, as on its own; the columns share the passes over the rows.
pub fn mean_std<const N: usize>(rows: impl Iterator<Item = [f64; N]> + Clone) -> [(f64, f64); N] {
    let (n, sum) = rows.clone().fold((0usize, [0.0; N]), |(n, mut s), r| {
        (0..N).for_each(|c| s[c] += r[c]);
        (n + 1, s)
    });
    if n == 0 {
        return [(0.0, 0.0); N];
    }
    let mean = sum.map(|s| s / n as f64);
    let var = rows.fold([0.0; N], |mut v, r| {
        (0..N).for_each(|c| v[c] += (r[c] - mean[c]) * (r[c] - mean[c]));
        v
    });
    std::array::from_fn(|c| (mean[c], (var[c] / n as f64).sqrt()))
}

/// The q-quantile (0 ≤ q ≤ 1) with linear interpolation between order statistics, as numpy's
/// default; 0 for no values. Reorders `values`. Linear time: the two order statistics it needs
/// are found among the values between two bounds read off a sparse sample (one pass of
/// comparisons), or by selection over all values when the bounds miss them.
pub fn quantile(values: &mut [f64], q: f64) -> f64 {
    let n = values.len();
    if n == 0 {
        return 0.0;
    }
    let pos = q * (n - 1) as f64;
    let k = pos as usize; // pos >= 0
    let frac = pos - k as f64;
    let need = if frac == 0.0 || k + 1 >= n { 1 } else { 2 };
    let (lo, hi) = match banded(values, k, need) {
        Some(pair) => pair,
        None => {
            let (_, &mut lo, upper) = values.select_nth_unstable_by(k, f64::total_cmp);
            let hi = upper.iter().copied().fold(f64::INFINITY, f64::min);
            (lo, hi)
        }
    };
    if need == 1 {
        return lo;
    }
    lo + (hi - lo) * frac
}

/// Values below this many are selected directly.
const BANDED_FROM: usize = 4096;

/// Order statistics k (and k + 1 when `need` is 2) of `values` in `f64::total_cmp` order, from
/// the values between two bounds taken around rank k in every 16th value; None when there are
/// too few values or the bounds do not hold the ranks (then the caller selects over all).
fn banded(values: &[f64], k: usize, need: usize) -> Option<(f64, f64)> {
    use std::cmp::Ordering::{Greater, Less};
    let n = values.len();
    if n < BANDED_FROM {
        return None;
    }
    let mut sample: Vec<f64> = values.iter().step_by(16).copied().collect();
    let m = sample.len();
    // k's rank in the sample, with a margin of several standard deviations of a sample rank.
    let at = (k as f64 / n as f64 * m as f64) as usize;
    let margin = 4 * ((m as f64).sqrt() as usize) + 4;
    let below = at.saturating_sub(margin);
    let above = (at + margin).min(m - 1);
    sample.sort_unstable_by(f64::total_cmp);
    // At the sample's ends the band is open: the least and greatest doubles in total order.
    let low = if below == 0 {
        f64::from_bits(u64::MAX)
    } else {
        sample[below]
    };
    let high = if above == m - 1 {
        f64::from_bits(i64::MAX as u64)
    } else {
        sample[above]
    };
    let mut under = 0usize;
    let mut band = Vec::with_capacity(4 * margin * 16);
    for &v in values {
        if v.total_cmp(&low) == Less {
            under += 1;
        } else if v.total_cmp(&high) != Greater {
            band.push(v);
        }
    }
    // The ranks k (and k + 1) must fall inside the band.
    if under > k || k + need > under + band.len() {
        return None;
    }
    let (_, &mut lo, upper) = band.select_nth_unstable_by(k - under, f64::total_cmp);
    let hi = upper.iter().copied().fold(f64::INFINITY, f64::min);
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_population_std_of_a_worked_set() {
        let [(m, s)] = mean_std(
            [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]
                .map(|v| [v])
                .into_iter(),
        );
        assert_eq!((m, s), (5.0, 2.0));
        assert_eq!(mean_std(std::iter::empty::<[f64; 3]>()), [(0.0, 0.0); 3]);
    }

    /// The definition, one column at a time: sum in order, then the squared deviations.
    fn column_mean_std(values: &[f64]) -> (f64, f64) {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        (mean, var.sqrt())
    }

    #[test]
    fn columns_together_have_the_bits_of_each_column_alone() {
        // Values whose sums depend on the order of addition: any other order shows in the bits.
        let mut next = crate::test_rng::uniform(0x9E37_79B9_7F4A_7C15);
        let rows: Vec<[f64; 3]> = (0..10_001)
            .map(|i| {
                [
                    next() * 1e8,
                    next() - 0.5,
                    if i % 2 == 0 { 1e-9 } else { 1.0 },
                ]
            })
            .collect();
        let together = mean_std(rows.iter().copied());
        for (c, &got) in together.iter().enumerate() {
            let column: Vec<f64> = rows.iter().map(|r| r[c]).collect();
            let want = column_mean_std(&column);
            assert_eq!(got.0.to_bits(), want.0.to_bits(), "column {c} mean");
            assert_eq!(got.1.to_bits(), want.1.to_bits(), "column {c} std");
        }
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

    /// The definition: sort, then interpolate between the two order statistics.
    fn sorted_quantile(values: &[f64], q: f64) -> f64 {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let pos = q * (v.len() - 1) as f64;
        let k = pos as usize;
        let frac = pos - k as f64;
        if frac == 0.0 || k + 1 >= v.len() {
            v[k]
        } else {
            v[k] + (v[k + 1] - v[k]) * frac
        }
    }

    #[test]
    fn the_banded_quantile_equals_the_sorted_one_on_large_inputs() {
        let mut next = crate::test_rng::uniform(0x2545_F491_4F6C_DD1D);
        for (case, n) in [4096usize, 5000, 50_000, 200_001].into_iter().enumerate() {
            let mut values: Vec<f64> = (0..n)
                .map(|i| match case {
                    0 => (i % 7) as f64, // many ties
                    1 => next().powi(8), // a long tail
                    2 => next() * 3.0,
                    _ => (n - i) as f64, // in reverse order
                })
                .collect();
            if case == 2 {
                values[17] = f64::INFINITY; // a speed over a zero-length step
            }
            for q in [0.0, 0.5, 0.9, 0.999, 1.0] {
                let expected = sorted_quantile(&values, q);
                let got = quantile(&mut values.clone(), q);
                assert!(
                    got == expected || (got.is_nan() && expected.is_nan()),
                    "n {n} q {q}: {got} vs {expected}"
                );
            }
        }
    }
}
