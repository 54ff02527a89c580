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
}

impl MovingAverage {
    pub fn new(window: f64) -> Self {
        MovingAverage {
            window,
            history: VecDeque::new(),
        }
    }

    pub fn clear(&mut self) {
        self.history.clear();
    }

    /// Adds the value at time `t`, which stands for the `dt` seconds before it, and returns the
    /// time-weighted mean over the last `window` seconds (of what there is, at the start).
    pub fn push(&mut self, t: f64, dt: f64, v: [f64; 3]) -> [f64; 3] {
        if self.history.len() == 1 {
            // The first sample stands for as long as the second.
            self.history[0].1 = dt;
        }
        self.history.push_back((t, dt, v));
        let start = t - self.window;
        while self.history.len() > MAX_HISTORY
            || self
                .history
                .front()
                .is_some_and(|&(end, _, _)| end <= start + EDGE)
        {
            self.history.pop_front();
        }
        if self.history.len() == 1 {
            return v;
        }
        // Summed afresh each tick (a running sum would drift, and would not give an exact 0).
        let (mut s, mut w) = ([0.0; 3], 0.0);
        for &(end, len, h) in &self.history {
            let weight = len.min(end - start);
            w += weight;
            for k in 0..3 {
                s[k] += weight * h[k];
            }
        }
        if w.is_nan() || w <= 0.0 {
            return v;
        }
        s.map(|x| x / w)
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
