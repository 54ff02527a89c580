//! A cheap running statistic of how often the stick sits at the edge of the person's recorded
//! reach, per direction sector: the rebuild hint.
//!
//! Each good sample that is moving (at least `moving` of the way to the reach edge of its twist
//! bin) adds its time step to its sector's *active* time; if it is at the edge (s ≥ `edge`, with
//! s = |u| / R_H(d) of the active bin) to the *at edge* time, and if clearly beyond the reach
//! the map was built from (s ≥ `beyond`) to the *beyond* time. All three decay with time constant
//! `tau` seconds, so the shares describe the last few minutes. Under the recording the map was
//! built from no kept sample lies beyond the hull, so a sector whose stick spends a good share of
//! its time beyond it means the person now reaches further there (or the stick's centre moved):
//! the map clips what they can do, and a new recording would fit better. Nothing here changes
//! the output: the runtime only reports it.

use crate::coverage::sector_of;
use crate::hull::P2;
use crate::mapping::MapModel;

/// Direction sectors, 45° each counter-clockwise from +x (the rebuild hint names them).
pub const SECTORS: usize = 8;

/// The levels of `Saturation::times`: moving at all, at the edge, beyond the reach.
const MOVING: usize = 0;
const AT_EDGE: usize = 1;
const BEYOND: usize = 2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaturationParams {
    /// Time constant of the running shares (s).
    pub tau: f64,
    /// Samples with s below this are resting or passing through, not counted.
    pub moving: f64,
    /// s at or above this is at the edge.
    pub edge: f64,
    /// s at or above this is beyond the recorded reach.
    pub beyond: f64,
    /// A longer gap between samples counts as this long (a stalled loop is not time at the edge).
    pub max_dt: f64,
    /// A sector needs at least this much (decayed) active time before it can suggest a rebuild.
    pub min_active: f64,
    /// Share of a sector's active time beyond the reach that suggests a rebuild.
    pub drift_share: f64,
}

impl Default for SaturationParams {
    fn default() -> Self {
        SaturationParams {
            tau: 120.0,
            moving: 0.25,
            edge: 0.95,
            beyond: 1.1,
            max_dt: 0.1,
            min_active: 10.0,
            drift_share: 0.2,
        }
    }
}

/// The running per-sector times (seconds, decayed).
#[derive(Clone, Debug, PartialEq)]
pub struct Saturation {
    p: SaturationParams,
    /// Per level (moving, at the edge, beyond the reach) and sector.
    times: [[f64; SECTORS]; 3],
    /// Per bin of the map measured against, a squared radius below which every direction has
    /// s < `moving` (0 where no such radius is sure): most samples at rest need no reach lookup.
    resting: Vec<f64>,
    last_t: Option<f64>,
    /// The last two tick lengths with their decay factors exp(-dt / tau), the latest first: a
    /// steady loop's clock rounds its tick to a few lengths, mostly alternating between two.
    decay: [(f64, f64); 2],
}

impl Saturation {
    /// Empty times, measured against `map`'s reach from now on.
    pub fn new(p: SaturationParams, map: &MapModel) -> Self {
        // 0.1% short of the bound, far beyond any rounding in either s or the bound.
        let resting = map
            .hulls
            .iter()
            .map(|hull| (0.999 * p.moving * rest_radius(hull)).powi(2))
            .collect();
        Saturation {
            p,
            times: [[0.0; SECTORS]; 3],
            resting,
            last_t: None,
            // No tick is 0 long, so these are never used.
            decay: [(0.0, 1.0); 2],
        }
    }

    /// Forgets everything: a reset, or a new map to measure against.
    pub fn reset(&mut self, map: &MapModel) {
        *self = Saturation::new(self.p, map);
    }

    /// exp(-dt / tau), from the last two ticks' when dt is one of theirs.
    #[inline]
    fn keep(&mut self, dt: f64) -> f64 {
        if dt != self.decay[0].0 {
            if dt != self.decay[1].0 {
                self.decay[1] = (dt, (-dt / self.p.tau).exp());
            }
            self.decay.swap(0, 1);
        }
        self.decay[0].1
    }

