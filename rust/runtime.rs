//! The per-tick runtime: guard → φ (context crossfade) → ADR_s smoothing → command.
//!
//! A tick has two sides. The input side (`Judge`: the guard and the inflection counters)
//! depends on the samples alone; the output side (`Command`: φ, the smoothing and the output a
//! fault holds) follows from the judgement. `step` runs both for live control; `run`, for
//! offline replay, gives exactly what a loop over `step` would (so a recording replayed offline
//! gives exactly what the person got live), but on long runs judges a block ahead on a second
//! core.

use std::sync::{mpsc, Arc};

use crate::guard::{Fault, Guard, GuardParams, Verdict};
use crate::inflection::{InflectionCounter, InflectionParams};
use crate::mapping::MapModel;
use crate::parallel::cores;
use crate::saturation::{Saturation, SaturationParams};
use crate::smoothing::{Smoother, SmoothingParams};

/// The stick counts as centred for the interlock within at least this distance.
pub const MIN_NEUTRAL_RADIUS: f64 = 0.05;

/// One named map, with the speed bound of the person it was built for and its own definition
/// of the inflection frequency (the omission options it was built with, unless overridden).
#[derive(Clone, Debug)]
pub struct Context {
    pub name: String,
    pub map: Arc<MapModel>,
    pub speed_bound: f64,
    pub inflection: InflectionParams,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuntimeParams {
    /// None: ADR (no smoothing); Some: ADR_s or another filter.
    pub smoothing: Option<SmoothingParams>,
    pub guard_enabled: bool,
    pub max_hold: f64,
    pub decay: f64,
    /// The guard allows speeds up to speed_bound × speed_margin.
    pub speed_margin: f64,
}

impl RuntimeParams {
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be a positive number, got {v}"))
            }
        };
        if let Some(s) = self.smoothing {
            s.validate()?;
        }
        positive("max_hold", self.max_hold)?;
        positive("decay", self.decay)?;
        positive("speed_margin", self.speed_margin)
    }
}

/// A crossfade between mixtures of maps: the weights move linearly from `from` to the target.
#[derive(Clone, Debug)]
struct Crossfade {
    from: Vec<f64>,
    target: usize,
    seconds: f64,
    start: Option<f64>,
    progress: f64,
}

impl Crossfade {
    fn settled(n: usize, target: usize) -> Self {
        let mut from = vec![0.0; n];
        from[target] = 1.0;
        Crossfade {
            from,
            target,
            seconds: 0.0,
            start: None,
            progress: 1.0,
        }
    }

    fn weight(&self, i: usize) -> f64 {
        let own = if i == self.target { 1.0 } else { 0.0 };
        (1.0 - self.progress) * self.from[i] + self.progress * own
    }

    /// Starts a fade to `target` from wherever the mix is now; the clock starts at the next tick.
    fn switch(&mut self, target: usize, seconds: f64) {
        self.from = (0..self.from.len()).map(|i| self.weight(i)).collect();
        self.target = target;
        self.seconds = seconds;
        self.start = None;
        self.progress = if seconds > 0.0 { 0.0 } else { 1.0 };
    }

    fn advance(&mut self, t: f64) {
        if self.progress >= 1.0 || !t.is_finite() {
            return;
        }
        let start = *self.start.get_or_insert(t);
        // Never backwards, whatever the clock does.
        self.progress = self
            .progress
            .max(((t - start) / self.seconds).clamp(0.0, 1.0));
    }
}

/// What happened on the last tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickState {
    pub t: f64,
    /// The sample as given (NaN where missing).
    pub raw: [f64; 3],
    /// φ of the sample (the crossfaded mix of maps); NaN on a fault.
    pub mapped: [f64; 3],
    /// The filtered command ũ (ADR_s: the moving average); equal to `mapped` for ADR.
    pub smoothed: [f64; 3],
    pub output: [f64; 3],
    pub alpha: f64,
    /// Inflection frequency of the raw signal (Hz).
    pub frequency: f64,
    pub fault: Option<Fault>,
    pub interlocked: bool,
    /// Index of the active (target) context, and how far the crossfade to it is (1 = done).
    pub context: usize,
    pub fade: f64,
}

pub struct Runtime {
    p: RuntimeParams,
    contexts: Vec<Context>,
    fade: Crossfade,
    judge: Judge,
    command: Command,
    state: TickState,
    /// The rebuild hint's statistic (reported only; it never changes the output).
    saturation: Saturation,
}

