//! Inflection frequency: how often the x–y path turns sharply, in Hz.
//!
//! One streaming counter serves both uses: omission feeds it a whole recording, the runtime
//! feeds it one sample per tick. Because it works on a fixed-rate resampling of the signal over
//! time, the result does not depend on the rate the samples arrive at.

use std::collections::VecDeque;

/// Parameters of the inflection-frequency definition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InflectionParams {
    /// Resampling rate in Hz.
    pub f_rate: f64,
    /// Number of resampled steps the count runs over.
    pub window: usize,
    /// A turn of at least this many degrees between consecutive steps is an inflection.
    pub turn_deg: f64,
    /// Steps shorter than this carry no direction and are skipped.
    pub min_step: f64,
}

/// Largest resampling rate and window accepted: far beyond any joystick's bandwidth, so a value
/// past them is a typo (and the window's memory stays small).
pub const MAX_F_RATE: f64 = 10_000.0;
pub const MAX_WINDOW: usize = 100_000;

impl InflectionParams {
    /// Refuses values that make no sensible definition, naming the option and the range.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.f_rate.is_finite() && self.f_rate > 0.0 && self.f_rate <= MAX_F_RATE) {
            return Err(format!(
                "f_rate must be in (0, {MAX_F_RATE}] Hz, got {}",
                self.f_rate
            ));
        }
        if !(1..=MAX_WINDOW).contains(&self.window) {
            return Err(format!(
                "window must be between 1 and {MAX_WINDOW} resampled steps, got {}",
                self.window
            ));
        }
        if !(self.turn_deg.is_finite() && self.turn_deg > 0.0 && self.turn_deg <= 180.0) {
            return Err(format!(
                "turn_deg must be in (0, 180], got {}",
                self.turn_deg
            ));
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return Err(format!(
                "min_step must be a non-negative number, got {}",
                self.min_step
            ));
        }
        Ok(())
    }
}

impl Default for InflectionParams {
    fn default() -> Self {
        InflectionParams {
            f_rate: 40.0,
            window: 20,
            turn_deg: 30.0,
            min_step: 1e-3,
        }
    }
}

/// Streaming inflection counter over a signal resampled at `f_rate`.
#[derive(Clone, Debug)]
pub struct InflectionCounter {
    p: InflectionParams,
    /// The definition's thresholds in the form the hot loop compares: a turn is an
    /// inflection when its cosine is at most cos(turn_deg), a step counts when |v|² ≥ min_step².
    turn_cos: f64,
    min_step_sq: f64,
    /// Start time and number of resampled instants emitted so far.
    t0: f64,
    emitted: u64,
    last_raw: Option<(f64, [f64; 2])>,
    last_resampled: [f64; 2],
    /// The last step long enough to have a direction, with its squared length.
    last_step: Option<([f64; 2], f64)>,
    /// Indices (resampled instant numbers) of the inflections among the last `window` steps:
    /// memory grows with inflections found, never with the window or the time skipped.
    inflections: VecDeque<u64>,
    /// `inflections.len()` when `frequency` was last worked out, and that frequency: it
    /// changes only with the count, so most pushes need no division for it.
    counted: usize,
    freq: f64,
}

impl InflectionCounter {
    pub fn new(p: InflectionParams) -> Self {
        // The 1e-9° slack makes a turn of exactly turn_deg count despite rounding.
        Self::fresh(
            p,
            (p.turn_deg - 1e-9).to_radians().cos(),
            p.min_step * p.min_step,
        )
    }

    fn fresh(p: InflectionParams, turn_cos: f64, min_step_sq: f64) -> Self {
        InflectionCounter {
            p,
            turn_cos,
            min_step_sq,
            t0: 0.0,
            emitted: 0,
            last_raw: None,
            last_resampled: [0.0, 0.0],
            last_step: None,
            inflections: VecDeque::new(),
            counted: 0,
            freq: 0.0,
        }
    }

    pub fn params(&self) -> InflectionParams {
        self.p
    }

    /// Forgets everything: the next sample starts a new signal.
    pub fn reset(&mut self) {
        let mut inflections = std::mem::take(&mut self.inflections);
        inflections.clear(); // keeps its memory
        *self = InflectionCounter {
            inflections,
            ..Self::fresh(self.p, self.turn_cos, self.min_step_sq)
        };
    }

