//! The signal guard: decides whether a sample can be trusted, and what to output when not.
//!
//! A fault (missing or non-finite sample, time that does not advance, or a jump faster than
//! the person can move) holds the last good output and lets it decay to neutral; once the fault
//! has lasted `max_hold` the output is exactly neutral and stays so until the stick has been
//! seen back at neutral (the start-up interlock that power-wheelchair controllers use too).
//! The guard judges from the samples alone: a fault's verdict says how much of the last output
//! to hold, and the caller, which gave that output, applies it (`Verdict::held`).
//!
//! The one move faster than the person's speed bound that is trusted is a return toward
//! neutral: a released stick springing back, overshooting by at most the neutral radius. A jump
//! across neutral or to the side is a fault however much |u| shrinks, and once a jump has been
//! refused the stick is not followed to where it jumped.

/// Why a sample was not trusted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    Missing,
    NotFinite,
    TimeNotFinite,
    TimeNotAdvancing,
    TooFast,
}

impl Fault {
    pub fn reason(self) -> &'static str {
        match self {
            Fault::Missing => "missing sample",
            Fault::NotFinite => "non-finite sample",
            Fault::TimeNotFinite => "non-finite time",
            Fault::TimeNotAdvancing => "time did not advance",
            Fault::TooFast => "implied speed above the person's bound",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardParams {
    /// Off: every sample is trusted (non-finite ones still map to neutral) and no interlock.
    pub enabled: bool,
    /// Seconds of fault after which the output is exactly neutral.
    pub max_hold: f64,
    /// Time constant (s) of the decay of the held output.
    pub decay: f64,
    /// Largest plausible speed |Δu|/Δt (units/s); infinite for no check.
    pub speed_limit: f64,
    /// The stick counts as at neutral within this distance on x–y and on twist.
    pub neutral_radius: f64,
}

/// Tick period assumed until two good samples have been seen.
const DEFAULT_PERIOD: f64 = 1.0 / 60.0;

#[derive(Clone, Debug)]
pub struct Guard {
    p: GuardParams,
    /// Latest finite time that advanced (faulty ticks with a good clock count too).
    last_time: Option<f64>,
    /// Last trusted sample (time, clipped raw).
    last_good: Option<(f64, [f64; 3])>,
    /// The latest sample refused as too fast since then (time, clipped raw).
    refused: Option<(f64, [f64; 3])>,
    /// Typical tick period, to keep the fault clock going when time itself is broken.
    period: f64,
    /// Seconds since the last good sample, while in a fault.
    fault_elapsed: Option<f64>,
    interlocked: bool,
}

/// What the guard makes of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// Trust the sample (clipped to [-1, 1]).
    Good([f64; 3]),
    /// Trust the sample: a return toward neutral faster than the speed bound (a released
    /// stick). Whatever smooths the output should let go of the old deflection as fast.
    Released([f64; 3]),
    /// Trusted, but the interlock holds the output at neutral until the stick is centred.
    Interlocked([f64; 3]),
    /// Not trusted: output `hold` times the last output given (see `Verdict::held`), or, once
    /// the hold has run out (`neutral`), exactly neutral.
    Fault {
        fault: Fault,
        hold: f64,
        neutral: bool,
    },
}

impl Verdict {
    /// What to output instead of φ, given the output of the last tick that was not a fault
    /// (neutral for an interlocked tick): None for a trusted sample, which goes through φ.
    /// The guard judges from the samples alone; what it holds is the caller's to keep.
    #[inline]
    pub fn held(&self, last: [f64; 3]) -> Option<[f64; 3]> {
        match *self {
            Verdict::Good(_) | Verdict::Released(_) => None,
            Verdict::Interlocked(_) | Verdict::Fault { neutral: true, .. } => Some([0.0; 3]),
            Verdict::Fault { hold, .. } => Some(last.map(|o| o * hold)),
        }
    }
}

impl Guard {
    pub fn new(p: GuardParams) -> Self {
        Guard {
            p,
            last_time: None,
            last_good: None,
            refused: None,
            period: DEFAULT_PERIOD,
            fault_elapsed: None,
            interlocked: p.enabled,
        }
    }