    /// Adds one good sample `u` (raw, in [-1, 1]) at time `t`, measured against `map`'s reach
    /// (the map given to `new` or `reset`).
    pub fn update(&mut self, map: &MapModel, u: [f64; 3], t: f64) {
        if !t.is_finite() || !u.iter().all(|v| v.is_finite()) {
            return;
        }
        let dt = match self.last_t {
            Some(last) => (t - last).clamp(0.0, self.p.max_dt),
            None => 0.0,
        };
        self.last_t = Some(t);
        if dt > 0.0 {
            let keep = self.keep(dt);
            // One loop of fixed length, which the compiler unrolls into vector multiplies.
            let times = self.times.as_flattened_mut();
            times.iter_mut().for_each(|v| *v *= keep);
        }
        if dt == 0.0 {
            return;
        }
        let bin = if map.two_axis {
            0
        } else {
            map.bins.index(u[2])
        };
        if u[0] * u[0] + u[1] * u[1] < self.resting[bin] {
            return; // s < moving, whatever the direction
        }
        let r = u[0].hypot(u[1]);
        if r == 0.0 {
            return;
        }
        let d = [u[0] / r, u[1] / r];
        let reach = map.reach(bin).distance(d);
        let s = if reach > 0.0 {
            r / reach
        } else {
            f64::INFINITY
        };
        if s < self.p.moving {
            return;
        }
        let k = sector(d);
        self.times[MOVING][k] += dt;
        if s >= self.p.edge {
            self.times[AT_EDGE][k] += dt;
        }
        if s >= self.p.beyond {
            self.times[BEYOND][k] += dt;
        }
    }

    pub fn active(&self) -> &[f64] {
        &self.times[MOVING]
    }

    fn share(part: &[f64; SECTORS], whole: &[f64; SECTORS]) -> Vec<f64> {
        part.iter()
            .zip(whole)
            .map(|(p, w)| if *w > 0.0 { p / w } else { 0.0 })
            .collect()
    }

    /// Per sector: the share of active time at the edge of the reach.
    pub fn edge_share(&self) -> Vec<f64> {
        Self::share(&self.times[AT_EDGE], &self.times[MOVING])
    }

    /// Per sector: the share of active time beyond the recorded reach.
    pub fn beyond_share(&self) -> Vec<f64> {
        Self::share(&self.times[BEYOND], &self.times[MOVING])
    }

    /// The sectors whose reach has drifted enough to suggest a new recording.
    pub fn drifted(&self) -> Vec<usize> {
        let beyond = self.beyond_share();
        (0..SECTORS)
            .filter(|&k| self.active()[k] >= self.p.min_active && beyond[k] >= self.p.drift_share)
            .collect()
    }
}

