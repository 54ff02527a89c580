//! The recording a build starts from, validated: shape, finite values in [-1, 1], increasing time.

use super::options::check;
use crate::hull::P2;
use crate::table::clip;

/// A validated recording: x–y, z (0 for a 2-axis recording) and time.
#[derive(Clone, Debug)]
pub struct Samples {
    pub xy: Vec<P2>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
    pub two_axis: bool,
}

/// Values this far outside [-1, 1] are rounding and are clipped; beyond it they are refused.
const RANGE_SLACK: f64 = 1e-9;

impl Samples {
    /// Checks rows of `cols` values (2 or 3) and optional times; clips rounding excess.
    pub fn new(
        xyz: &[f64],
        cols: usize,
        t: Option<&[f64]>,
        sample_rate: f64,
    ) -> Result<Self, String> {
        check(cols == 2 || cols == 3, || {
            format!("xyz must have 2 or 3 columns, got {cols}")
        })?;
        let n = xyz.len() / cols;
        check(n > 0, || "xyz has no samples".to_string())?;
        // One comparison a value finds NaN, infinities and values out of range alike (and
        // vectorises); the loop that names the first bad value runs only when there is one.
        let xyz = &xyz[..n * cols];
        if !xyz.iter().fold(true, |ok, &v| ok & in_range(v)) {
            return Err(first_bad_value(xyz, cols));
        }
        // The values are finite and within the slack of [-1, 1] now, so `clip` gives what
        // `f64::clamp` would, without the latter's test that its bounds are in order.
        let unit = |v: f64| clip(v, -1.0, 1.0);
        let rows = xyz.chunks_exact(cols);
        // One pass over the rows fills both columns' vectors.
        let (xy, z): (Vec<P2>, Vec<f64>) = if cols == 3 {
            rows.map(|r| ([unit(r[0]), unit(r[1])], unit(r[2]))).unzip()
        } else {
            (
                rows.map(|r| [unit(r[0]), unit(r[1])]).collect(),
                vec![0.0; n],
            )
        };
        let t = match t {
            None => {
                let last = (n - 1) as f64 / sample_rate;
                check(last.is_finite(), || {
                    format!(
                        "sample_rate {sample_rate:e} Hz is too small: the time of sample {} \
                         ({} / sample_rate) is not a finite number of seconds",
                        n - 1,
                        n - 1
                    )
                })?;
                (0..n).map(|i| i as f64 / sample_rate).collect()
            }
            Some(t) => {
                check(t.len() == n, || {
                    format!("t has {} values but xyz has {n} rows", t.len())
                })?;
                // Increasing times between two finite ends are all finite; the loop that names
                // the first bad one runs only when the check fails.
                let ordered = t.windows(2).fold(true, |ok, w| ok & increasing(w[0], w[1]));
                if !(ordered && t[0].is_finite() && t[n - 1].is_finite()) {
                    return Err(first_bad_time(t));
                }
                t.to_vec()
            }
        };
        Ok(Samples {
            xy,
            z,
            t,
            two_axis: cols == 2,
        })
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Finite and within [-1, 1] up to rounding (false for NaN).
#[inline]
fn in_range(v: f64) -> bool {
    v.abs() <= 1.0 + RANGE_SLACK
}

/// b comes after a (false when either is NaN).
#[inline]
fn increasing(a: f64, b: f64) -> bool {
    b > a
}

/// The message for the first value of `xyz` that is not finite or is outside [-1, 1].
fn first_bad_value(xyz: &[f64], cols: usize) -> String {
    let axis = ["x", "y", "z"];
    let (k, &v) = xyz
        .iter()
        .enumerate()
        .find(|(_, &v)| !in_range(v))
        .expect("a value failed the range check");
    let (i, c) = (k / cols, axis[k % cols]);
    if v.is_finite() {
        format!("xyz row {i} is outside [-1, 1]: {c} = {v}")
    } else {
        format!("xyz row {i} is not finite: {c} = {v}")
    }
}

/// The message for the first time that is not finite or not after the one before it.
fn first_bad_time(t: &[f64]) -> String {
    for (i, &v) in t.iter().enumerate() {
        if !v.is_finite() {
            return format!("t[{i}] is not finite: {v}");
        }
        if i > 0 && !increasing(t[i - 1], v) {
            let p = t[i - 1];
            return format!(
                "t must increase: t[{i}] = {v:.6} s is not after t[{}] = {p:.6} s",
                i - 1
            );
        }
    }
    unreachable!("a time failed the check")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_row_and_axis() {
        let err = Samples::new(&[0.0, 0.0, 0.0, 0.2, f64::NAN, 0.0], 3, None, 60.0).unwrap_err();
        assert!(err.contains("row 1") && err.contains("y"), "{err}");
        let err = Samples::new(&[0.0, 0.0, 1.5], 3, None, 60.0).unwrap_err();
        assert!(
            err.contains("outside [-1, 1]") && err.contains("z = 1.5"),
            "{err}"
        );
        let err = Samples::new(&[0.0; 6], 3, Some(&[0.0, 0.0]), 60.0).unwrap_err();
        assert!(err.contains("t[1]") && err.contains("t[0]"), "{err}");
        // Rounding excess is clipped, not refused.
        let s = Samples::new(&[1.0 + 1e-12, 0.0, 0.0], 3, None, 60.0).unwrap();
        assert_eq!(s.xy[0][0], 1.0);
    }

    #[test]
    fn the_first_bad_value_or_time_is_named_whatever_comes_after_it() {
        let err = Samples::new(&[0.0, 0.5, f64::INFINITY, 2.0], 2, None, 60.0).unwrap_err();
        assert_eq!(err, "xyz row 1 is not finite: x = inf");
        let err = Samples::new(&[0.0, -1.5, f64::NAN, 0.0], 2, None, 60.0).unwrap_err();
        assert_eq!(err, "xyz row 0 is outside [-1, 1]: y = -1.5");
        let t = [0.0, 1.0, f64::NAN, 0.5];
        let err = Samples::new(&[0.0; 8], 2, Some(&t), 60.0).unwrap_err();
        assert_eq!(err, "t[2] is not finite: NaN");
        let t = [0.0, 1.0, 2.0, f64::INFINITY];
        let err = Samples::new(&[0.0; 8], 2, Some(&t), 60.0).unwrap_err();
        assert_eq!(err, "t[3] is not finite: inf");
        let t = [0.0, 1.0, 1.0, 3.0];
        let err = Samples::new(&[0.0; 8], 2, Some(&t), 60.0).unwrap_err();
        assert!(err.starts_with("t must increase: t[2]"), "{err}");
        // A trailing partial row is not a sample, and is not checked.
        assert_eq!(
            Samples::new(&[0.1, 0.2, 9.0], 2, None, 60.0).unwrap().len(),
            1
        );
    }

    #[test]
    fn the_columns_are_the_rows_values_clipped() {
        // Rounding excess at both ends and a negative zero, as 3 columns and as 2.
        let xyz: Vec<f64> = (0..300)
            .map(|k| match k % 7 {
                0 => 1.0 + 1e-10,
                1 => -1.0 - 1e-10,
                2 => -0.0,
                _ => (k as f64 * 0.37).sin(),
            })
            .collect();
        for cols in [2, 3] {
            let s = Samples::new(&xyz, cols, None, 60.0).unwrap();
            let rows: Vec<&[f64]> = xyz.chunks_exact(cols).collect();
            let unit = |v: f64| v.clamp(-1.0, 1.0);
            let xy: Vec<P2> = rows.iter().map(|r| [unit(r[0]), unit(r[1])]).collect();
            let z: Vec<f64> = rows
                .iter()
                .map(|r| if cols == 3 { unit(r[2]) } else { 0.0 })
                .collect();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(s.xy.as_flattened()), bits(xy.as_flattened()), "{cols}");
            assert_eq!(bits(&s.z), bits(&z), "{cols}");
        }
    }

    #[test]
    fn a_sample_rate_whose_times_overflow_is_refused() {
        let err = Samples::new(&[0.0; 6], 3, None, 5e-324).unwrap_err();
        assert!(
            err.contains("sample_rate") && err.contains("too small"),
            "{err}"
        );
        assert!(Samples::new(&[0.0; 3], 3, None, 5e-324).is_ok()); // one sample at t = 0
    }
}