/// The input side of a tick, which depends on the samples alone: the guard, and one inflection
/// counter per context (each its own definition), all fed every tick.
#[derive(Clone, Debug)]
struct Judge {
    guard: Guard,
    counters: Vec<InflectionCounter>,
}

/// A tick as its sample alone decides it.
#[derive(Clone, Copy, Debug)]
struct Judged {
    verdict: Verdict,
    /// The sample is trusted and finite (only with the guard off can a trusted one not be).
    finite: bool,
    /// Inflection frequency of the raw signal (Hz), by the target context's definition.
    frequency: f64,
    interlocked: bool,
}

impl Judge {
    fn judge(&mut self, u: Option<[f64; 3]>, t: f64, target: usize) -> Judged {
        let verdict = self.guard.check(u, t);
        // Only with the guard off is a trusted sample not finite: the runtime gives exact
        // neutral for it, and the histories go on as if the tick had not happened.
        let finite = matches!(verdict, Verdict::Good(c) | Verdict::Released(c)
            if c.iter().all(|v| v.is_finite()));
        let xy = match verdict {
            Verdict::Fault { neutral, .. } => {
                if neutral {
                    // The signal is gone: start afresh when it comes back.
                    self.forget();
                }
                None
            }
            Verdict::Interlocked(c) => Some([c[0], c[1]]),
            Verdict::Good(c) | Verdict::Released(c) => finite.then(|| {
                self.guard.accept(t, c);
                [c[0], c[1]]
            }),
        };
        if let Some(xy) = xy {
            for c in &mut self.counters {
                c.push(t, xy);
            }
        }
        Judged {
            verdict,
            finite,
            frequency: self.counters[target].frequency(),
            interlocked: self.guard.interlocked(),
        }
    }

    fn forget(&mut self) {
        self.counters.iter_mut().for_each(InflectionCounter::reset);
    }
}

impl Judged {
    /// The clipped sample, when it is trusted and finite: what goes through φ.
    #[inline(always)]
    fn trusted(&self) -> Option<[f64; 3]> {
        match self.verdict {
            Verdict::Good(c) | Verdict::Released(c) if self.finite => Some(c),
            _ => None,
        }
    }
}

/// The output side of a tick: φ, the smoothing, and the output a fault holds.
#[derive(Clone, Debug)]
struct Command {
    smoother: Option<Smoother>,
    /// The output a fault holds: that of the latest tick other than a fault still holding on
    /// (so neutral after an interlocked tick, or after a hold that ran out).
    held: [f64; 3],
}

impl Command {
    /// Completes the tick `st` (time, sample and context filled in) from its judgement, with
    /// `phi` giving φ of the trusted sample.
    #[inline(always)]
    fn command(
        &mut self,
        mut st: TickState,
        j: &Judged,
        phi: impl FnOnce([f64; 3]) -> [f64; 3],
    ) -> TickState {
        st.frequency = j.frequency;
        st.interlocked = j.interlocked;
        if let Verdict::Fault { fault, neutral, .. } = j.verdict {
            st.fault = Some(fault);
            if neutral {
                self.forget();
            }
        }
        match (j.verdict.held(self.held), j.trusted()) {
            (Some(output), _) => st.output = output,
            // Trusted but not finite (the guard is off): exact neutral.
            (None, None) => {
                st.mapped = [0.0; 3];
                st.smoothed = [0.0; 3];
            }
            (None, Some(c)) => {
                let mapped = phi(c);
                st.mapped = mapped;
                st.smoothed = mapped;
                st.output = mapped;
                if let Some(s) = &mut self.smoother {
                    if matches!(j.verdict, Verdict::Released(_)) {
                        // A released stick: the smoothing lets go of the old deflection at once.
                        s.clear();
                    }
                    let filtered = s.push(st.t, mapped);
                    let a = s.params().alpha(st.frequency);
                    st.smoothed = filtered;
                    st.alpha = a;
                    for k in 0..3 {
                        st.output[k] = (1.0 - a) * mapped[k] + a * filtered[k];
                    }
                }
            }
        }
        if !matches!(j.verdict, Verdict::Fault { neutral: false, .. }) {
            self.held = st.output;
        }
        st
    }

