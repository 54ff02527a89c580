//! ADR_s: blend the mapped command with its recent moving average, more so the more the raw
//! signal shakes (by its inflection frequency).

use std::collections::VecDeque;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingParams {
    /// Length of the moving average, in ticks.
    pub k: usize,
    /// Below this inflection frequency (Hz) no smoothing.
    pub f_lower: f64,
    /// At or above this, the output is the moving average alone.
    pub f_upper: f64,
}

impl SmoothingParams {
    pub fn validate(&self) -> Result<(), String> {
        if self.k == 0 {
            return Err("k must be at least 1 tick".into());
        }
        if !(self.f_lower.is_finite()
            && self.f_upper.is_finite()
            && 0.0 <= self.f_lower
            && self.f_lower < self.f_upper)
        {
            return Err(format!(
                "need 0 <= f_lower < f_upper, got f_lower = {}, f_upper = {}",
                self.f_lower, self.f_upper
            ));
        }
        Ok(())
    }

    /// α(f): 0 below f_lower, 1 at or above f_upper, linear between.
    #[inline]
    pub fn alpha(&self, f: f64) -> f64 {
        if f < self.f_lower {
            0.0
        } else if f >= self.f_upper {
            1.0
        } else {
            (f - self.f_lower) / (self.f_upper - self.f_lower)
        }
    }
}

/// Moving average of the last k mapped commands.
#[derive(Clone, Debug)]
pub struct MovingAverage {
    k: usize,
    history: VecDeque<[f64; 3]>,
}

impl MovingAverage {
    pub fn new(k: usize) -> Self {
        MovingAverage {
            k,
            history: VecDeque::with_capacity(k + 1),
        }
    }

    pub fn clear(&mut self) {
        self.history.clear();
    }

    /// Adds a value and returns the mean of the last k (fewer at the start).
    pub fn push(&mut self, v: [f64; 3]) -> [f64; 3] {
        self.history.push_back(v);
        if self.history.len() > self.k {
            self.history.pop_front();
        }
        // Summed afresh each tick: k is small and a running sum would drift.
        let n = self.history.len() as f64;
        let mut s = [0.0; 3];
        for h in &self.history {
            s[0] += h[0];
            s[1] += h[1];
            s[2] += h[2];
        }
        [s[0] / n, s[1] / n, s[2] / n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_follows_the_frequency_thresholds() {
        let p = SmoothingParams {
            k: 20,
            f_lower: 8.0,
            f_upper: 20.0,
        };
        assert_eq!(p.alpha(0.0), 0.0);
        assert_eq!(p.alpha(7.99), 0.0);
        assert_eq!(p.alpha(8.0), 0.0);
        assert!((p.alpha(14.0) - 0.5).abs() < 1e-15);
        assert_eq!(p.alpha(20.0), 1.0);
        assert_eq!(p.alpha(40.0), 1.0);
    }

    #[test]
    fn moving_average_covers_the_last_k_values() {
        let mut m = MovingAverage::new(3);
        assert_eq!(m.push([3.0, 0.0, 0.0]), [3.0, 0.0, 0.0]);
        assert_eq!(m.push([6.0, 0.0, 0.0]), [4.5, 0.0, 0.0]);
        m.push([0.0, 3.0, 0.0]);
        assert_eq!(m.push([0.0, 3.0, 3.0]), [2.0, 2.0, 1.0]);
    }
}