    /// Starts a new signal at this sample. Out of line: the compiler would otherwise compute
    /// the cosine of `new` on every push, ahead of the test that almost never calls it.
    #[cold]
    #[inline(never)]
    fn restart(&mut self, t: f64, xy: [f64; 2]) -> f64 {
        self.reset();
        self.push(t, xy)
    }

    /// The inflection frequency (Hz) at the latest resampled instant.
    pub fn frequency(&self) -> f64 {
        self.freq
    }

    /// Feeds one raw sample and returns the frequency at the latest resampled instant at or
    /// before `t`. Samples whose time does not advance are ignored.
    pub fn push(&mut self, t: f64, xy: [f64; 2]) -> f64 {
        if !(t.is_finite() && xy[0].is_finite() && xy[1].is_finite()) {
            return self.frequency();
        }
        let Some((t_prev, p_prev)) = self.last_raw else {
            self.t0 = t;
            self.emitted = 1;
            self.last_resampled = xy;
            self.last_raw = Some((t, xy));
            return self.frequency();
        };
        if t <= t_prev {
            return self.frequency();
        }
        let Some(last_index) = self.last_instant(t) else {
            // Past where instants are countable exactly: no history can matter, start afresh.
            return self.restart(t, xy);
        };
        let (t0, rate) = (self.t0, self.p.f_rate);
        let instant = |j: u64| t0 + j as i64 as f64 / rate;
        // Within one raw interval every step after the first lies on one straight segment:
        // the second and later steps repeat each other and turn by nothing, so none of them is
        // an inflection. Skip from the second to the last at once (a clock jump of days, or a
        // high f_rate, would otherwise step through millions of instants per sample).
        let mut steps_here = 0u64;
        while self.emitted <= last_index {
            if steps_here == 2 && self.emitted < last_index {
                self.emitted = last_index;
                self.last_resampled = interpolate(t_prev, p_prev, t, xy, instant(last_index - 1));
            }
            let q = interpolate(t_prev, p_prev, t, xy, instant(self.emitted));
            self.step_to(q, self.emitted);
            self.emitted += 1;
            steps_here += 1;
        }
        if steps_here > 0 {
            self.trim_window();
        }
        self.last_raw = Some((t, xy));
        self.freq
    }

    /// Feeds samples on from the last one `push` took for as long as each is the common case
    /// (finite, later than the one before, at most one resampled instant since it), writing
    /// each frequency to `out`; returns how many it took. Exactly `push` on those samples, in
    /// a loop that keeps the last sample at hand and skips the cases it leaves to `push`.
    fn push_steady(&mut self, t: &[f64], xy: &[[f64; 2]], out: &mut [f64]) -> usize {
        let Some(mut last) = self.last_raw else {
            return 0;
        };
        let n = t.len().min(xy.len()).min(out.len());
        let (t, xy, out) = (&t[..n], &xy[..n], &mut out[..n]);
        let mut taken = 0;
        while taken < n {
            let (ti, q) = (t[taken], xy[taken]);
            // Later than the last sample (so not NaN), and finite.
            let finite = |v: f64| v.abs() < f64::INFINITY;
            if !(ti > last.0 && ti < f64::INFINITY && finite(q[0]) && finite(q[1])) {
                break;
            }
            match self.last_instant(ti) {
                Some(j) if j < self.emitted => {}
                Some(j) if j == self.emitted => {
                    let s = self.t0 + j as i64 as f64 / self.p.f_rate;
                    self.step_to(interpolate(last.0, last.1, ti, q, s), j);
                    self.emitted += 1;
                    self.trim_window();
                }
                _ => break,
            }
            last = (ti, q);
            out[taken] = self.freq;
            taken += 1;
        }
        self.last_raw = Some(last);
        taken
    }

    /// The number of the latest resampled instant at or before `t` (after the first sample),
    /// or None when it is past 2^52, where instants are no longer countable exactly.
    #[inline]
    fn last_instant(&self, t: f64) -> Option<u64> {
        // A hair of slack so that t exactly on an instant counts.
        let position = (t - self.t0) * self.p.f_rate + 1e-9;
        // 0 < position < 2^52: truncation through i64 is floor and exact, and one instruction
        // (through u64 it is a dozen). Instant numbers below 2^52 convert back the same way.
        (position < 2f64.powi(52)).then_some(position as i64 as u64)
    }