    fn forget(&mut self) {
        if let Some(s) = &mut self.smoother {
            s.clear();
        }
    }
}

impl Runtime {
    pub fn new(p: RuntimeParams, contexts: Vec<Context>, active: usize) -> Result<Self, String> {
        p.validate()?;
        if contexts.is_empty() {
            return Err("at least one map is needed".into());
        }
        if active >= contexts.len() {
            return Err(format!("context index {active} out of range"));
        }
        for c in &contexts {
            c.inflection
                .validate()
                .map_err(|e| format!("context {:?}: {e}", c.name))?;
        }
        let judge = Judge {
            guard: Guard::new(Self::guard_params(&p, &contexts[active])),
            counters: contexts
                .iter()
                .map(|c| InflectionCounter::new(c.inflection))
                .collect(),
        };
        let saturation = Saturation::new(SaturationParams::default(), &contexts[active].map);
        let mut rt = Runtime {
            p,
            fade: Crossfade::settled(contexts.len(), active),
            contexts,
            judge,
            command: Command {
                smoother: p.smoothing.map(Smoother::new),
                held: [0.0; 3],
            },
            state: Self::idle_state(active),
            saturation,
        };
        rt.state.interlocked = rt.judge.guard.interlocked();
        Ok(rt)
    }

    fn idle_state(context: usize) -> TickState {
        TickState {
            t: f64::NAN,
            raw: [f64::NAN; 3],
            mapped: [f64::NAN; 3],
            smoothed: [f64::NAN; 3],
            output: [0.0; 3],
            alpha: 0.0,
            frequency: 0.0,
            fault: None,
            interlocked: false,
            context,
            fade: 1.0,
        }
    }

    fn guard_params(p: &RuntimeParams, c: &Context) -> GuardParams {
        let bound = c.speed_bound * p.speed_margin;
        GuardParams {
            enabled: p.guard_enabled,
            max_hold: p.max_hold,
            decay: p.decay,
            // A profile without motion (bound 0) gives no usable speed check.
            speed_limit: if bound > 0.0 { bound } else { f64::INFINITY },
            neutral_radius: c.map.curve.deadzone.max(MIN_NEUTRAL_RADIUS),
        }
    }

    pub fn params(&self) -> RuntimeParams {
        self.p
    }

    pub fn contexts(&self) -> &[Context] {
        &self.contexts
    }

    pub fn state(&self) -> &TickState {
        &self.state
    }

    /// How often the stick sits at or beyond the active map's reach, per direction sector.
    pub fn saturation(&self) -> &Saturation {
        &self.saturation
    }

    /// Back to the state after construction (interlocked, empty histories), same context.
    pub fn reset(&mut self) {
        let target = self.fade.target;
        self.fade = Crossfade::settled(self.contexts.len(), target);
        self.judge.guard = Guard::new(Self::guard_params(&self.p, &self.contexts[target]));
        self.judge.forget();
        self.command.forget();
        self.command.held = [0.0; 3];
        self.saturation.reset(&self.contexts[target].map);
        self.state = Self::idle_state(target);
        self.state.interlocked = self.judge.guard.interlocked();
    }