/// The distance from neutral to the nearest point of the polygon `hull` (counter-clockwise), if
/// neutral is clearly inside it, else 0. Every ray from neutral leaves the polygon no nearer, so
/// its reach R_H is at least this in every direction. Clearly inside: each edge's line passes
/// at least 1e-9 from neutral, on its outer side; so no edge is taken for one through neutral
/// (where R_H is 0), and a star polygon has no edge that does not see neutral.
fn rest_radius(hull: &[P2]) -> f64 {
    let n = hull.len();
    let mut nearest = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (hull[i], hull[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = e[0].hypot(e[1]);
        if len == 0.0 {
            continue;
        }
        // The outward normal of a counter-clockwise edge points right; c is its line's offset.
        let c = (e[1] * a[0] - e[0] * a[1]) / len;
        if c.is_nan() || c <= 1e-9 {
            return 0.0;
        }
        // The point of the edge nearest neutral.
        let along = (-(a[0] * e[0] + a[1] * e[1]) / (len * len)).clamp(0.0, 1.0);
        nearest = nearest.min((a[0] + along * e[0]).hypot(a[1] + along * e[1]));
    }
    if n >= 3 && nearest.is_finite() {
        nearest
    } else {
        0.0
    }
}

/// `sector_of(d)`, without its atan2 when d is clearly inside a sector: an angle's octant
/// follows from the signs of x, y and |y| - |x|. Near a boundary (within a relative 1e-9, far
/// beyond atan2's rounding) it asks `sector_of`, so the answer is the same.
#[inline]
fn sector(d: [f64; 2]) -> usize {
    let [x, y] = d;
    let (ax, ay) = (x.abs(), y.abs());
    let margin = 1e-9 * (ax + ay);
    if ax <= margin || ay <= margin || (ax - ay).abs() <= margin {
        return sector_of(x, y, SECTORS);
    }
    // Counter-clockwise from +x, 45° each.
    match (y > 0.0, x > 0.0, ay > ax) {
        (true, true, false) => 0,
        (true, true, true) => 1,
        (true, false, true) => 2,
        (true, false, false) => 3,
        (false, false, false) => 4,
        (false, false, true) => 5,
        (false, true, true) => 6,
        (false, true, false) => 7,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapping::{Bins, Curve, Twist, TwistMap};
    use crate::radial::Gate;
    use crate::table::Lookup;

    /// A one-bin map whose reach is the square [-0.5, 0.5]^2.
    fn half_square() -> MapModel {
        let hull = vec![[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]];
        map_of(vec![hull], false)
    }

    fn map_of(hulls: Vec<Vec<[f64; 2]>>, two_axis: bool) -> MapModel {
        let count = hulls.len();
        MapModel::new(
            hulls,
            Curve {
                gate: Gate::Square,
                deadzone: 0.0,
                max_gain: None,
                gamma: 1.0,
                anti_deadzone: 0.0,
            },
            TwistMap::new(Twist::Keep, 1.0, 1.0, None, 0.0),
            Bins {
                count,
                z_lo: -1.0,
                z_hi: 1.0,
                blend: 0.0,
            },
            Lookup::Exact,
            2,
            two_axis,
        )
    }

    /// The statistic as first written, to check the faster one against: a vector per sector,
    /// exp(-dt / tau) worked out every tick, the sector by atan2.
    struct Oracle {
        p: SaturationParams,
        times: [Vec<f64>; 3],
        last_t: Option<f64>,
    }

    impl Oracle {
        fn new() -> Self {
            Oracle {
                p: SaturationParams::default(),
                times: std::array::from_fn(|_| vec![0.0; 8]),
                last_t: None,
            }
        }

        fn update(&mut self, map: &MapModel, u: [f64; 3], t: f64) {
            if !t.is_finite() || !u.iter().all(|v| v.is_finite()) {
                return;
            }
            let dt = match self.last_t {
                Some(last) => (t - last).clamp(0.0, self.p.max_dt),
                None => 0.0,
            };
            self.last_t = Some(t);
            if dt > 0.0 {
                let keep = (-dt / self.p.tau).exp();
                for v in self.times.iter_mut().flatten() {
                    *v *= keep;
                }
            }
            let r = u[0].hypot(u[1]);
            if r == 0.0 || dt == 0.0 {
                return;
            }
            let d = [u[0] / r, u[1] / r];
            let bin = if map.two_axis {
                0
            } else {
                map.bins.index(u[2])
            };
            let reach = map.reach(bin).distance(d);
            let s = if reach > 0.0 {
                r / reach
            } else {
                f64::INFINITY
            };
            if s < self.p.moving {
                return;
            }
            let k = sector_of(d[0], d[1], 8);
            for (times, from) in self.times.iter_mut().zip([0.0, self.p.edge, self.p.beyond]) {
                if s >= from {
                    times[k] += dt;
                }
            }
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn the_running_times_are_bit_for_bit_those_of_the_straightforward_statistic() {
        let mut rng = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // Bins of different reach: convex, touching neutral (no reach in some directions), star
        // shaped, and star shaped with an edge along a ray from neutral.
        let hulls = vec![
            vec![[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
            vec![
                [-0.3, -0.9],
                [0.8, -0.2],
                [0.6, 0.7],
                [-0.4, 0.5],
                [-0.9, 0.0],
            ],
            vec![[0.0, 0.0], [0.9, 0.1], [0.2, 0.8]],
            vec![
                [0.8, 0.0],
                [0.2, 0.2],
                [0.0, 0.8],
                [-0.2, 0.2],
                [-0.8, 0.0],
                [-0.2, -0.2],
                [0.0, -0.8],
                [0.2, -0.2],
            ],
            vec![[0.8, 0.0], [0.6, 0.6], [0.2, 0.2], [-0.8, 0.1], [0.0, -0.8]],
        ];
        for map in [map_of(hulls.clone(), false), map_of(hulls, true)] {
            let mut fast = Saturation::new(SaturationParams::default(), &map);
            let mut oracle = Oracle::new();
            let (mut i, mut t) = (0u64, 0.0);
            for _ in 0..200_000 {
                // Mostly a steady 250 Hz clock (rounded to a few tick lengths), and now and then
                // a repeated or earlier time, a stall, a jitter, a broken clock.
                let c = uniform();
                t = if c < 0.9 {
                    i += 1;
                    i as f64 / 250.0
                } else if c < 0.93 {
                    t
                } else if c < 0.95 {
                    t - 0.5 * uniform()
                } else if c < 0.97 {
                    i += (1000.0 * uniform()) as u64;
                    i as f64 / 250.0
                } else if c < 0.99 {
                    t + 0.01 * uniform()
                } else {
                    f64::NAN
                };
                let (x, y, z) = (
                    2.4 * uniform() - 1.2,
                    2.4 * uniform() - 1.2,
                    2.0 * uniform() - 1.0,
                );
                let c = uniform();
                let u = if c < 0.1 {
                    [0.0, 0.0, z]
                } else if c < 0.15 {
                    [0.05 * x, 0.05 * y, z]
                } else if c < 0.3 {
                    // Around the radius below which a bin's samples are all at rest.
                    let (r, a) = (0.3 * uniform(), std::f64::consts::TAU * uniform());
                    [r * a.cos(), r * a.sin(), z]
                } else if c < 0.35 {
                    // Just either side of it where the reach is nearest: along an axis in the
                    // square's bin, a quarter of the way to its edge at 0.5.
                    let r = 0.125 * (0.99 + 0.02 * uniform());
                    let on = [[r, 0.0], [0.0, r], [-r, 0.0], [0.0, -r]];
                    let [ax, ay] = on[(4.0 * uniform()) as usize];
                    [ax, ay, -0.9]
                } else if c < 0.2 {
                    // On an axis or a diagonal: the sector boundaries.
                    let a = x.abs();
                    let on = [
                        [a, 0.0],
                        [0.0, -a],
                        [-a, 0.0],
                        [h * a, h * a],
                        [-h * a, h * a],
                    ];
                    let [bx, by] = on[(5.0 * uniform()) as usize];
                    [bx, by, z]
                } else if c < 0.21 {
                    [f64::NAN, y, z]
                } else {
                    [x, y, z]
                };
                fast.update(&map, u, t);
                oracle.update(&map, u, t);
                for (level, want) in fast.times.iter().zip(&oracle.times) {
                    assert_eq!(bits(level), bits(want), "t = {t}, u = {u:?}");
                }
            }
            // Every sector and every level was reached, and the times were not all decayed away.
            assert!(
                fast.times[BEYOND].iter().all(|&v| v > 0.0),
                "{:?}",
                fast.times
            );
        }
    }

    #[test]
    fn the_octant_shortcut_agrees_with_sector_of() {
        // Every direction on a fine circle, and the boundaries themselves and next to them.
        let mut dirs: Vec<[f64; 2]> = (0..100_000)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 100_000.0;
                [a.cos(), a.sin()]
            })
            .collect();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for b in [
            [1.0, 0.0],
            [h, h],
            [0.0, 1.0],
            [-h, h],
            [-1.0, 0.0],
            [-h, -h],
            [0.0, -1.0],
        ] {
            for e in [
                0.0, 1e-300, 1e-15, 1e-12, 1e-9, 1e-8, -1e-300, -1e-15, -1e-12, -1e-9,
            ] {
                dirs.push([b[0] + e, b[1] - e]);
                dirs.push([b[0] - e, b[1] + e]);
            }
        }
        dirs.push([h, -0.0]);
        dirs.push([-1.0, -0.0]);
        for d in dirs {
            assert_eq!(sector(d), sector_of(d[0], d[1], SECTORS), "{d:?}");
        }
    }

    #[test]
    fn the_rest_radius_is_the_distance_to_the_nearest_edge_while_neutral_is_clearly_inside() {
        let square = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]];
        assert_eq!(rest_radius(&square), 0.5);
        // Off centre: the nearest edge is 0.1 away; a repeated vertex changes nothing.
        let shifted = [
            [-0.1, -0.5],
            [0.9, -0.5],
            [0.9, 0.5],
            [0.9, 0.5],
            [-0.1, 0.5],
        ];
        assert!((rest_radius(&shifted) - 0.1).abs() < 1e-15);
        // The nearest point is a vertex: a star's inner corner at (0.2, 0.2).
        let star = [[0.8, 0.0], [0.2, 0.2], [0.0, 0.8], [-0.8, 0.0], [0.0, -0.8]];
        assert!((rest_radius(&star) - 0.2f64.hypot(0.2)).abs() < 1e-15);
        // Neutral on an edge, outside, on an edge's line (a star's edge along a ray), clockwise,
        // too few vertices: no radius is sure.
        assert_eq!(rest_radius(&[[0.0, -0.5], [0.5, 0.0], [0.0, 0.5]]), 0.0);
        assert_eq!(rest_radius(&[[0.1, -0.5], [0.5, 0.0], [0.1, 0.5]]), 0.0);
        let along_ray = [[0.8, 0.0], [0.6, 0.6], [0.2, 0.2], [-0.8, 0.1], [0.0, -0.8]];
        assert_eq!(rest_radius(&along_ray), 0.0);
        let clockwise: Vec<_> = square.iter().rev().copied().collect();
        assert_eq!(rest_radius(&clockwise), 0.0);
        assert_eq!(rest_radius(&[[0.5, 0.0], [-0.5, 0.5]]), 0.0);
        assert_eq!(rest_radius(&[]), 0.0);
        assert_eq!(
            rest_radius(&[[f64::NAN, 0.0], [0.5, 0.5], [-0.5, 0.5]]),
            0.0
        );
    }

    fn feed(s: &mut Saturation, map: &MapModel, u: [f64; 3], seconds: f64, t0: f64) -> f64 {
        let n = (seconds * 60.0) as usize;
        for i in 0..n {
            s.update(map, u, t0 + i as f64 / 60.0);
        }
        t0 + n as f64 / 60.0
    }

    #[test]
    fn pushing_past_the_recorded_reach_in_one_direction_flags_that_sector() {
        let map = half_square();
        let mut s = Saturation::new(SaturationParams::default(), &map);
        // 30 s to the right at 0.7 (beyond the reach of 0.5), 30 s forward at 0.4 (inside).
        let t = feed(&mut s, &map, [0.7, 0.0, 0.0], 30.0, 0.0);
        feed(&mut s, &map, [0.0, 0.4, 0.0], 30.0, t);
        assert_eq!(s.drifted(), vec![0]);
        assert!(s.beyond_share()[0] > 0.99);
        assert_eq!(s.beyond_share()[2], 0.0);
        assert_eq!(s.edge_share()[2], 0.0);
        // Accrued while there (tau (1 - e^(-30/tau))), then decayed for the 30 s away.
        let decay = (-30.0f64 / 120.0).exp();
        let want = 120.0 * (1.0 - decay) * decay;
        assert!((s.active()[0] - want).abs() < 0.1, "{}", s.active()[0]);
    }

    #[test]
    fn staying_inside_the_reach_never_flags() {
        let map = half_square();
        let mut s = Saturation::new(SaturationParams::default(), &map);
        let mut t = 0.0;
        for k in 0..8 {
            let a = (k as f64 + 0.5) * std::f64::consts::FRAC_PI_4;
            // Up to the edge (s = 1) but not beyond.
            let r = 0.5 / a.cos().abs().max(a.sin().abs());
            t = feed(&mut s, &map, [r * a.cos(), r * a.sin(), 0.0], 20.0, t);
        }
        assert!(s.drifted().is_empty());
        assert!(
            s.edge_share().iter().all(|&e| e > 0.99),
            "{:?}",
            s.edge_share()
        );
    }

    #[test]
    fn too_little_time_in_a_sector_does_not_flag_and_resting_does_not_count() {
        let map = half_square();
        let mut s = Saturation::new(SaturationParams::default(), &map);
        let t = feed(&mut s, &map, [0.7, 0.0, 0.0], 5.0, 0.0);
        feed(&mut s, &map, [0.05, 0.0, 0.0], 60.0, t);
        assert!(s.drifted().is_empty());
        assert!(s.active()[0] < 5.0);
    }

    #[test]
    fn a_stalled_loop_counts_at_most_max_dt_and_bad_samples_are_ignored() {
        let map = half_square();
        let mut s = Saturation::new(SaturationParams::default(), &map);
        s.update(&map, [0.7, 0.0, 0.0], 0.0);
        s.update(&map, [0.7, 0.0, 0.0], 100.0);
        assert!((s.active()[0] - 0.1).abs() < 1e-12);
        s.update(&map, [f64::NAN, 0.0, 0.0], 100.1);
        s.update(&map, [0.7, 0.0, 0.0], f64::NAN);
        assert!((s.active()[0] - 0.1).abs() < 1e-12);
        s.reset(&map);
        assert_eq!(s.active()[0], 0.0);
    }
}
