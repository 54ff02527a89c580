//! A 2nd-order Butterworth low-pass at a cutoff in Hz, solved exactly over each tick's own dt.
//!
//! The continuous filter y'' = ω²(u - y) - √2 ω y' (ω = 2π cutoff) is advanced from the last
//! tick to this one with the new sample held over the interval; the closed-form solution of the
//! damped oscillator makes it exact for any dt, irregular or huge, and never unstable (a biquad
//! designed for one rate would be wrong at every other and needs care when its dt varies).

use std::f64::consts::{PI, SQRT_2};

use crate::smoothing::settle;

#[derive(Clone, Debug)]
pub struct Lowpass {
    omega: f64,
    /// Output and its rate of change; None until the first sample.
    state: Option<([f64; 3], [f64; 3])>,
}

impl Lowpass {
    pub fn new(cutoff: f64) -> Self {
        Lowpass {
            omega: 2.0 * PI * cutoff,
            state: None,
        }
    }

    pub fn clear(&mut self) {
        self.state = None;
    }

    /// Sets the components in `which` to exactly `value`, at rest.
    pub fn settle(&mut self, which: [bool; 3], value: [f64; 3]) {
        if let Some((y, dy)) = &mut self.state {
            settle(y, dy, which, value);
        }
    }

    /// Advances by `dt` seconds with input `u` held over them; returns the output.
    pub fn push(&mut self, dt: f64, u: [f64; 3]) -> [f64; 3] {
        let Some((y, dy)) = &mut self.state else {
            self.state = Some((u, [0.0; 3]));
            return u;
        };
        // ζ = 1/√2: decay rate σ and damped frequency ω_d are both ω/√2.
        let s = self.omega / SQRT_2;
        let decay = (-s * dt).exp();
        let (c, sn) = if decay == 0.0 {
            (0.0, 0.0) // settled; avoids cos/sin of a huge argument
        } else {
            let a = s * dt;
            (a.cos(), a.sin())
        };
        for k in 0..3 {
            let (e, de) = (y[k] - u[k], dy[k]);
            let e1 = decay * (e * c + (de + s * e) / s * sn);
            let de1 = decay * (de * c - (s * de + self.omega * self.omega * e) / s * sn);
            y[k] = u[k] + e1;
            dy[k] = de1;
        }
        *y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state gain at `f` Hz, fed at `rate` Hz.
    fn gain(cutoff: f64, f: f64, rate: f64) -> f64 {
        let mut lp = Lowpass::new(cutoff);
        let n = (20.0 * rate) as usize;
        let mut peak: f64 = 0.0;
        for i in 0..n {
            let t = i as f64 / rate;
            let out = lp.push(1.0 / rate, [(2.0 * PI * f * t).sin(), 0.0, 0.0]);
            if t > 10.0 {
                peak = peak.max(out[0].abs());
            }
        }
        peak
    }

    #[test]
    fn gain_is_the_butterworth_response_at_any_rate() {
        for rate in [250.0, 1000.0, 5000.0] {
            for f in [0.5, 2.0, 5.0, 8.0] {
                let want = 1.0 / (1.0 + (f / 2.0f64).powi(4)).sqrt();
                let got = gain(2.0, f, rate);
                // The hold on the input adds a half-tick delay, no change of gain to speak of.
                assert!(
                    (got - want).abs() < 0.02 * want + 2e-3,
                    "{rate} Hz, {f} Hz: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn a_step_settles_and_huge_ticks_are_harmless() {
        let mut lp = Lowpass::new(3.0);
        lp.push(0.001, [0.0; 3]);
        let mut out = [0.0; 3];
        for _ in 0..2000 {
            out = lp.push(0.001, [1.0, -1.0, 0.5]);
        }
        assert!((out[0] - 1.0).abs() < 1e-9 && (out[1] + 1.0).abs() < 1e-9);
        for dt in [1e-12, 1e3, 1e300] {
            let out = lp.push(dt, [0.2; 3]);
            assert!(
                out.iter().all(|v| v.is_finite() && v.abs() <= 1.0 + 1e-9),
                "{out:?}"
            );
        }
    }
}
