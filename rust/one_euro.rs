//! The 1€ filter (Casiez, Roussel and Vogel, CHI 2012): a first-order low-pass whose cutoff
//! rises with speed, so that slow, fine movement is smoothed hard and fast movement lags little.
//!
//! x–y share one speed, the norm of the filtered x–y velocity: filtering each axis on its own
//! speed would smooth a diagonal move more on its slower axis and bend it. The twist has its own.

use std::f64::consts::PI;

use crate::smoothing::settle;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OneEuroParams {
    /// Cutoff (Hz) at rest.
    pub min_cutoff: f64,
    /// How fast the cutoff rises with speed (Hz per unit/s).
    pub beta: f64,
    /// Cutoff (Hz) of the low-pass on the velocity the speed is taken from.
    pub d_cutoff: f64,
}

/// Weight of the new sample in a first-order low-pass at `cutoff` Hz over `dt` seconds.
#[inline]
fn weight(cutoff: f64, dt: f64) -> f64 {
    let tau = 1.0 / (2.0 * PI * cutoff);
    1.0 / (1.0 + tau / dt)
}

#[derive(Clone, Debug)]
pub struct OneEuro {
    p: OneEuroParams,
    /// Filtered position, filtered velocity and the previous raw sample; None until the first.
    state: Option<([f64; 3], [f64; 3], [f64; 3])>,
}

impl OneEuro {
    pub fn new(p: OneEuroParams) -> Self {
        OneEuro { p, state: None }
    }

    pub fn clear(&mut self) {
        self.state = None;
    }

    /// Sets the components in `which` to exactly `value`, at rest.
    pub fn settle(&mut self, which: [bool; 3], value: [f64; 3]) {
        if let Some((x, dx, _)) = &mut self.state {
            settle(x, dx, which, value);
        }
    }

    /// Filters the sample `v` that arrived `dt` seconds after the previous one.
    pub fn push(&mut self, dt: f64, v: [f64; 3]) -> [f64; 3] {
        let Some((x, dx, prev)) = &mut self.state else {
            self.state = Some((v, [0.0; 3], v));
            return v;
        };
        // The velocity from consecutive raw samples: the same speed at any tick rate (taking
        // it against the filtered position instead would grow with the rate).
        let wd = weight(self.p.d_cutoff, dt);
        for k in 0..3 {
            dx[k] += wd * ((v[k] - prev[k]) / dt - dx[k]);
        }
        *prev = v;
        let speed_xy = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
        let w_xy = weight(self.p.min_cutoff + self.p.beta * speed_xy, dt);
        let w_z = weight(self.p.min_cutoff + self.p.beta * dx[2].abs(), dt);
        for (k, w) in [(0, w_xy), (1, w_xy), (2, w_z)] {
            x[k] += w * (v[k] - x[k]);
        }
        *x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter() -> OneEuro {
        OneEuro::new(OneEuroParams {
            min_cutoff: 1.0,
            beta: 5.0,
            d_cutoff: 1.0,
        })
    }

    #[test]
    fn at_rest_it_is_a_first_order_low_pass_at_min_cutoff() {
        let mut f = OneEuro::new(OneEuroParams {
            min_cutoff: 1.0,
            beta: 0.0,
            d_cutoff: 1.0,
        });
        f.push(0.01, [0.0; 3]);
        let out = f.push(0.01, [1.0, 0.0, 0.0]);
        let tau = 1.0 / (2.0 * PI);
        assert!((out[0] - 1.0 / (1.0 + tau / 0.01)).abs() < 1e-12);
    }

    #[test]
    fn a_diagonal_move_stays_diagonal() {
        // Equal x and y steps: one shared speed gives equal outputs, so the path is not bent
        // even though each axis alone would be as fast as the other.
        let mut f = filter();
        f.push(0.01, [0.0; 3]);
        for i in 1..50 {
            let s = 0.3 * i as f64 / 50.0;
            let out = f.push(0.01, [s, 0.5 * s, 0.0]);
            assert!((out[1] - 0.5 * out[0]).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn faster_movement_lags_less() {
        let lag = |speed: f64| {
            let mut f = filter();
            let mut out = [0.0; 3];
            for i in 0..200 {
                out = f.push(0.001, [speed * i as f64 * 0.001, 0.0, 0.0]);
            }
            speed * 0.199 - out[0]
        };
        // Position error over speed is the lag in seconds.
        assert!(lag(2.0) / 2.0 < 0.5 * lag(0.05) / 0.05);
    }

    #[test]
    fn any_tick_length_stays_between_the_old_output_and_the_input() {
        let mut f = filter();
        f.push(0.01, [0.5; 3]);
        for dt in [1e-9, 1e-3, 1.0, 1e9, 1e300] {
            let out = f.push(dt, [-0.5; 3]);
            assert!(
                out.iter().all(|v| (-0.5..=0.5).contains(v)),
                "{dt}: {out:?}"
            );
        }
    }
}