    /// Crossfades to context `index` over `seconds` (0: at once) from the current mix.
    pub fn switch(&mut self, index: usize, seconds: f64) -> Result<(), String> {
        if index >= self.contexts.len() {
            return Err(format!("context index {index} out of range"));
        }
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(format!(
                "seconds must be a non-negative number, got {seconds}"
            ));
        }
        self.fade.switch(index, seconds);
        // Measured against another map's reach from now on.
        self.saturation.reset(&self.contexts[index].map);
        self.judge
            .guard
            .retarget(Self::guard_params(&self.p, &self.contexts[index]));
        self.state.context = index;
        self.state.fade = self.fade.progress;
        Ok(())
    }

    /// No crossfade under way: φ is the target's map alone.
    fn settled(&self) -> bool {
        self.fade.progress >= 1.0
    }

    /// The tick's state before it is judged: its time, its sample and the context.
    fn blank(&self, u: Option<[f64; 3]>, t: f64) -> TickState {
        TickState {
            t,
            raw: u.unwrap_or([f64::NAN; 3]),
            context: self.fade.target,
            fade: self.fade.progress,
            ..Self::idle_state(self.fade.target)
        }
    }

    /// One tick: the command for sample `u` (None when missing) at time `t` (seconds).
    pub fn step(&mut self, u: Option<[f64; 3]>, t: f64) -> [f64; 3] {
        self.fade.advance(t);
        let target = self.fade.target;
        let j = self.judge.judge(u, t, target);
        let blank = self.blank(u, t);
        let (fade, contexts) = (&self.fade, &self.contexts);
        let st = self
            .command
            .command(blank, &j, |c| mixed(fade, contexts, c));
        if let Some(c) = j.trusted() {
            self.saturation.update(&contexts[target].map, c, t);
        }
        self.state = st;
        st.output
    }

    /// Replays rows of `cols` (2 or 3) values with their times; a row with a non-finite value
    /// is a faulty sample, as it would be live. Exactly a loop over `step`, in outputs and in
    /// the state it leaves. Once no crossfade is under way (none can start inside a run), the
    /// ticks go in blocks: φ of a block's clipped rows is looked up in one batch, and in long
    /// runs the input side of each block (guard, inflection counters, saturation monitor) is
    /// judged on a second core a block ahead of the output side, since it depends on the
    /// samples alone.
    pub fn run(&mut self, rows: &[f64], cols: usize, t: &[f64], out: &mut [f64]) {
        let n = t.len().min(rows.len() / cols).min(out.len() / cols);
        let step = |rt: &mut Self, out: &mut [f64], i: usize| {
            let v = rt.step(Some(row_sample(&rows[i * cols..], cols)), t[i]);
            out[i * cols..(i + 1) * cols].copy_from_slice(&v[..cols]);
        };
        let mut i = 0;
        while i + 1 < n && !self.settled() {
            step(self, out, i);
            i += 1;
        }
        // The last tick goes through `step`, which leaves the whole state behind.
        let last = n.saturating_sub(1);
        if i < last {
            let span = i * cols..last * cols;
            self.run_settled(&rows[span.clone()], cols, &t[i..last], &mut out[span]);
        }
        if n > 0 {
            step(self, out, last);
        }
    }

    /// `run` over ticks with no crossfade under way, a block at a time.
    fn run_settled(&mut self, rows: &[f64], cols: usize, t: &[f64], out: &mut [f64]) {
        let target = self.fade.target;
        let blank = self.blank(None, f64::NAN);
        let map = self.contexts[target].map.clone();
        let (judge, command, saturation) =
            (&mut self.judge, &mut self.command, &mut self.saturation);
        let input = rows.chunks(RUN_BLOCK * cols).zip(t.chunks(RUN_BLOCK));
        let mut judge_block = |(rows, t): (&[f64], &[f64])| {
            let judged: Vec<Judged> = rows
                .chunks_exact(cols)
                .zip(t)
                .map(|(row, &tj)| judge.judge(Some(row_sample(row, cols)), tj, target))
                .collect();
            for (j, &tj) in judged.iter().zip(t) {
                if let Some(c) = j.trusted() {
                    saturation.update(&map, c, tj);
                }
            }
            judged
        };
        let output = rows
            .chunks(RUN_BLOCK * cols)
            .zip(t.chunks(RUN_BLOCK))
            .zip(out.chunks_mut(RUN_BLOCK * cols));
        let mut output_block = |judged: &[Judged], ((rows, t), out)| {
            command_block(command, &map, blank, rows, cols, t, judged, out)
        };
        if t.len() < PARALLEL_TICKS || cores() < 2 {
            for (block, o) in input.zip(output) {
                output_block(&judge_block(block), o);
            }
            return;
        }
        let (send, receive) = mpsc::sync_channel::<Vec<Judged>>(2);
        std::thread::scope(|scope| {
            scope.spawn(move || {
                for block in input {
                    if send.send(judge_block(block)).is_err() {
                        return;
                    }
                }
            });
            for o in output {
                // Only a panic on the other core ends its blocks early; the scope passes it on.
                let Ok(judged) = receive.recv() else { break };
                output_block(&judged, o);
            }
        });
    }
}

