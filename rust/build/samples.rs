//! The recording a build starts from, validated: shape, finite values in [-1, 1], increasing time.

use super::options::check;
use crate::hull::P2;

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
        let axis = ["x", "y", "z"];
        let mut xy = Vec::with_capacity(n);
        let mut z = Vec::with_capacity(n);
        for (i, row) in xyz.chunks_exact(cols).enumerate() {
            for (c, &v) in row.iter().enumerate() {
                check(v.is_finite(), || {
                    format!("xyz row {i} is not finite: {} = {v}", axis[c])
                })?;
                check(v.abs() <= 1.0 + RANGE_SLACK, || {
                    format!("xyz row {i} is outside [-1, 1]: {} = {v}", axis[c])
                })?;
            }
            let clip = |v: f64| v.clamp(-1.0, 1.0);
            xy.push([clip(row[0]), clip(row[1])]);
            z.push(if cols == 3 { clip(row[2]) } else { 0.0 });
        }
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
                for (i, &v) in t.iter().enumerate() {
                    check(v.is_finite(), || format!("t[{i}] is not finite: {v}"))?;
                    if i > 0 {
                        let p = t[i - 1];
                        check(v > p, || {
                            format!(
                                "t must increase: t[{i}] = {v:.6} s is not after t[{}] = {p:.6} s",
                                i - 1
                            )
                        })?;
                    }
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
    fn a_sample_rate_whose_times_overflow_is_refused() {
        let err = Samples::new(&[0.0; 6], 3, None, 5e-324).unwrap_err();
        assert!(
            err.contains("sample_rate") && err.contains("too small"),
            "{err}"
        );
        assert!(Samples::new(&[0.0; 3], 3, None, 5e-324).is_ok()); // one sample at t = 0
    }
}
