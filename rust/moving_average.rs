//! The paper's moving average (ADR_s's ũ), over a window in seconds, weighted by time.
//!
//! Each sample stands for the interval since the one before it (the first for the interval of
//! the second), so at a steady rate the mean over `window` seconds is the plain mean of the
//! last window × rate samples, and with irregular ticks a long tick counts for its length.

use std::collections::VecDeque;

/// Most samples the history keeps: 1/3 s at 196 kHz. At faster ticks the oldest samples go
/// first and the window is shorter than asked.
pub const MAX_HISTORY: usize = 1 << 16;

/// An interval shorter than this (s) inside the window counts as outside: rounding in t must not
/// leave a 1e-17 weight on a sample that has really left.
const EDGE: f64 = 1e-9;

#[derive(Clone, Debug)]
pub struct MovingAverage {
    window: f64,
    /// (end time, length of the interval it stands for, value); the front is the oldest.
    history: VecDeque<(f64, f64, [f64; 3])>,
    /// Running Σ len·v and Σ len over every sample but the oldest (the only one the window's
    /// start can cut: each sample's interval starts where the one before it ended).
    sum: [f64; 3],
    weight: f64,
    /// Samples in the history whose component k is not exactly 0: none means the mean is
    /// exactly 0, whatever rounding the running sum kept.
    nonzero: [u32; 3],
    /// Pushes until the running sums are summed afresh, so rounding cannot pile up.
    until_resum: usize,
}

impl MovingAverage {
    pub fn new(window: f64) -> Self {
        MovingAverage {
            window,
            history: VecDeque::new(),
            sum: [0.0; 3],
            weight: 0.0,
            nonzero: [0; 3],
            until_resum: 0,
        }
    }

    pub fn clear(&mut self) {
        self.history.clear(); // keeps its memory
        self.sum = [0.0; 3];
        self.weight = 0.0;
        self.nonzero = [0; 3];
        self.until_resum = 0;
    }

    /// Adds or takes out (`sign` ±1) a sample that is not the oldest.
    #[inline]
    fn account(&mut self, len: f64, v: [f64; 3], sign: f64) {
        self.weight += sign * len;
        for (s, x) in self.sum.iter_mut().zip(v) {
            *s += sign * (len * x);
        }
    }

    /// Counts a sample into (`add`) or out of the history's non-zero components.
    #[inline]
    fn count(&mut self, v: [f64; 3], add: bool) {
        for (n, x) in self.nonzero.iter_mut().zip(v) {
            if x != 0.0 {
                *n = if add { *n + 1 } else { *n - 1 };
            }
        }
    }

    /// Σ len·v and Σ len over every sample but the oldest, summed afresh.
    fn resum(&mut self) {
        let (mut s, mut w) = ([0.0; 3], 0.0);
        for &(_, len, h) in self.history.iter().skip(1) {
            w += len;
            for k in 0..3 {
                s[k] += len * h[k];
            }
        }
        self.sum = s;
        self.weight = w;
        self.until_resum = self.history.len().max(64);
    }

