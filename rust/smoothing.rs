//! ADR_s and its alternatives: a filter ũ of the mapped command, blended in by a weight α.
//!
//! The paper's α follows the raw signal's inflection frequency (0 below f_lower, 1 from
//! f_upper): smoothing only while the stick shakes. Every time constant here is in seconds,
//! and each tick's real dt is used, so the same settings behave alike at 60 Hz and at 1 kHz.
//! Whatever the filter: the output is exactly neutral once the mapped command has been exactly
//! neutral for `window` seconds, and it never leaves U.

use crate::lowpass::Lowpass;
use crate::moving_average::MovingAverage;
use crate::one_euro::{OneEuro, OneEuroParams};

/// Longest smoothing window accepted (s): a command averaged over more is not being driven.
pub const MAX_WINDOW_SECONDS: f64 = 10.0;
/// Highest filter cutoff accepted (Hz).
pub const MAX_CUTOFF: f64 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// The paper's moving average over `window` seconds.
    MovingAverage,
    OneEuro(OneEuroParams),
    /// 2nd-order Butterworth at this cutoff (Hz).
    Lowpass(f64),
}

impl Filter {
    pub fn name(&self) -> &'static str {
        match self {
            Filter::MovingAverage => "moving_average",
            Filter::OneEuro(_) => "one_euro",
            Filter::Lowpass(_) => "lowpass",
        }
    }
}

/// How much of the filtered command is blended in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Alpha {
    /// The paper's ramp on the inflection frequency f (Hz): 0 below f_lower, 1 from f_upper.
    Inflection { f_lower: f64, f_upper: f64 },
    /// A fixed weight in [0, 1].
    Fixed(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingParams {
    pub filter: Filter,
    pub alpha: Alpha,
    /// Seconds: the moving average's length, and for every filter how long the mapped command
    /// must have been exactly neutral for the output to be exactly neutral.
    pub window: f64,
}

fn in_range(name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), String> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(())
    } else {
        Err(format!("{name} must be in ({lo}, {hi}]{unit}, got {v}"))
    }
}

impl SmoothingParams {
    pub fn validate(&self) -> Result<(), String> {
        in_range("smooth_window", self.window, 0.0, MAX_WINDOW_SECONDS, " s")?;
        match self.alpha {
            Alpha::Inflection { f_lower, f_upper } => {
                if !(f_lower.is_finite()
                    && f_upper.is_finite()
                    && 0.0 <= f_lower
                    && f_lower < f_upper)
                {
                    return Err(format!(
                        "need 0 <= f_lower < f_upper, got f_lower = {f_lower}, f_upper = {f_upper}"
                    ));
                }
            }
            Alpha::Fixed(a) => {
                if !(0.0..=1.0).contains(&a) {
                    return Err(format!(
                        "alpha must be in [0, 1] or \"inflection\", got {a}"
                    ));
                }
            }
        }
        match self.filter {
            Filter::MovingAverage => {}
            Filter::Lowpass(fc) => in_range("cutoff", fc, 0.0, MAX_CUTOFF, " Hz")?,
            Filter::OneEuro(p) => {
                in_range("min_cutoff", p.min_cutoff, 0.0, MAX_CUTOFF, " Hz")?;
                in_range("d_cutoff", p.d_cutoff, 0.0, MAX_CUTOFF, " Hz")?;
                if !(p.beta.is_finite() && (0.0..=MAX_CUTOFF).contains(&p.beta)) {
                    return Err(format!(
                        "beta must be in [0, {MAX_CUTOFF}] Hz per unit/s, got {}",
                        p.beta
                    ));
                }
            }
        }
        Ok(())
    }

    /// α for inflection frequency f (Hz).
    #[inline]
    pub fn alpha(&self, f: f64) -> f64 {
        match self.alpha {
            Alpha::Fixed(a) => a,
            Alpha::Inflection { f_lower, f_upper } => {
                if f < f_lower {
                    0.0
                } else if f >= f_upper {
                    1.0
                } else {
                    (f - f_lower) / (f_upper - f_lower)
                }
            }
        }
    }
}

/// Puts the components in `which` of a filter's value and rate of change at rest on `value`.
pub(crate) fn settle(y: &mut [f64; 3], dy: &mut [f64; 3], which: [bool; 3], value: [f64; 3]) {
    for k in 0..3 {
        if which[k] {
            y[k] = value[k];
            dy[k] = 0.0;
        }
    }
}

#[derive(Clone, Debug)]
enum State {
    MovingAverage(MovingAverage),
    OneEuro(OneEuro),
    Lowpass(Lowpass),
}

/// The filter of one runtime, with the bookkeeping every filter shares: the tick length and
/// the exact-neutral rule.
#[derive(Clone, Debug)]
pub struct Smoother {
    p: SmoothingParams,
    state: State,
    last_t: Option<f64>,
    /// Running tick length, used when the clock gives no usable dt (only with the guard off).
    period: f64,
    /// Since when each component of the input has been exactly 0.
    zero_since: [Option<f64>; 3],
}

/// Tick length assumed until two ticks have been seen.
const DEFAULT_PERIOD: f64 = 1.0 / 60.0;