    /// Drops the inflections that have left the window of the latest instant, and updates the
    /// frequency (which changes only with their count, so most calls need no division).
    #[inline]
    fn trim_window(&mut self) {
        let latest = self.emitted - 1;
        while self
            .inflections
            .front()
            .is_some_and(|&j| j + self.p.window as u64 <= latest)
        {
            self.inflections.pop_front();
        }
        if self.inflections.len() != self.counted {
            self.counted = self.inflections.len();
            self.freq = self.counted as f64 * self.p.f_rate / self.p.window as f64;
        }
    }

    /// The step to resampled instant `j` at position `q`.
    #[inline]
    fn step_to(&mut self, q: [f64; 2], j: u64) {
        let v = [q[0] - self.last_resampled[0], q[1] - self.last_resampled[1]];
        self.last_resampled = q;
        let vv = v[0] * v[0] + v[1] * v[1];
        if vv >= self.min_step_sq {
            if self
                .last_step
                .is_some_and(|(a, aa)| turn_cosine(a, aa, v, vv) <= self.turn_cos)
            {
                self.inflections.push_back(j);
            }
            self.last_step = Some((v, vv));
        }
    }
}

/// Linear interpolation between two raw samples, in the same arithmetic as numpy.interp, and
/// held at the end sample past it.
#[inline]
fn interpolate(ta: f64, pa: [f64; 2], tb: f64, pb: [f64; 2], s: f64) -> [f64; 2] {
    if s >= tb {
        return pb;
    }
    let dt = tb - ta;
    [
        (pb[0] - pa[0]) / dt * (s - ta) + pa[0],
        (pb[1] - pa[1]) / dt * (s - ta) + pa[1],
    ]
}

/// Cosine of the angle between two non-zero vectors, given with their squared lengths.
#[inline]
fn turn_cosine(a: [f64; 2], aa: f64, b: [f64; 2], bb: f64) -> f64 {
    ((a[0] * b[0] + a[1] * b[1]) / (aa * bb).sqrt()).clamp(-1.0, 1.0)
}