/// The output side of `run_settled` for one block: φ of its clipped rows in one batch, then
/// each tick's command from its judgement.
#[allow(clippy::too_many_arguments)]
fn command_block(
    command: &mut Command,
    map: &MapModel,
    blank: TickState,
    rows: &[f64],
    cols: usize,
    t: &[f64],
    judged: &[Judged],
    out: &mut [f64],
) {
    // Every trusted sample is its row clipped to U.
    let clipped: Vec<f64> = rows
        .chunks_exact(cols)
        .flat_map(|row| row_sample(row, cols).map(|v| v.clamp(-1.0, 1.0)))
        .collect();
    let mut mapped = vec![0.0; clipped.len()];
    map.apply_rows(&clipped, 3, &mut mapped);
    for ((((row, &tj), j), phi), dst) in rows
        .chunks_exact(cols)
        .zip(t)
        .zip(judged)
        .zip(mapped.chunks_exact(3))
        .zip(out.chunks_exact_mut(cols))
    {
        let st = TickState {
            t: tj,
            raw: row_sample(row, cols),
            ..blank
        };
        let st = command.command(st, j, |_| settled_mix([phi[0], phi[1], phi[2]]));
        dst.copy_from_slice(&st.output[..cols]);
    }
}

/// φ of `c` under the crossfade `fade` between the maps of `contexts`.
fn mixed(fade: &Crossfade, contexts: &[Context], c: [f64; 3]) -> [f64; 3] {
    if fade.progress >= 1.0 {
        return settled_mix(contexts[fade.target].map.apply(c));
    }
    let mut out = [0.0; 3];
    for (i, ctx) in contexts.iter().enumerate() {
        let w = fade.weight(i);
        if w > 0.0 {
            let v = ctx.map.apply(c);
            for k in 0..3 {
                out[k] += w * v[k];
            }
        }
    }
    out
}

/// Ticks from which `run` judges the input side on a second core (a few ms of work, against
/// tens of µs to start a thread).
const PARALLEL_TICKS: usize = 1 << 15;

/// Ticks that `run` looks up in one batch: large enough that the batch's fixed costs vanish,
/// small enough that its buffers stay in the cache.
const RUN_BLOCK: usize = 4096;

/// A settled mix is 0 + φ (which turns -0 into +0, as a mix of several maps does).
#[inline(always)]
fn settled_mix(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| 0.0 + x)
}