    pub fn reset(&mut self) {
        *self = Guard::new(self.p);
    }

    /// New limits (another context's speed bound and deadzone); the state carries over.
    pub fn retarget(&mut self, p: GuardParams) {
        self.p = p;
    }

    pub fn interlocked(&self) -> bool {
        self.interlocked
    }

    pub fn params(&self) -> GuardParams {
        self.p
    }

    /// The clipped sample and whether it is a fast return toward neutral, or the fault.
    fn classify(&self, u: Option<[f64; 3]>, t: f64) -> Result<([f64; 3], bool), Fault> {
        if !t.is_finite() {
            return Err(Fault::TimeNotFinite);
        }
        if self.last_time.is_some_and(|last| t <= last) {
            return Err(Fault::TimeNotAdvancing);
        }
        let Some(u) = u else {
            return Err(Fault::Missing);
        };
        if !u.iter().all(|v| v.is_finite()) {
            return Err(Fault::NotFinite);
        }
        let c = u.map(|v| v.clamp(-1.0, 1.0));
        let mut released = false;
        if let Some((t0, g)) = self.last_good {
            // What the person can move voluntarily since the last trusted sample.
            let reach = self.p.speed_limit * (t - t0);
            let jump = distance(&c, &g);
            let r = self.p.neutral_radius;
            if jump > reach
                && !(heads_to_neutral(&g[..2], &c[..2], r, reach)
                    && heads_to_neutral(&g[2..], &c[2..], r, reach))
            {
                return Err(Fault::TooFast);
            }
            released = jump > reach;
            // After a refused jump, a sample that the refused one explains better (the stick
            // stayed where it jumped) is not trusted either: following it would be following
            // the jump, only later.
            if let Some((tj, j)) = self.refused {
                if distance(&c, &j) / (t - tj) < jump / (t - t0) {
                    return Err(Fault::TooFast);
                }
            }
        }
        Ok((c, released))
    }

    fn at_neutral(&self, c: [f64; 3]) -> bool {
        (c[0] * c[0] + c[1] * c[1]).sqrt() <= self.p.neutral_radius
            && c[2].abs() <= self.p.neutral_radius
    }

    /// Judges one tick, from the samples alone. A Good or Released verdict with a finite
    /// sample must be followed by `accept`.
    pub fn check(&mut self, u: Option<[f64; 3]>, t: f64) -> Verdict {
        if !self.p.enabled {
            // Trust everything finite. A missing or non-finite sample comes out as NaN (not
            // clipped: clipping would turn an infinity into full deflection) and the runtime
            // gives exact neutral for it.
            return Verdict::Good(match u {
                Some(c) if c.iter().all(|v| v.is_finite()) => c.map(|v| v.clamp(-1.0, 1.0)),
                _ => [f64::NAN; 3],
            });
        }
        let time_ok = t.is_finite() && self.last_time.is_none_or(|last| t > last);
        match self.classify(u, t) {
            Ok((c, released)) => {
                // A silence as long as max_hold is a dropout nobody reported: treat it like one
                // that reached neutral, so a stalled loop cannot resume into a deflected stick.
                if self
                    .last_good
                    .is_some_and(|(t0, _)| t - t0 >= self.p.max_hold - 1e-9)
                {
                    self.interlocked = true;
                }
                self.note_period(t);
                self.last_time = Some(t);
                self.fault_elapsed = None;
                self.refused = None;
                if self.interlocked && self.at_neutral(c) {
                    self.interlocked = false;
                }
                if self.interlocked {
                    // Track the stick so that its return to neutral is not taken for a jump.
                    self.last_good = Some((t, c));
                    Verdict::Interlocked(c)
                } else if released {
                    Verdict::Released(c)
                } else {
                    Verdict::Good(c)
                }
            }
            Err(Fault::TimeNotAdvancing) if self.interlocked => {
                // The output is neutral and waits for the stick anyway: take the new clock as a
                // fresh start rather than staying neutral until it passes the old one.
                self.last_time = None;
                self.last_good = None;
                self.fault_elapsed = None;
                self.check(u, t)
            }
            Err(fault) => {
                let elapsed = match (time_ok, self.last_good) {
                    (true, Some((t0, _))) => t - t0,
                    _ => self.fault_elapsed.unwrap_or(0.0) + self.period,
                };
                if time_ok {
                    self.last_time = Some(t);
                }
                if let (Fault::TooFast, Some(c)) = (fault, u) {
                    self.refused = Some((t, c.map(|v| v.clamp(-1.0, 1.0))));
                }
                self.fault_elapsed = Some(elapsed);
                // The slack lets a tick exactly at max_hold count despite rounding in t.
                if elapsed >= self.p.max_hold - 1e-9 {
                    self.interlocked = true;
                    return Verdict::Fault {
                        fault,
                        hold: 0.0,
                        neutral: true,
                    };
                }
                Verdict::Fault {
                    fault,
                    hold: (-elapsed / self.p.decay).exp(),
                    neutral: false,
                }
            }
        }
    }