    /// Adds the value at time `t`, which stands for the `dt` seconds before it, and returns the
    /// time-weighted mean over the last `window` seconds (of what there is, at the start).
    /// O(1) per sample (amortised): the samples inside the window are kept as running sums.
    pub fn push(&mut self, t: f64, dt: f64, v: [f64; 3]) -> [f64; 3] {
        if self.history.len() == 1 {
            // The first sample stands for as long as the second.
            self.history[0].1 = dt;
        }
        if !self.history.is_empty() {
            self.account(dt, v, 1.0);
        }
        self.history.push_back((t, dt, v));
        self.count(v, true);
        let start = t - self.window;
        while self.history.len() > MAX_HISTORY
            || self
                .history
                .front()
                .is_some_and(|&(end, _, _)| end <= start + EDGE)
        {
            let (_, _, old) = self.history.pop_front().expect("not empty");
            self.count(old, false);
            // The new oldest sample leaves the running sums: its weight is cut by the window.
            if let Some(&(_, len, h)) = self.history.front() {
                self.account(len, h, -1.0);
            }
        }
        if self.history.len() <= 1 {
            // Nothing but the oldest (or, at a clock of 1e300, not even it): no running sums.
            self.sum = [0.0; 3];
            self.weight = 0.0;
            return v;
        }
        self.until_resum = self.until_resum.saturating_sub(1);
        if self.until_resum == 0 {
            self.resum();
        }
        let &(end, len, h) = self.history.front().expect("not empty");
        let first = len.min(end - start);
        let w = self.weight + first;
        if w.is_nan() || w <= 0.0 {
            return v;
        }
        let mut out = [0.0; 3];
        for k in 0..3 {
            if self.nonzero[k] == 0 {
                // Every sample in the window is exactly 0: so is their mean. Also drops the
                // rounding the running sum kept from the samples that have left.
                self.sum[k] = 0.0;
            } else {
                out[k] = (self.sum[k] + first * h[k]) / w;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_a_steady_rate_it_is_the_mean_of_the_last_samples() {
        // 3 ticks of 0.1 s in a 0.3 s window: the mean of the last three values.
        let mut m = MovingAverage::new(0.3);
        let v = |x: f64| [x, 0.0, 0.0];
        assert_eq!(m.push(0.0, 0.1, v(3.0)), v(3.0));
        assert!((m.push(0.1, 0.1, v(6.0))[0] - 4.5).abs() < 1e-12);
        m.push(0.2, 0.1, v(0.0));
        let out = m.push(0.3, 0.1, v(3.0));
        assert!((out[0] - 3.0).abs() < 1e-12, "{out:?}");
    }

    #[test]
    fn a_long_tick_counts_for_its_length() {
        let mut m = MovingAverage::new(1.0);
        m.push(0.0, 0.1, [0.0; 3]);
        m.push(0.1, 0.1, [0.0; 3]);
        // 0.1 s, 0.1 s at 0, 0.3 s at 1, 0.1 s at 0: 0.3 × 1 / 0.6.
        m.push(0.4, 0.3, [1.0, 0.0, 0.0]);
        let out = m.push(0.5, 0.1, [0.0; 3]);
        assert!((out[0] - 0.3 / 0.6).abs() < 1e-12, "{out:?}");
    }

    /// The definition summed afresh: every sample weighted by the part of its interval inside
    /// the window.
    fn direct(history: &[(f64, f64, [f64; 3])], t: f64, window: f64) -> [f64; 3] {
        let start = t - window;
        let inside: Vec<_> = history
            .iter()
            .filter(|&&(end, _, _)| end > start + EDGE)
            .collect();
        if inside.len() == 1 {
            return inside[0].2;
        }
        let (mut s, mut w) = ([0.0; 3], 0.0);
        for &&(end, len, h) in &inside {
            let weight = len.min(end - start);
            w += weight;
            for k in 0..3 {
                s[k] += weight * h[k];
            }
        }
        s.map(|x| x / w)
    }

    #[test]
    fn the_running_sums_agree_with_the_mean_summed_afresh() {
        // Irregular ticks, runs of exact zeros, a window many samples long, an hour of ticks.
        let mut rng = 0x2545_F491_4F6C_DD1Du64;
        let mut uniform = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for window in [0.05, 1.0 / 3.0] {
            let mut m = MovingAverage::new(window);
            let mut history: Vec<(f64, f64, [f64; 3])> = Vec::new();
            let mut t = 0.0;
            for i in 0..200_000 {
                let dt = if uniform() < 0.01 {
                    0.2 * uniform()
                } else {
                    0.004 * (0.5 + uniform())
                };
                t += dt;
                let zero = (i / 500) % 3 == 1;
                let v = if zero {
                    [0.0, 0.0, 0.0]
                } else {
                    [
                        2.0 * uniform() - 1.0,
                        uniform(),
                        if i % 7 == 0 { 0.0 } else { -uniform() },
                    ]
                };
                if history.len() == 1 {
                    history[0].1 = dt;
                }
                history.push((t, dt, v));
                let got = m.push(t, dt, v);
                let want = direct(&history, t, window);
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() <= 1e-13,
                        "{i}: {got:?} vs {want:?}"
                    );
                    if want[k] == 0.0 {
                        assert_eq!(got[k], 0.0, "{i}");
                    }
                }
                // Keep the reference short: what has left the window never counts again.
                let keep = history
                    .iter()
                    .position(|&(end, _, _)| end > t - window + EDGE);
                history.drain(..keep.unwrap_or(0));
            }
        }
    }

    #[test]
    fn a_clock_too_coarse_for_the_window_gives_the_sample_itself() {
        // At t = 1e300, t - window == t: even the new sample is outside its own window.
        let mut m = MovingAverage::new(1.0 / 3.0);
        m.push(1.0, 0.01, [0.5, 0.0, 0.0]);
        assert_eq!(m.push(1e300, 0.01, [0.2, -0.1, 0.0]), [0.2, -0.1, 0.0]);
        assert_eq!(m.push(2e300, 0.01, [0.3, 0.0, 0.1]), [0.3, 0.0, 0.1]);
    }

    #[test]
    fn a_window_of_zeros_is_exactly_zero() {
        let mut m = MovingAverage::new(1.0 / 3.0);
        for i in 0..30 {
            m.push(i as f64 / 60.0, 1.0 / 60.0, [0.7, -0.2, 0.1]);
        }
        let mut out = [1.0; 3];
        for i in 30..51 {
            out = m.push(i as f64 / 60.0, 1.0 / 60.0, [0.0; 3]);
        }
        assert_eq!(out, [0.0; 3]);
    }
}