/// Inflection frequency for every sample of a recording: exactly what feeding the samples to
/// one `InflectionCounter` in order gives, with the common case in a tighter loop.
pub fn frequency_per_sample(xy: &[[f64; 2]], t: &[f64], p: InflectionParams) -> Vec<f64> {
    let n = t.len().min(xy.len());
    let mut counter = InflectionCounter::new(p);
    let mut out = vec![0.0; n];
    let mut i = 0;
    while i < n {
        out[i] = counter.push(t[i], xy[i]);
        i += 1;
        i += counter.push_steady(&t[i..n], &xy[i..n], &mut out[i..]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::uniform;

    /// The counter as it was first written, kept as the oracle of the streamlined `push`: every
    /// sample steps through its instants (with the same skip) and trims the window, and its
    /// conversions go through u64.
    struct Oracle {
        p: InflectionParams,
        turn_cos: f64,
        t0: f64,
        emitted: u64,
        last_raw: Option<(f64, [f64; 2])>,
        last_resampled: [f64; 2],
        last_step: Option<[f64; 2]>,
        inflections: VecDeque<u64>,
    }

    impl Oracle {
        fn new(p: InflectionParams) -> Self {
            Oracle {
                p,
                turn_cos: (p.turn_deg - 1e-9).to_radians().cos(),
                t0: 0.0,
                emitted: 0,
                last_raw: None,
                last_resampled: [0.0, 0.0],
                last_step: None,
                inflections: VecDeque::new(),
            }
        }

        fn frequency(&self) -> f64 {
            self.inflections.len() as f64 * self.p.f_rate / self.p.window as f64
        }

        fn push(&mut self, t: f64, xy: [f64; 2]) -> f64 {
            if !(t.is_finite() && xy[0].is_finite() && xy[1].is_finite()) {
                return self.frequency();
            }
            let Some((t_prev, p_prev)) = self.last_raw else {
                self.t0 = t;
                self.emitted = 1;
                self.last_resampled = xy;
                self.last_raw = Some((t, xy));
                return self.frequency();
            };
            if t <= t_prev {
                return self.frequency();
            }
            let position = (t - self.t0) * self.p.f_rate + 1e-9;
            if position >= 2f64.powi(52) {
                *self = Oracle::new(self.p);
                return self.push(t, xy);
            }
            let last_index = position as u64;
            let instant = |j: u64| self.t0 + j as f64 / self.p.f_rate;
            let mut steps_here = 0u64;
            while self.emitted <= last_index {
                if steps_here == 2 && self.emitted < last_index {
                    self.emitted = last_index;
                    self.last_resampled =
                        interpolate(t_prev, p_prev, t, xy, instant(last_index - 1));
                }
                let q = interpolate(t_prev, p_prev, t, xy, instant(self.emitted));
                let v = [q[0] - self.last_resampled[0], q[1] - self.last_resampled[1]];
                self.last_resampled = q;
                if v[0] * v[0] + v[1] * v[1] >= self.p.min_step * self.p.min_step {
                    if let Some(a) = self.last_step {
                        let (aa, bb) = (a[0] * a[0] + a[1] * a[1], v[0] * v[0] + v[1] * v[1]);
                        let cos = ((a[0] * v[0] + a[1] * v[1]) / (aa * bb).sqrt()).clamp(-1.0, 1.0);
                        if cos <= self.turn_cos {
                            self.inflections.push_back(self.emitted);
                        }
                    }
                    self.last_step = Some(v);
                }
                self.emitted += 1;
                steps_here += 1;
            }
            let latest = self.emitted - 1;
            while self
                .inflections
                .front()
                .is_some_and(|&j| j + self.p.window as u64 <= latest)
            {
                self.inflections.pop_front();
            }
            self.last_raw = Some((t, xy));
            self.frequency()
        }
    }

    /// Signals that reach every branch of `push`: a steady 60 Hz sweep with tremor, jittered
    /// and repeated times, steps back in time, NaN and infinite values, clock jumps of days and
    /// of 2^52 instants, and bursts of samples far faster and far slower than the resampling.
    fn hostile_signal(seed: u64, n: usize) -> Vec<(f64, [f64; 2])> {
        let mut r = uniform(seed);
        let mut t = 0.0f64;
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let dt = match (r() * 20.0) as u32 {
                0 => 0.0,               // a repeated time
                1 => -0.01,             // a step back
                2 => 1e-6,              // far faster than the resampling
                3 => 0.3 + 5.0 * r(),   // several instants in one interval
                4 if r() < 0.05 => 3e5, // a clock jump of days
                // Past 2^52 instants at 40 Hz, late on: after it a step of 1/60 s no longer
                // changes t, so the steps grow to a few of its ulps.
                5 if i > n * 9 / 10 && r() < 0.01 => 1e15,
                _ => (1.0 + 0.2 * (r() - 0.5)) / 60.0,
            };
            t += dt.max(t.abs() * 1e-15);
            let s = i as f64 / 60.0;
            let mut xy = [
                0.5 * (0.7 * s).cos() + 0.05 * (2.0 * std::f64::consts::PI * 12.0 * s).sin(),
                0.4 * (0.7 * s).sin() + 0.01 * (r() - 0.5),
            ];
            match (r() * 50.0) as u32 {
                0 => xy[0] = f64::NAN,
                1 => xy[1] = f64::INFINITY,
                2 => xy = out.last().map_or(xy, |&(_, p)| p), // no motion
                _ => {}
            }
            let t = if r() < 0.01 { f64::NAN } else { t };
            out.push((t, xy));
        }
        out
    }

    #[test]
    fn push_and_the_batch_equal_the_oracle_bit_for_bit_on_hostile_signals() {
        let params = [
            InflectionParams::default(),
            InflectionParams {
                f_rate: MAX_F_RATE,
                window: MAX_WINDOW,
                ..InflectionParams::default()
            },
            InflectionParams {
                f_rate: 0.5,
                window: 1,
                turn_deg: 60.0,
                min_step: 0.0,
            },
            InflectionParams {
                f_rate: 240.0,
                window: 7,
                turn_deg: 1.0,
                min_step: 0.05,
            },
        ];
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        for (k, &p) in params.iter().enumerate() {
            for seed in 1..=4u64 {
                let signal = hostile_signal(seed * 7919 + k as u64, 20_000);
                let mut oracle = Oracle::new(p);
                let expected: Vec<f64> = signal.iter().map(|&(t, xy)| oracle.push(t, xy)).collect();
                assert!(
                    expected.iter().filter(|&&f| f > 0.0).count() > 100,
                    "params {k} seed {seed}: the signal must turn"
                );
                let mut counter = InflectionCounter::new(p);
                let pushed: Vec<f64> = signal.iter().map(|&(t, xy)| counter.push(t, xy)).collect();
                assert_eq!(
                    bits(&pushed),
                    bits(&expected),
                    "push, params {k} seed {seed}"
                );
                let (t, xy): (Vec<f64>, Vec<[f64; 2]>) = signal.iter().copied().unzip();
                let batch = frequency_per_sample(&xy, &t, p);
                assert_eq!(
                    bits(&batch),
                    bits(&expected),
                    "batch, params {k} seed {seed}"
                );
            }
        }
    }

    #[test]
    fn the_batch_of_a_steady_recording_equals_the_oracle() {
        // 60 Hz with tremor bursts, the common case the batch's tight loop takes throughout.
        let p = InflectionParams::default();
        let t: Vec<f64> = (0..30_000).map(|i| i as f64 / 60.0).collect();
        let xy: Vec<[f64; 2]> = t
            .iter()
            .map(|&s| {
                let tremor = if (s / 20.0).fract() < 0.1 { 0.05 } else { 0.0 };
                [
                    0.5 * (0.7 * s).cos() + tremor * (2.0 * std::f64::consts::PI * 12.0 * s).sin(),
                    0.4 * (0.7 * s).sin(),
                ]
            })
            .collect();
        let mut oracle = Oracle::new(p);
        let expected: Vec<u64> = t
            .iter()
            .zip(&xy)
            .map(|(&s, &q)| oracle.push(s, q).to_bits())
            .collect();
        assert!(expected.iter().any(|&f| f64::from_bits(f) > 8.0));
        let batch = frequency_per_sample(&xy, &t, p);
        assert_eq!(
            batch.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
            expected
        );
        assert!(frequency_per_sample(&[], &[], p).is_empty());
    }

    /// A zig-zag with a 90° turn at every resampled step: every step is an inflection.
    #[test]
    fn square_wave_zigzag_counts_every_turn() {
        let p = InflectionParams::default();
        // Positions on the resampling grid itself: alternate right and up steps of 0.01.
        let n = 200;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / 40.0).collect();
        let xy: Vec<[f64; 2]> = (0..n)
            .map(|i: usize| {
                let (r, u) = (i.div_ceil(2), i / 2);
                [0.01 * r as f64, 0.01 * u as f64]
            })
            .collect();
        let f = frequency_per_sample(&xy, &t, p);
        // Steps 2.. are inflections; once the window is full, 20 of 20 steps: 40 Hz.
        assert_eq!(f[0], 0.0);
        assert!((f[1] - 0.0).abs() < 1e-12);
        assert!((f[2] - 2.0).abs() < 1e-12);
        assert!((f[n - 1] - 40.0).abs() < 1e-12);
    }

    #[test]
    fn slow_circle_has_no_inflections() {
        let t: Vec<f64> = (0..600).map(|i| i as f64 / 60.0).collect();
        let xy: Vec<[f64; 2]> = t
            .iter()
            .map(|&s| [0.5 * (0.5 * s).cos(), 0.5 * (0.5 * s).sin()])
            .collect();
        let f = frequency_per_sample(&xy, &t, InflectionParams::default());
        assert!(f.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn tremor_at_12_hz_turns_on_8_of_10_resampled_steps() {
        // x = 0.2 + 0.05 sin(2 pi 12 t) with a slow drift in y, resampled at 40 Hz: x repeats
        // every 10 samples (sin(0.6 pi k)), with steps +x -x 0 +x -x -x +x 0 -x +x; on the two
        // steps where x repeats, only the drift moves (a 90 degree turn in and out). Counting
        // turns of at least 30 degrees by hand: 8 in every 10 steps, so 32 per second, far
        // above f_omit = 8 Hz (the point of the omission rule).
        let t: Vec<f64> = (0..1200).map(|i| i as f64 / 240.0).collect();
        let xy: Vec<[f64; 2]> = t
            .iter()
            .map(|&s| {
                [
                    0.2 + 0.05 * (2.0 * std::f64::consts::PI * 12.0 * s).sin(),
                    0.1 * s,
                ]
            })
            .collect();
        let f = frequency_per_sample(&xy, &t, InflectionParams::default());
        let late = &f[600..];
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        assert!((mean - 32.0).abs() < 0.5, "mean f = {mean}");
    }

    #[test]
    fn result_does_not_depend_on_the_input_rate() {
        let wave = |s: f64| [0.3 * (9.0 * s).sin(), 0.3 * (5.0 * s).cos()];
        let run = |rate: f64| {
            let t: Vec<f64> = (0..(10.0 * rate) as usize)
                .map(|i| i as f64 / rate)
                .collect();
            let xy: Vec<[f64; 2]> = t.iter().map(|&s| wave(s)).collect();
            let f = frequency_per_sample(&xy, &t, InflectionParams::default());
            // Frequency at t = 9 s.
            let i = t.iter().position(|&s| s >= 9.0).unwrap();
            f[i]
        };
        let (a, b) = (run(600.0), run(1200.0));
        assert!((a - b).abs() <= 2.0 + 1e-9, "{a} vs {b}");
    }

    #[test]
    fn a_long_gap_gives_the_same_frequency_as_stepping_through_it() {
        // Zig-zag, then a 100 s straight glide, then zig-zag again: compare with a recording
        // that has the glide spelled out sample by sample at the resampling rate.
        let p = InflectionParams::default();
        let zig = |i: usize| [0.01 * i.div_ceil(2) as f64, 0.01 * (i / 2) as f64];
        let mut t: Vec<f64> = (0..30).map(|i| i as f64 / 40.0).collect();
        let mut xy: Vec<[f64; 2]> = (0..30).map(zig).collect();
        let (t_end, end) = (t[29] + 100.0, [0.5, -0.3]);
        let mut t_dense = t.clone();
        let mut xy_dense = xy.clone();
        for j in 1..=4000 {
            let a = j as f64 / 4000.0;
            t_dense.push(t[29] + 100.0 * a);
            xy_dense.push([
                xy[29][0] + a * (end[0] - xy[29][0]),
                xy[29][1] + a * (end[1] - xy[29][1]),
            ]);
        }
        t.push(t_end);
        xy.push(end);
        for k in 1..30 {
            let q = zig(k);
            t.push(t_end + k as f64 / 40.0);
            xy.push([end[0] + q[0], end[1] + q[1]]);
            t_dense.push(t_end + k as f64 / 40.0);
            xy_dense.push([end[0] + q[0], end[1] + q[1]]);
        }
        let sparse = frequency_per_sample(&xy, &t, p);
        let dense = frequency_per_sample(&xy_dense, &t_dense, p);
        assert_eq!(&sparse[31..], &dense[dense.len() - 29..]);
        assert_eq!(sparse[30], 0.0);
    }

    #[test]
    fn huge_and_non_finite_times_return_at_once() {
        let mut c = InflectionCounter::new(InflectionParams::default());
        c.push(-1e300, [0.0, 0.0]);
        c.push(0.0, [0.1, 0.0]);
        c.push(1e300, [0.2, 0.0]);
        c.push(f64::INFINITY, [0.3, 0.0]);
        c.push(f64::NAN, [0.3, 0.0]);
        assert_eq!(c.frequency(), 0.0);
    }

    #[test]
    fn repeated_or_backward_time_is_ignored() {
        let mut c = InflectionCounter::new(InflectionParams::default());
        c.push(0.0, [0.0, 0.0]);
        c.push(0.1, [0.1, 0.0]);
        let before = c.clone();
        c.push(0.1, [0.9, 0.9]);
        c.push(0.05, [-0.9, 0.9]);
        assert_eq!(c.emitted, before.emitted);
        assert_eq!(c.last_raw, before.last_raw);
    }
}