    /// Records a Good or Released sample as trusted: later jumps are measured from it.
    pub fn accept(&mut self, t: f64, clipped: [f64; 3]) {
        if self.p.enabled {
            self.last_good = Some((t, clipped));
        }
    }

    fn note_period(&mut self, t: f64) {
        if let Some(last) = self.last_time {
            // A slow average of the tick period; a long pause does not count as a tick.
            let dt = t - last;
            if dt < 10.0 * self.period.max(1e-4) {
                self.period += 0.1 * (dt - self.period);
            }
        }
    }
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Whether one part of the stick (x–y, or the twist) moving from `g` to `c` heads back to
/// neutral: no farther from neutral than it was, along its old direction at most `r` past
/// neutral, and at most `r` to the side of that direction; each with `slack`, what the person
/// can move voluntarily in the time.
fn heads_to_neutral(g: &[f64], c: &[f64], r: f64, slack: f64) -> bool {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let (gn, cn) = (dot(g, g).sqrt(), dot(c, c).sqrt());
    if cn > gn + slack {
        return false;
    }
    if gn == 0.0 {
        return true; // then |c| <= slack: within voluntary reach anyway
    }
    let along = dot(c, g) / gn;
    let side = (cn * cn - along * along).max(0.0).sqrt();
    along >= -(r + slack) && side <= r + slack
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> GuardParams {
        GuardParams {
            enabled: true,
            max_hold: 0.3,
            decay: 0.1,
            speed_limit: 10.0,
            neutral_radius: 0.05,
        }
    }

    fn centred(g: &mut Guard) {
        assert!(matches!(g.check(Some([0.0; 3]), 0.0), Verdict::Good(_)));
        g.accept(0.0, [0.0; 3]);
    }

    #[test]
    fn starts_interlocked_until_the_stick_is_centred() {
        let mut g = Guard::new(params());
        assert!(matches!(
            g.check(Some([0.5, 0.0, 0.0]), 0.0),
            Verdict::Interlocked(_)
        ));
        assert!(matches!(
            g.check(Some([0.03, 0.0, 0.0]), 0.1),
            Verdict::Good(_)
        ));
        assert!(!g.interlocked());
    }

    #[test]
    fn dropout_holds_then_decays_then_neutral_and_interlock() {
        let mut g = Guard::new(params());
        centred(&mut g);
        assert!(matches!(
            g.check(Some([0.2, 0.0, 0.0]), 0.05),
            Verdict::Good(_)
        ));
        g.accept(0.05, [0.2, 0.0, 0.0]);
        let last = [0.8, -0.4, 0.0];
        let v = g.check(None, 0.15);
        let Verdict::Fault { neutral, fault, .. } = v else {
            panic!()
        };
        assert_eq!(fault, Fault::Missing);
        assert!(!neutral);
        // 0.1 s of the 0.1 s decay: e^-1 of the last output is held.
        let output = v.held(last).unwrap();
        let k = (-1.0f64).exp();
        assert!(
            (output[0] - 0.8 * k).abs() < 1e-12 && (output[1] + 0.4 * k).abs() < 1e-12,
            "{output:?}"
        );
        let v = g.check(None, 0.35);
        assert!(matches!(v, Verdict::Fault { neutral: true, .. }));
        assert_eq!(v.held(last), Some([0.0; 3]));
        // Good samples away from neutral: still neutral (interlock).
        assert!(matches!(
            g.check(Some([0.2, 0.0, 0.0]), 0.4),
            Verdict::Interlocked(_)
        ));
        assert!(matches!(
            g.check(Some([0.0, 0.0, 0.0]), 0.45),
            Verdict::Good(_)
        ));
    }

    #[test]
    fn short_fault_recovers_on_the_next_good_sample() {
        let mut g = Guard::new(params());
        centred(&mut g);
        g.check(Some([0.1, 0.0, 0.0]), 0.02);
        g.accept(0.02, [0.1, 0.0, 0.0]);
        assert!(matches!(
            g.check(Some([f64::NAN, 0.0, 0.0]), 0.04),
            Verdict::Fault { .. }
        ));
        assert!(matches!(
            g.check(Some([0.11, 0.0, 0.0]), 0.06),
            Verdict::Good(_)
        ));
    }

    #[test]
    fn a_jump_faster_than_the_bound_is_a_fault() {
        let mut g = Guard::new(params());
        centred(&mut g);
        // 0.9 in 1/60 s is 54 units/s, over the limit of 10.
        let v = g.check(Some([0.9, 0.0, 0.0]), 1.0 / 60.0);
        assert!(
            matches!(
                v,
                Verdict::Fault {
                    fault: Fault::TooFast,
                    ..
                }
            ),
            "{v:?}"
        );
        // The stick staying where it jumped is not followed later either.
        assert!(matches!(
            g.check(Some([0.9, 0.0, 0.0]), 0.2),
            Verdict::Fault { .. }
        ));
        // The same displacement over 0.2 s (4.5 units/s) with no jump before it is fine.
        let mut g = Guard::new(params());
        centred(&mut g);
        assert!(matches!(
            g.check(Some([0.9, 0.0, 0.0]), 0.2),
            Verdict::Good(_)
        ));
        g.accept(0.2, [0.9, 0.0, 0.0]);
        // Springing back to neutral at once is not a fault either.
        assert!(matches!(
            g.check(Some([0.0, 0.0, 0.0]), 0.2 + 1.0 / 60.0),
            Verdict::Released(_)
        ));
    }

    #[test]
    fn time_going_backwards_or_repeating_is_a_fault_and_the_hold_still_runs_out() {
        let mut g = Guard::new(params());
        for i in 0..10 {
            let t = i as f64 / 60.0;
            g.check(Some([0.0; 3]), t);
            g.accept(t, [0.0; 3]);
        }
        let stuck = 9.0 / 60.0;
        assert!(matches!(
            g.check(Some([0.0; 3]), stuck),
            Verdict::Fault {
                fault: Fault::TimeNotAdvancing,
                ..
            }
        ));
        assert!(matches!(
            g.check(Some([0.0; 3]), 0.0),
            Verdict::Fault {
                fault: Fault::TimeNotAdvancing,
                ..
            }
        ));
        // With the clock stuck, the fault clock advances by the tick period: neutral within
        // max_hold worth of ticks.
        let mut reached = false;
        for _ in 0..(0.3f64 * 60.0).ceil() as usize + 1 {
            if let Verdict::Fault { neutral: true, .. } = g.check(Some([0.0; 3]), stuck) {
                reached = true;
            }
        }
        assert!(reached);
        assert!(matches!(
            g.check(Some([0.0; 3]), f64::NAN),
            Verdict::Fault {
                fault: Fault::TimeNotFinite,
                ..
            }
        ));
    }

    #[test]
    fn a_clock_that_restarts_earlier_is_followed_once_the_output_is_neutral() {
        let mut g = Guard::new(params());
        centred(&mut g);
        g.check(Some([0.0; 3]), 100.0);
        g.accept(100.0, [0.0; 3]);
        let mut t = 0.0;
        let mut faults = 0;
        for _ in 0..60 {
            t += 1.0 / 60.0;
            match g.check(Some([0.0; 3]), t) {
                Verdict::Fault { .. } => faults += 1,
                Verdict::Good(c) | Verdict::Released(c) => g.accept(t, c),
                Verdict::Interlocked(_) => {}
            }
        }
        // Faults until the hold ran out (about max_hold of ticks), then the new clock is used.
        assert!((17..=20).contains(&faults), "{faults} faults");
        assert!(matches!(
            g.check(Some([0.0; 3]), t + 1.0 / 60.0),
            Verdict::Good(_)
        ));
    }

    #[test]
    fn a_stalled_loop_resumes_interlocked() {
        let mut g = Guard::new(params());
        centred(&mut g);
        g.check(Some([0.1, 0.0, 0.0]), 0.02);
        g.accept(0.02, [0.1, 0.0, 0.0]);
        // Nothing for two seconds, then a deflected sample: not trusted to drive.
        assert!(matches!(
            g.check(Some([0.4, 0.0, 0.0]), 2.0),
            Verdict::Interlocked(_)
        ));
        // Let go: it springs back faster than the bound, which is trusted.
        assert!(matches!(
            g.check(Some([0.0, 0.0, 0.0]), 2.02),
            Verdict::Released(_)
        ));
        assert!(!g.interlocked());
    }

    #[test]
    fn only_a_return_toward_neutral_may_be_faster_than_the_bound() {
        let start = [0.3, 0.0, 0.1];
        let judge = |to: [f64; 3]| {
            let mut g = Guard::new(params());
            centred(&mut g);
            for i in 1..=10 {
                let (t, u) = (0.02 * i as f64, start.map(|v| v * i as f64 / 10.0));
                g.check(Some(u), t);
                g.accept(t, u);
            }
            g.check(Some(to), 0.21)
        };
        let released = |v: Verdict| matches!(v, Verdict::Released(_));
        let too_fast = |v: Verdict| {
            matches!(
                v,
                Verdict::Fault {
                    fault: Fault::TooFast,
                    ..
                }
            )
        };
        // Back to neutral, part way, past it by less than the radius (0.05), the twist held.
        assert!(released(judge([0.0, 0.0, 0.0])), "{:?}", judge([0.0; 3]));
        assert!(released(judge([0.12, 0.0, 0.05])));
        assert!(released(judge([-0.04, 0.0, 0.1])));
        assert!(released(judge([0.0, 0.0, 0.1])));
        // Across neutral, to the side, out beyond the reach of 0.1 in 10 ms.
        assert!(too_fast(judge([-0.3, 0.0, 0.1])));
        assert!(too_fast(judge([-0.2, 0.0, 0.0])));
        assert!(too_fast(judge([0.0, 0.3, 0.1])));
        assert!(too_fast(judge([0.1, 0.2, 0.0])));
        assert!(too_fast(judge([0.0, 0.0, -0.3])));
        assert!(too_fast(judge([0.45, 0.0, 0.1])));
    }

    #[test]
    fn disabled_guard_trusts_everything_without_interlock() {
        let mut g = Guard::new(GuardParams {
            enabled: false,
            ..params()
        });
        assert!(matches!(
            g.check(Some([0.7, 0.0, 0.0]), 0.0),
            Verdict::Good(_)
        ));
        assert!(matches!(g.check(None, 0.0), Verdict::Good(_)));
    }
}