/// The sample of a row of `cols` (2 or 3) values: twist 0 for a two-axis row.
#[inline(always)]
fn row_sample(row: &[f64], cols: usize) -> [f64; 3] {
    let z = if cols == 3 { row[2] } else { 0.0 };
    [row[0], row[1], z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::{build, Options, Samples};
    use crate::smoothing::{Alpha, Filter};
    use crate::table::Lookup;

    /// A map of a person reaching half way in every direction, twist ±0.5.
    fn half_reach_map() -> Arc<MapModel> {
        let mut xyz = Vec::new();
        for i in 0..2000 {
            let a = i as f64 * 0.05;
            let r = 0.5 * ((i % 40) as f64 / 39.0);
            xyz.extend_from_slice(&[r * a.cos(), r * a.sin(), 0.5 * (i as f64 * 0.013).sin()]);
        }
        let s = Samples::new(&xyz, 3, None, 60.0).unwrap();
        let o = Options {
            lookup: Lookup::Exact,
            max_gain: None,
            omit_unstable: false,
            ..Options::default()
        };
        Arc::new(build(&s, &o).unwrap().1)
    }

    fn params(smoothing: bool) -> RuntimeParams {
        RuntimeParams {
            smoothing: smoothing.then_some(SmoothingParams {
                filter: Filter::MovingAverage,
                alpha: Alpha::Inflection {
                    f_lower: 8.0,
                    f_upper: 20.0,
                },
                window: 1.0 / 3.0,
            }),
            guard_enabled: true,
            max_hold: 0.3,
            decay: 0.1,
            speed_margin: 1.5,
        }
    }

    fn runtime(smoothing: bool) -> Runtime {
        let ctx = Context {
            name: "home".into(),
            map: half_reach_map(),
            speed_bound: 5.0,
            inflection: InflectionParams::default(),
        };
        Runtime::new(params(smoothing), vec![ctx], 0).unwrap()
    }

    #[test]
    fn adr_output_is_the_map_once_the_interlock_is_released() {
        let mut rt = runtime(false);
        let map = rt.contexts()[0].map.clone();
        assert_eq!(rt.step(Some([0.3, 0.0, 0.0]), 0.0), [0.0; 3]);
        assert!(rt.state().interlocked);
        rt.step(Some([0.0; 3]), 0.02);
        let mut t = 0.02;
        let mut u = 0.0;
        while u < 0.3 {
            t += 0.01;
            u += 0.01;
            rt.step(Some([u, 0.0, 0.0]), t);
        }
        assert_eq!(rt.state().output, map.apply([u, 0.0, 0.0]));
        assert!(rt.state().fault.is_none());
    }

    #[test]
    fn run_equals_repeated_step() {
        let n = 500;
        let mut rows = Vec::new();
        let mut t = Vec::new();
        for i in 0..n {
            let s = i as f64 / 60.0;
            let v = if i % 97 == 50 {
                f64::NAN
            } else {
                0.4 * (1.3 * s).sin() + 0.03 * (75.0 * s).sin()
            };
            rows.extend_from_slice(&[v, 0.2 * (0.7 * s).cos() - 0.2, 0.1]);
            t.push(if i == 300 { s - 0.5 } else { s });
        }
        for guard in [true, false] {
            let make = || {
                let mut rt = runtime(true);
                rt.p.guard_enabled = guard;
                rt.reset();
                rt
            };
            let (mut a, mut b) = (make(), make());
            // In pieces (one of them empty), each run's state checked against the steps'.
            for (from, to) in [(0, 1), (1, 1), (1, 50), (50, 301), (301, n)] {
                let mut out = vec![0.0; 3 * (to - from)];
                a.run(&rows[3 * from..3 * to], 3, &t[from..to], &mut out);
                for i in from..to {
                    let row = &rows[3 * i..3 * i + 3];
                    let v = b.step(Some([row[0], row[1], row[2]]), t[i]);
                    assert_eq!(&out[3 * (i - from)..3 * (i - from) + 3], &v[..], "row {i}");
                }
                // Debug prints each number so that it reads back exactly.
                assert_eq!(format!("{:?}", a.state()), format!("{:?}", b.state()));
                assert_eq!(a.saturation(), b.saturation());
            }
        }
    }

    /// A signal long enough for `run` to go in blocks on two cores: a shaky sweep from neutral with a
    /// dropout, a burst of NaN rows, a jump the guard refuses and a clock that goes back.
    fn long_signal(n: usize, cols: usize) -> (Vec<f64>, Vec<f64>) {
        let mut rows = Vec::with_capacity(cols * n);
        let mut t = Vec::with_capacity(n);
        for i in 0..n {
            let s = i as f64 / 250.0;
            let mut row = [
                0.6 * (0.9 * s).sin() + 0.04 * (60.0 * s).sin(),
                0.5 * (0.4 * s).sin(),
                0.5 * (0.3 * s).sin(),
            ];
            if (20_000..20_030).contains(&i) || i % 997 == 5 {
                row[i % 3] = f64::NAN;
            }
            if i == 30_000 {
                row = [1.0, -1.0, 1.0]; // far faster than the speed bound
            }
            rows.extend_from_slice(&row[..cols]);
            t.push(if (25_000..25_010).contains(&i) {
                s - 1.0
            } else {
                s
            });
        }
        (rows, t)
    }

    #[test]
    fn a_long_run_in_blocks_equals_repeated_step_even_mid_crossfade() {
        let n = 2 * PARALLEL_TICKS + RUN_BLOCK / 2;
        let exact = half_reach_map();
        let mut nearest = (*exact).clone();
        nearest.lookup = Lookup::Nearest;
        let contexts = vec![
            Context {
                name: "exact".into(),
                map: exact,
                speed_bound: 5.0,
                inflection: InflectionParams::default(),
            },
            Context {
                name: "nearest".into(),
                map: Arc::new(nearest),
                speed_bound: 5.0,
                inflection: InflectionParams::default(),
            },
        ];
        for (cols, guard, smoothing) in [(3, true, true), (2, true, false), (3, false, true)] {
            let (rows, t) = long_signal(n, cols);
            let make = || {
                let p = RuntimeParams {
                    guard_enabled: guard,
                    ..params(smoothing)
                };
                let mut rt = Runtime::new(p, contexts.clone(), 0).unwrap();
                // The run starts in a crossfade that ends 2 s in, inside its first block.
                rt.switch(1, 2.0).unwrap();
                rt
            };
            let (mut a, mut b) = (make(), make());
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            let mut out = vec![f64::NAN; rows.len()];
            a.run(&rows, cols, &t, &mut out);
            for (i, (row, o)) in rows
                .chunks_exact(cols)
                .zip(out.chunks_exact(cols))
                .enumerate()
            {
                let v = b.step(Some(row_sample(row, cols)), t[i]);
                assert_eq!(bits(o), bits(&v[..cols]), "row {i}");
            }
            assert_eq!(format!("{:?}", a.state()), format!("{:?}", b.state()));
            assert_eq!(a.saturation(), b.saturation());
            // The stick was driven (not held by the interlock) and reached the edge.
            assert!(out.iter().filter(|v| v.abs() > 0.1).count() > rows.len() / 2);
            assert!(a.saturation().edge_share().iter().any(|&s| s > 0.0));
        }
    }

    #[test]
    fn a_dropout_that_runs_out_clears_the_smoothing_so_the_return_is_neutral() {
        // Fully smoothed, so any deflection left in the moving average would show.
        let mut p = params(true);
        p.smoothing = p.smoothing.map(|s| SmoothingParams {
            alpha: Alpha::Fixed(1.0),
            ..s
        });
        let mut rt = Runtime::new(p, runtime(true).contexts, 0).unwrap();
        rt.step(Some([0.0; 3]), 0.0);
        let mut t = 0.0;
        for i in 1..=50 {
            t = i as f64 / 100.0;
            rt.step(Some([0.4 * (i as f64 / 50.0), 0.0, 0.0]), t);
        }
        assert!(rt.state().output[0] > 0.3);
        // Missing for longer than max_hold (0.3 s) but less than the window (1/3 s): the
        // deflection from before the dropout would still be inside the window.
        for i in 1..=31 {
            rt.step(None, t + i as f64 / 100.0);
        }
        assert_eq!(rt.state().output, [0.0; 3]);
        assert!(rt.state().interlocked);
        assert_eq!(rt.step(Some([0.0; 3]), t + 0.32), [0.0; 3]);
        assert!(!rt.state().interlocked);
    }

    #[test]
    fn crossfade_moves_monotonically_and_arrives_on_time() {
        let a = half_reach_map();
        let ctx = vec![
            Context {
                name: "home".into(),
                map: a.clone(),
                speed_bound: 5.0,
                inflection: InflectionParams::default(),
            },
            Context {
                name: "street".into(),
                map: a,
                speed_bound: 5.0,
                inflection: InflectionParams::default(),
            },
        ];
        let mut rt = Runtime::new(
            RuntimeParams {
                guard_enabled: false,
                ..params(false)
            },
            ctx,
            0,
        )
        .unwrap();
        rt.step(Some([0.1, 0.0, 0.0]), 0.0);
        rt.switch(1, 0.5).unwrap();
        let mut last = 0.0;
        for i in 1..=40 {
            let t = 0.02 * i as f64;
            rt.step(Some([0.1, 0.0, 0.0]), t);
            let f = rt.state().fade;
            assert!(f >= last);
            last = f;
            if t >= 0.52 {
                assert_eq!(f, 1.0);
            }
        }
        // Switching back half way continues from the current mix.
        rt.switch(0, 1.0).unwrap();
        rt.step(Some([0.1, 0.0, 0.0]), 1.0);
        rt.step(Some([0.1, 0.0, 0.0]), 1.5);
        assert!((rt.fade.weight(0) - 0.5).abs() < 1e-12 && (rt.fade.weight(1) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn guard_output_stays_inside_u_and_reaches_neutral_within_max_hold() {
        let mut rt = runtime(true);
        rt.step(Some([0.0; 3]), 0.0);
        let mut t = 0.0;
        for i in 1..60 {
            t = i as f64 / 60.0;
            rt.step(
                Some([0.4 * (i as f64 / 60.0), 0.0, 0.2 * (i as f64 / 60.0)]),
                t,
            );
        }
        let held = rt.state().output;
        assert!(held[0] > 0.5);
        let mut neutral_at = None;
        for i in 1..60 {
            let tt = t + i as f64 / 60.0;
            let o = rt.step(None, tt);
            assert!(o.iter().all(|v| v.abs() <= 1.0));
            assert!(o[0] <= held[0]);
            if o == [0.0; 3] && neutral_at.is_none() {
                neutral_at = Some(tt - t);
            }
        }
        assert!(neutral_at.unwrap() <= 0.3 + 1e-9);
    }
}