impl Smoother {
    pub fn new(p: SmoothingParams) -> Self {
        let state = match p.filter {
            Filter::MovingAverage => State::MovingAverage(MovingAverage::new(p.window)),
            Filter::OneEuro(q) => State::OneEuro(OneEuro::new(q)),
            Filter::Lowpass(fc) => State::Lowpass(Lowpass::new(fc)),
        };
        Smoother {
            p,
            state,
            last_t: None,
            period: DEFAULT_PERIOD,
            zero_since: [None; 3],
        }
    }

    pub fn params(&self) -> SmoothingParams {
        self.p
    }

    /// Forgets the history: the next value passes through unfiltered.
    pub fn clear(&mut self) {
        *self = Smoother::new(self.p);
    }

    /// Filters the mapped command `v` at time `t`; returns ũ, inside U.
    pub fn push(&mut self, t: f64, v: [f64; 3]) -> [f64; 3] {
        // A clock that gives no usable interval (only reachable with the guard off) counts as
        // one ordinary tick, so a stuck clock cannot freeze the filter.
        let dt = match self.last_t {
            Some(last) if t.is_finite() && t > last => {
                let dt = t - last;
                if dt < 10.0 * self.period {
                    self.period += 0.1 * (dt - self.period);
                }
                self.last_t = Some(t);
                dt
            }
            Some(last) => {
                let now = last + self.period;
                self.last_t = Some(now);
                return self.filter(now, self.period, v);
            }
            None => {
                self.last_t = t.is_finite().then_some(t).or(Some(0.0));
                self.period
            }
        };
        let now = self.last_t.unwrap_or(t);
        self.filter(now, dt, v)
    }

    fn filter(&mut self, t: f64, dt: f64, v: [f64; 3]) -> [f64; 3] {
        let mut settled = [false; 3];
        for k in 0..3 {
            if v[k] == 0.0 {
                let since = *self.zero_since[k].get_or_insert(t - dt);
                settled[k] = t - since >= self.p.window - 1e-9;
            } else {
                self.zero_since[k] = None;
            }
        }
        let mut out = match &mut self.state {
            State::MovingAverage(m) => m.push(t, dt, v),
            State::OneEuro(f) => {
                let out = f.push(dt, v);
                f.settle(settled, v);
                out
            }
            State::Lowpass(f) => {
                let out = f.push(dt, v);
                f.settle(settled, v);
                out
            }
        };
        for k in 0..3 {
            if settled[k] {
                out[k] = 0.0;
            }
        }
        out.map(|x| x.clamp(-1.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(filter: Filter) -> SmoothingParams {
        SmoothingParams {
            filter,
            alpha: Alpha::Inflection {
                f_lower: 8.0,
                f_upper: 20.0,
            },
            window: 1.0 / 3.0,
        }
    }

    fn filters() -> [Filter; 3] {
        [
            Filter::MovingAverage,
            Filter::OneEuro(OneEuroParams {
                min_cutoff: 1.0,
                beta: 1.0,
                d_cutoff: 1.0,
            }),
            Filter::Lowpass(2.0),
        ]
    }

    #[test]
    fn alpha_follows_the_frequency_thresholds() {
        let p = params(Filter::MovingAverage);
        assert_eq!(p.alpha(0.0), 0.0);
        assert_eq!(p.alpha(7.99), 0.0);
        assert_eq!(p.alpha(8.0), 0.0);
        assert!((p.alpha(14.0) - 0.5).abs() < 1e-15);
        assert_eq!(p.alpha(20.0), 1.0);
        assert_eq!(p.alpha(40.0), 1.0);
    }

    #[test]
    fn every_filter_is_exactly_neutral_once_the_input_has_been_for_the_window() {
        for rate in [60.0, 1000.0] {
            for f in filters() {
                let mut s = Smoother::new(params(f));
                let n = (rate * 2.0) as usize;
                for i in 0..n {
                    s.push(i as f64 / rate, [0.9, -0.9, 0.4]);
                }
                let t0 = n as f64 / rate;
                let mut i = 0;
                loop {
                    let t = t0 + i as f64 / rate;
                    let out = s.push(t, [0.0; 3]);
                    if t - t0 >= 1.0 / 3.0 + 1.0 / rate {
                        assert_eq!(out, [0.0; 3], "{f:?} at {rate} Hz");
                        break;
                    }
                    i += 1;
                }
            }
        }
    }

    #[test]
    fn every_filter_stays_inside_u_through_steps_and_broken_clocks() {
        for f in filters() {
            let mut s = Smoother::new(params(f));
            let mut clock = 0.0;
            for i in 0..3000 {
                let v = if (i / 37) % 2 == 0 {
                    [1.0, -1.0, 1.0]
                } else {
                    [-1.0, 1.0, -1.0]
                };
                clock += if i % 101 == 2 { 1e9 } else { 0.001 };
                let t = match i % 101 {
                    0 => f64::NAN,
                    1 => clock - 1.0,
                    _ => clock,
                };
                let out = s.push(t, v);
                assert!(
                    out.iter().all(|x| x.is_finite() && x.abs() <= 1.0),
                    "{f:?}: {out:?}"
                );
            }
        }
    }
}
