//! The star-shaped reach model: a radius at each of K evenly spaced ray angles, joined by
//! straight segments (piecewise-linear in x–y), so the boundary meets every ray from the origin
//! exactly once and a bay in the person's reach stays a bay.
//!
//! Each ray's radius comes from observations of how far the data reaches along it: every sample
//! counts for its nearest ray, and every segment between consecutive samples counts for each ray
//! it crosses (at the crossing), which keeps sparse, fast sweeps from leaving gaps. The radius is
//! a trimmed maximum (a high quantile), so a stray sample or two cannot set it; rays with too few
//! observations (fewer than the mean per ray: directions the person did not work in) are bridged
//! from their supported neighbours, as a hull would; one light circular smoothing pass follows.
//! See docs/definitions.md for the exact rule.
//!
//! A hand moves a ray or so a sample, so a track's observations are about as many as its
//! samples and are stored. A track of jumps across the stick crosses up to half the rays a
//! sample: its observations are counted, and only the largest a radius can be are kept.

use crate::hull::P2;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Fewest and most rays; K grows with the square root of the bin's sample count between them.
pub const MIN_RAYS: usize = 32;
pub const MAX_RAYS: usize = 360;
/// The top max(TRIM, ⌊TAIL · n⌋) observations of a ray are set aside before taking its radius.
pub const TRIM: usize = 3;
pub const TAIL: f64 = 0.01;
/// A ray with fewer observations than this, or than the mean per ray, has no radius of its own
/// and is bridged: directions the person worked in get at least their share of the data.
pub const MIN_OBSERVATIONS: usize = 2 * TRIM + 1;
/// Samples and crossings this close to neutral are the stick at rest, which says nothing of
/// reach (the runtime's neutral radius).
pub const REST: f64 = 0.05;

/// K for a bin of `n` samples: 8·⌊√n / 8⌋ (a multiple of 8, so the axes and diagonals are rays),
/// clamped to [MIN_RAYS, MAX_RAYS].
pub fn ray_count(n: usize) -> usize {
    (8 * ((n as f64).sqrt() / 8.0) as usize).clamp(MIN_RAYS, MAX_RAYS)
}

/// Unit direction of ray k of K.
fn ray(k: usize, rays: usize) -> P2 {
    let a = TAU * k as f64 / rays as f64;
    [a.cos(), a.sin()]
}

fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Where ray e crosses the segment p→q: the distance along e, when p and q lie strictly on
/// opposite sides of e's line and the crossing is on e's side of the origin.
fn crossing(e: P2, p: P2, q: P2) -> Option<f64> {
    let (sp, sq) = (cross(e, p), cross(e, q));
    if sp * sq >= 0.0 {
        return None;
    }
    let w = sq / (sq - sp); // the weight of p at the crossing
    let x = [w * p[0] + (1.0 - w) * q[0], w * p[1] + (1.0 - w) * q[1]];
    let along = x[0] * e[0] + x[1] * e[1];
    (along > 0.0).then_some(along)
}

/// One sample of a bin's track (its samples in recording order): the point, `polar(p)`
/// (computed once for every track the sample is in), and whether the movement from the visit
/// before is one to learn from (both kept, adjacent in the recording, in this bin).
#[derive(Clone, Copy, Debug)]
pub struct Visit {
    pub p: P2,
    pub polar: (f64, f64),
    pub joined: bool,
}

/// Length and angle in [0, 2π) of a point in [-1, 1]² (where the squares cannot overflow).
/// Within REST of neutral, where no ray learns from the point, the angle is left at 0. The
/// angle is `fast_angle`'s, within ANGLE_ERROR of `exact_angle`; `position` turns it into the
/// exact rule's ray and floor.
pub fn polar(p: P2) -> (f64, f64) {
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    if r <= REST {
        return (r, 0.0);
    }
    (r, fast_angle(p))
}

/// The angle that defines a sample's rays: atan2 taken into [0, 2π).
fn exact_angle(p: P2) -> f64 {
    p[1].atan2(p[0]).rem_euclid(TAU)
}

/// A bound on |fast_angle(p) - exact_angle(p)|: the polynomial's 2e-8 (Abramowitz & Stegun
/// 4.4.49) with room for rounding; `fast_angle_is_within_its_bound` checks it.
const ANGLE_ERROR: f64 = 1e-7;

/// atan2(y, x) in [0, 2π) for p ≠ 0 to within ANGLE_ERROR, without a libm call (the libm
/// call was most of the cost of splitting the samples): an odd polynomial for atan on [0, 1],
/// unfolded to the octant of p.
fn fast_angle(p: P2) -> f64 {
    const C: [f64; 8] = [
        -0.333_331_452_8,
        0.199_935_508_5,
        -0.142_088_994_4,
        0.106_562_639_3,
        -0.075_289_640_0,
        0.042_909_613_8,
        -0.016_165_736_7,
        0.002_866_225_7,
    ];
    let (ax, ay) = (p[0].abs(), p[1].abs());
    let steep = ay > ax;
    let t = if steep { ax / ay } else { ay / ax };
    let t2 = t * t;
    let mut poly = 0.0;
    for c in C.iter().rev() {
        poly = poly * t2 + c;
    }
    let mut a = t + t * t2 * poly; // atan(t) in [0, π/4]
    if steep {
        a = FRAC_PI_2 - a;
    }
    if p[0] < 0.0 {
        a = PI - a;
    }
    if p[1] < 0.0 {
        a = TAU - a;
    }
    a
}

/// The K rays of a polygon: their unit directions, and the scales `position` needs.
struct Rays {
    dirs: Vec<P2>,
    per_radian: f64,
    /// ANGLE_ERROR in half-rays: how far 2·fast position may be from 2·exact position.
    half_margin: f64,
}

impl Rays {
    fn new(rays: usize) -> Self {
        let per_radian = rays as f64 / TAU;
        Rays {
            dirs: (0..rays).map(|k| ray(k, rays)).collect(),
            per_radian,
            half_margin: 2.0 * ANGLE_ERROR * per_radian,
        }
    }

    fn count(&self) -> usize {
        self.dirs.len()
    }

    /// Ray number j in [0, 2K) taken mod K, by a comparison (a division takes tens of cycles,
    /// once a ray on the long walks).
    #[inline]
    fn wrap(&self, j: usize) -> usize {
        let k = self.count();
        debug_assert!(j < 2 * k);
        if j >= k {
            j - k
        } else {
            j
        }
    }

    /// The nearest ray (mod K) and ⌊position in rays⌋ of a point past REST whose `fast_angle`
    /// is `a`: exactly those of `exact_angle(p) · K / 2π`. The rays and the half-way lines
    /// between them are the whole numbers of h = 2·a·K / 2π, and the exact 2·position lies
    /// within `half_margin` of h (the angle's error, scaled); when the whole number nearest h
    /// is farther than that, ⌊⌊h⌋ / 2⌋ and ⌈⌊h⌋ / 2⌉ are the answers. Otherwise (h near a ray,
    /// a half-way line or the wrap at 0) the exact angle decides.
    #[inline]
    fn position(&self, p: P2, a: f64) -> (usize, usize) {
        let rays = self.count();
        let h = 2.0 * (a * self.per_radian); // in [0, 2K]: a is in [0, 2π]
        let (round, off) = round_whole(h);
        if off.abs() >= self.half_margin {
            let half = round - usize::from(off < 0.0); // ⌊h⌋
            let near = half.div_ceil(2);
            return (if near == rays { 0 } else { near }, half / 2);
        }
        self.by_exact_angle(p)
    }

    /// `position` from the exact angle: out of the way of the common case, whose registers
    /// the libm call would otherwise clobber.
    #[cold]
    #[inline(never)]
    fn by_exact_angle(&self, p: P2) -> (usize, usize) {
        let f = exact_angle(p) * self.per_radian; // in [0, K]
        (nearest(f) % self.count(), whole(f))
    }
}

/// The whole number nearest h ≥ 0 (h < 2³¹) and h minus it, exactly: h + 2⁵² is rounded to a
/// whole number, which its low bits hold (a few instructions, where a checked float-to-integer
/// conversion and back takes a dozen).
#[inline]
fn round_whole(h: f64) -> (usize, f64) {
    const SHIFT: f64 = (1u64 << 52) as f64;
    let shifted = h + SHIFT;
    (shifted.to_bits() as u32 as usize, h - (shifted - SHIFT))
}

/// ⌊f⌋ for a position f in [0, MAX_RAYS]: through i32, which x86-64 converts in one
/// instruction (a saturating cast to usize takes about ten).
#[inline]
fn whole(f: f64) -> usize {
    debug_assert!((0.0..=MAX_RAYS as f64).contains(&f));
    f as i32 as usize
}

/// The nearest whole number to a position f in [0, MAX_RAYS], halves away from zero
/// (`f64::round`, without a libm call: f - ⌊f⌋ is exact).
#[inline]
fn nearest(f: f64) -> usize {
    let w = whole(f);
    if f - w as f64 >= 0.5 {
        w + 1
    } else {
        w
    }
}

/// Every ray's observations: how many it has, and those its radius can depend on.
struct Observations {
    counts: Vec<usize>,
    /// Per ray: all its observations, or (for a track of long jumps) a part that holds every
    /// value its trimmed maximum can be (`Largest`), and nothing for a ray without a radius.
    values: Vec<Vec<f64>>,
}

/// Crossings the direct pass may store per visit before the track counts as one of long jumps:
/// a recording of hand movements has at most about 0.1 a visit (at 60 Hz to 1 kHz), while a
/// jump across the stick crosses up to half the rays, and storing each crossing took gigabytes
/// for a long recording.
const CROSSINGS_PER_VISIT: usize = 1;

/// The (trim + 1)-th largest of its n observations sets a supported ray's radius.
fn trim(n: usize) -> usize {
    TRIM.max((TAIL * n as f64) as usize)
}

/// Fewest observations a ray needs for a radius of its own, of `total` over `rays`.
fn least(total: usize, rays: usize) -> usize {
    MIN_OBSERVATIONS.max(total.div_ceil(rays))
}

/// Every ray's observations: the distance of each sample past REST for its nearest ray, and
/// the crossings of each joined segment. Stored one by one up to `budget` crossings; past it,
/// counted first and then only the largest kept (the same radii, in bounded memory).
fn observations(
    track: impl Iterator<Item = Visit> + Clone,
    len: usize,
    rays: &Rays,
    budget: usize,
) -> Observations {
    if let Some(values) = all_observations(track.clone(), len, rays, budget) {
        return Observations {
            counts: values.iter().map(Vec::len).collect(),
            values,
        };
    }
    let counts = counted(track.clone(), rays);
    let least = least(counts.iter().sum(), rays.count());
    // A ray's radius is its (trim + 1)-th largest: keep that many of the largest.
    let keep: Vec<usize> = counts
        .iter()
        .map(|&n| if n < least { 0 } else { trim(n) + 1 })
        .collect();
    let values = largest(track, rays, keep);
    Observations { counts, values }
}

/// A visit past REST, as the passes over a track see it.
struct Step {
    p: P2,
    r: f64,
    /// The nearest ray, and ⌊position in rays⌋.
    near: usize,
    f: usize,
    /// The visit before, with its ⌊position⌋, when the segment from it counts: both past
    /// REST, joined, and on different rays' sides.
    from: Option<(P2, usize)>,
}

/// `step` for each visit of `track` past REST, in order, while it returns true.
fn each_step(track: impl Iterator<Item = Visit>, rays: &Rays, mut step: impl FnMut(Step) -> bool) {
    let mut prev: Option<(P2, usize)> = None;
    for Visit {
        p,
        polar: (r, a),
        joined,
    } in track
    {
        if r <= REST {
            prev = None;
            continue;
        }
        let (near, f) = rays.position(p, a);
        let from = prev.filter(|&(_, fq)| joined && fq != f);
        if !step(Step {
            p,
            r,
            near,
            f,
            from,
        }) {
            return;
        }
        prev = Some((p, f));
    }
}

/// Every observation, one list a ray; None once more than `budget` crossings are stored (the
/// samples are one each).
fn all_observations(
    track: impl Iterator<Item = Visit>,
    len: usize,
    rays: &Rays,
    budget: usize,
) -> Option<Vec<Vec<f64>>> {
    let k = rays.count();
    // Each ray sees about its share of the samples, and as many crossings again.
    let share = 2 * len / k + 4;
    let mut obs: Vec<Vec<f64>> = (0..k).map(|_| Vec::with_capacity(share)).collect();
    let mut crossed = 0;
    each_step(track, rays, |s| {
        obs[s.near].push(s.r);
        let Some((q, fq)) = s.from else {
            return true;
        };
        crossed += crossings(q, fq, s.p, s.f, rays, &mut obs);
        crossed <= budget
    });
    (crossed <= budget).then_some(obs)
}

/// Stores the crossings of the segment q→p past REST; returns how many. Out of line: most
/// visits have none to store.
#[inline(never)]
fn crossings(q: P2, fq: usize, p: P2, f: usize, rays: &Rays, obs: &mut [Vec<f64>]) -> usize {
    let k = rays.count();
    let Some((first, steps)) = span(q, fq, p, f, k) else {
        return 0;
    };
    let mut stored = 0;
    for j in (first + 1..=first + steps).map(|j| rays.wrap(j)) {
        if let Some(d) = crossing_past_rest(rays.dirs[j], q, p) {
            obs[j].push(d);
            stored += 1;
        }
    }
    stored
}

/// The rays the segment q→p (⌊positions⌋ fq ≠ f) may cross: first + 1 ..= first + steps (mod
/// K), the rays strictly past one end up to the other, walked the short way round; None when
/// q and p are in line with neutral. The exact crossing test decides; the positions only
/// choose which rays to test.
fn span(q: P2, fq: usize, p: P2, f: usize, k: usize) -> Option<(usize, usize)> {
    let turn = cross(q, p);
    if turn == 0.0 {
        return None;
    }
    let (first, last) = if turn > 0.0 { (fq, f) } else { (f, fq) };
    Some((first, (last + k - first) % k))
}

/// The crossing of ray e with the segment q→p, when there is one past REST.
#[inline]
fn crossing_past_rest(e: P2, q: P2, p: P2) -> Option<f64> {
    crossing(e, q, p).filter(|&d| d > REST)
}

/// How far past REST a segment must pass for every ray well inside its span to cross it past
/// REST (the rounding of a crossing is some 1e-16).
const CLEAR: f64 = 1e-6;

/// Whether the segment q→p passes within REST + CLEAR of neutral.
fn near_neutral(q: P2, p: P2) -> bool {
    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
    let (length2, toward) = (dx * dx + dy * dy, -(q[0] * dx + q[1] * dy));
    let clear2 = (REST + CLEAR) * (REST + CLEAR);
    if (0.0..=length2).contains(&toward) {
        // The foot of the perpendicular from neutral is on the segment.
        let turn = cross(q, p);
        turn * turn <= clear2 * length2
    } else {
        (q[0] * q[0] + q[1] * q[1]).min(p[0] * p[0] + p[1] * p[1]) <= clear2
    }
}

/// Calls `go` on 1, 2, ... and on steps, steps - 1, ... (each number once), each way until it
/// returns false. Along a segment's span the crossing distance falls from each end to the foot
/// of the perpendicular from neutral and rises again, so the rays between the two stops are
/// crossed nearer than both stops, or not at all.
fn walk_in(steps: usize, mut go: impl FnMut(usize) -> bool) {
    let mut lo = 1;
    while lo <= steps {
        let on = go(lo);
        lo += 1;
        if !on {
            break;
        }
    }
    let mut hi = steps;
    while hi >= lo && go(hi) {
        hi -= 1;
    }
}

/// Every ray's observation count, as `all_observations` would store them, in O(1) a segment:
/// a ray strictly inside a segment's span (a whole ray spacing from either end, the span under
/// a half-turn) is crossed, and past REST when the segment passes clear of it, so those are
/// counted as a run; the two end rays take the exact test. Of a segment near neutral only the
/// rays near its ends are crossed past REST: they are walked in to, each tested.
fn counted(track: impl Iterator<Item = Visit>, rays: &Rays) -> Vec<usize> {
    let k = rays.count();
    let mut counts = vec![0usize; k];
    // The runs as +1 at their first ray and -1 past their last, on ray numbers unwrapped to
    // [0, 2K): a span starts at most at ray K (an angle that rounds to 2π).
    let mut runs = vec![0isize; 2 * k + 1];
    each_step(track, rays, |s| {
        counts[s.near] += 1;
        let Some((q, fq)) = s.from else {
            return true;
        };
        let Some((first, steps)) = span(q, fq, s.p, s.f, k) else {
            return true;
        };
        let mut exact = |j: usize| {
            let j = rays.wrap(j);
            counts[j] += usize::from(crossing_past_rest(rays.dirs[j], q, s.p).is_some());
        };
        if steps <= 2 || 2 * steps > k {
            // Past a half-turn the span is the long way round: q and p are in line with
            // neutral to within rounding, and the sign of their turn is rounding's.
            (first + 1..=first + steps).for_each(exact);
        } else if near_neutral(q, s.p) {
            // Inward from each end while the crossings are past REST: those between the stops
            // are nearer, inside REST - CLEAR.
            walk_in(steps, |i| {
                let j = rays.wrap(first + i);
                match crossing(rays.dirs[j], q, s.p) {
                    Some(d) => {
                        counts[j] += usize::from(d > REST);
                        d > REST - CLEAR
                    }
                    None => true,
                }
            });
        } else {
            exact(first + 1);
            exact(first + steps);
            runs[first + 2] += 1;
            runs[first + steps] -= 1;
        }
        true
    });
    let mut run = 0;
    for (j, step) in runs[..2 * k].iter().enumerate() {
        run += step;
        counts[rays.wrap(j)] += run as usize;
    }
    counts
}

/// The largest values offered to one ray: at least its `keep` largest, in at most 2·keep.
struct Largest {
    keep: usize,
    values: Vec<f64>,
    /// The keep-th largest offered so far (0 before there were keep): a value no larger
    /// cannot be among the keep largest.
    floor: f64,
}

impl Largest {
    /// Takes v if it may be among the keep largest; true when that raised the floor.
    #[inline]
    fn offer(&mut self, v: f64) -> bool {
        if self.keep == 0 || v <= self.floor {
            return false;
        }
        self.values.push(v);
        if self.values.len() < 2 * self.keep {
            return false;
        }
        let cut = self.values.len() - self.keep;
        self.values.select_nth_unstable_by(cut, f64::total_cmp);
        self.values.drain(..cut);
        self.floor = self.values[0]; // the selected one: the keep-th largest
        true
    }
}

/// Relative margin under the lowest floor below which a crossing ends a walk into a span:
/// far above the rounding of a crossing.
const BELOW: f64 = 1e-9;

/// Each ray's `keep` largest observations (with some smaller ones), from every sample and
/// every crossing that can be among them: each span is walked in from both ends (`walk_in`)
/// until a crossing is below every ray's floor, or inside REST, and the rays between the two
/// stops would turn their crossings away.
fn largest(track: impl Iterator<Item = Visit>, rays: &Rays, keep: Vec<usize>) -> Vec<Vec<f64>> {
    let k = rays.count();
    let mut tops: Vec<Largest> = keep
        .into_iter()
        .map(|keep| Largest {
            keep,
            values: Vec::with_capacity(2 * keep),
            floor: 0.0,
        })
        .collect();
    let lowest = |tops: &[Largest]| {
        let floor = tops.iter().filter(|t| t.keep > 0).map(|t| t.floor);
        (floor.fold(f64::INFINITY, f64::min) * (1.0 - BELOW)).max(REST - CLEAR)
    };
    let mut stop = lowest(&tops);
    each_step(track, rays, |s| {
        let mut raised = tops[s.near].offer(s.r);
        if let Some((q, fq)) = s.from {
            if let Some((first, steps)) = span(q, fq, s.p, s.f, k) {
                // Ray first + i's crossing is offered; true while it is not below `stop`.
                walk_in(steps, |i| {
                    let j = rays.wrap(first + i);
                    match crossing(rays.dirs[j], q, s.p) {
                        Some(d) => {
                            if d > REST {
                                raised |= tops[j].offer(d);
                            }
                            d >= stop
                        }
                        None => true,
                    }
                });
            }
        }
        if raised {
            stop = lowest(&tops);
        }
        true
    });
    tops.into_iter().map(|t| t.values).collect()
}

/// A trim below this is found with a running list of the largest values; a larger one (a ray
/// of thousands of observations) by selection.
const FEW: usize = 16;

/// The (trim + 1)-th largest of `values` (more than trim positive distances).
fn trimmed_max(values: Vec<f64>, trim: usize) -> f64 {
    if trim < FEW {
        largest_few(&values, trim)
    } else {
        selected(values, trim)
    }
}

/// The (trim + 1)-th largest of `values`, trim < FEW, in one pass: most values are below the
/// smallest of the largest trim + 1 so far and cost one comparison.
fn largest_few(values: &[f64], trim: usize) -> f64 {
    let mut top = [0.0; FEW]; // the largest trim + 1 so far, falling (values are positive)
    let last = trim;
    for &v in values {
        if v > top[last] {
            let mut i = last;
            while i > 0 && v > top[i - 1] {
                top[i] = top[i - 1];
                i -= 1;
            }
            top[i] = v;
        }
    }
    top[last]
}

/// The (trim + 1)-th largest of `values`, selected from a few of them: trim + 1 disjoint
/// blocks each hold a value at least as large as the smallest of their maxima, so the answer
/// is at least that, and only values that large are selected from.
fn selected(mut values: Vec<f64>, trim: usize) -> f64 {
    let size = values.len() / (trim + 1);
    let floor = values
        .chunks(size)
        .take(trim + 1)
        .map(|block| block.iter().copied().fold(0.0, f64::max))
        .fold(f64::INFINITY, f64::min);
    values.retain(|&v| v >= floor);
    let top = values.len() - 1 - trim;
    *values.select_nth_unstable_by(top, f64::total_cmp).1
}

/// The radius along ray k from the segment between supported rays a and b (a before k before b,
/// counter-clockwise, less than a half-turn apart): the polygon's own piecewise-linear boundary.
fn bridge(rays: usize, radii: &[f64], a: usize, k: usize, b: usize) -> f64 {
    let step = TAU / rays as f64;
    let gap = |from: usize, to: usize| ((to + rays - from) % rays) as f64 * step;
    let (ab, ak, kb) = (gap(a, b), gap(a, k), gap(k, b));
    let (ra, rb) = (radii[a], radii[b]);
    let den = ra * ak.sin() + rb * kb.sin();
    if ab >= std::f64::consts::PI || den <= 0.0 {
        0.0
    } else {
        ra * rb * ab.sin() / den
    }
}

/// The star polygon of one bin: K counter-clockwise vertices, vertex k at angle 2πk/K.
pub fn star_polygon(track: impl ExactSizeIterator<Item = Visit> + Clone) -> Vec<P2> {
    let len = track.len();
    star_polygon_within(track, CROSSINGS_PER_VISIT * len + 1024)
}

/// `star_polygon`, storing at most `budget` crossings one by one.
fn star_polygon_within(
    track: impl ExactSizeIterator<Item = Visit> + Clone,
    budget: usize,
) -> Vec<P2> {
    let len = track.len();
    let grid = Rays::new(ray_count(len));
    let rays = grid.count();
    let Observations { counts, values } = observations(track, len, &grid, budget);
    let mut radii = vec![0.0; rays];
    let mut supported = vec![false; rays];
    let least = least(counts.iter().sum(), rays);
    for (k, (n, o)) in counts.into_iter().zip(values).enumerate() {
        if n < least {
            continue;
        }
        radii[k] = trimmed_max(o, trim(n));
        supported[k] = true;
    }
    let own: Vec<usize> = (0..rays).filter(|&k| supported[k]).collect();
    if own.is_empty() {
        return Vec::new();
    }
    let filled: Vec<f64> = (0..rays)
        .map(|k| {
            if supported[k] {
                return radii[k];
            }
            // The nearest supported rays before and after k.
            let i = own.partition_point(|&j| j < k);
            let after = own[i % own.len()];
            let before = own[(i + own.len() - 1) % own.len()];
            bridge(rays, &radii, before, k, after)
        })
        .collect();
    (0..rays)
        .map(|k| {
            let r = 0.25 * filled[(k + rays - 1) % rays]
                + 0.5 * filled[k]
                + 0.25 * filled[(k + 1) % rays];
            let e = grid.dirs[k];
            [r * e[0], r * e[1]]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::polygon_area;

    /// A slow sweep around a circle of radius r with a bay: between 120° and 150° the reach dips
    /// to `bay`.
    /// A track of every point, each joined to the one before.
    fn track(points: &[P2]) -> impl ExactSizeIterator<Item = Visit> + Clone + '_ {
        points.iter().map(|&p| Visit {
            p,
            polar: polar(p),
            joined: true,
        })
    }

    fn bay_sweep(n: usize, r: f64, bay: f64) -> Vec<P2> {
        let mut t = Vec::new();
        for i in 0..n {
            let a = TAU * 3.0 * i as f64 / n as f64;
            let deg = a.to_degrees().rem_euclid(360.0);
            let rad = if (120.0..150.0).contains(&deg) {
                bay
            } else {
                r
            };
            t.push([rad * a.cos(), rad * a.sin()]);
        }
        t
    }

    fn radius_at(poly: &[P2], deg: f64) -> f64 {
        let e = [deg.to_radians().cos(), deg.to_radians().sin()];
        let n = poly.len();
        (0..n)
            .filter_map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let (sa, sb) = (cross(e, a), cross(e, b));
                (sa <= 0.0 && sb >= 0.0 && sb - sa > 0.0).then(|| {
                    let w = sb / (sb - sa);
                    let x = [w * a[0] + (1.0 - w) * b[0], w * a[1] + (1.0 - w) * b[1]];
                    x[0] * e[0] + x[1] * e[1]
                })
            })
            .find(|&d| d > 0.0)
            .unwrap_or(0.0)
    }

    #[test]
    fn nearest_rounds_like_f64_round() {
        for f in [
            0.0,
            0.49999999999999994,
            0.5,
            1.5,
            2.4999999999999996,
            359.5,
            359.99999999999994,
            360.0,
        ] {
            assert_eq!(nearest(f), f.round() as usize, "{f}");
        }
    }

    #[test]
    fn round_whole_splits_h_into_a_nearest_whole_number_and_the_exact_rest() {
        let mut next = crate::test_rng::uniform(0x0dd_ba11);
        let mut hs: Vec<f64> = (0..10_000)
            .map(|_| 2.0 * MAX_RAYS as f64 * next())
            .collect();
        for k in 0..=2 * MAX_RAYS {
            for x in [k as f64, k as f64 + 0.5] {
                hs.extend(around(x, 2).filter(|h| *h >= 0.0));
            }
        }
        hs.extend([
            f64::from_bits(1),
            f64::MIN_POSITIVE,
            1e-300,
            0.49999999999999994,
        ]);
        for h in hs {
            let (round, off) = round_whole(h);
            assert_eq!(round as f64 + off, h, "{h}");
            assert!(off.abs() <= 0.5, "{h}");
            assert_eq!((round - usize::from(off < 0.0)) as f64, h.floor(), "{h}");
        }
    }

    /// The exact rule's nearest ray and floor, from atan2.
    fn exact_position(p: P2, rays: usize) -> (usize, usize) {
        let f = exact_angle(p) * (rays as f64 / TAU);
        (nearest(f) % rays, f as usize)
    }

    /// The neighbours of x within `ulps` units in the last place.
    fn around(x: f64, ulps: i64) -> impl Iterator<Item = f64> {
        (-ulps..=ulps).map(move |d| {
            if x == 0.0 {
                d as f64 * f64::from_bits(1)
            } else {
                f64::from_bits((x.to_bits() as i64 + d) as u64)
            }
        })
    }

    #[test]
    fn fast_angle_is_within_its_bound() {
        let mut worst: f64 = 0.0;
        let n = 200_000;
        for i in 0..n {
            for r in [0.06, 0.5, 1.0] {
                let t = TAU * i as f64 / n as f64 + 1e-7 * (i % 7) as f64;
                let p = [r * t.cos(), r * t.sin()];
                let d = (fast_angle(p) - exact_angle(p)).abs();
                worst = worst.max(d.min(TAU - d)); // either side of the wrap at 0
            }
        }
        assert!(worst < ANGLE_ERROR / 4.0, "{worst}");
    }

    #[test]
    fn positions_at_and_next_to_ray_and_half_way_boundaries_follow_the_exact_rule() {
        // Every ray and every half-way line between rays, for K from the smallest to the
        // largest, with points exactly on them (as near as f64 gets) and a few ulps either
        // side in x and in y, and the axes' signed zeros.
        let mut checked = 0;
        for rays in [MIN_RAYS, 88, 96, 216, MAX_RAYS] {
            let grid = Rays::new(rays);
            for half in 0..2 * rays {
                let t = TAU * half as f64 / (2 * rays) as f64;
                for r in [0.06, 0.7, 1.0] {
                    let (x, y) = (r * t.cos(), r * t.sin());
                    for x in around(x, 3) {
                        for y in around(y, 3) {
                            let p = [x, y];
                            let (_, a) = polar(p);
                            assert_eq!(
                                grid.position(p, a),
                                exact_position(p, rays),
                                "K = {rays}, boundary {half}/2, p = {p:?}"
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        for p in [
            [0.5, 0.0],
            [0.5, -0.0],
            [-0.5, 0.0],
            [-0.5, -0.0],
            [0.0, 0.5],
            [-0.0, -0.5],
        ] {
            let (_, a) = polar(p);
            assert_eq!(Rays::new(32).position(p, a), exact_position(p, 32));
        }
        assert!(checked > 100_000);
    }

    #[test]
    fn positions_of_scattered_points_follow_the_exact_rule() {
        // A golden-angle spiral: positions everywhere between the boundaries too.
        let grids = [MIN_RAYS, 216, MAX_RAYS].map(Rays::new);
        for i in 0..100_000 {
            let t = i as f64 * 2.399_963_229_728_653;
            let r = 0.06 + 0.94 * (i as f64 / 100_000.0);
            let p = [r * t.cos(), r * t.sin()];
            let (_, a) = polar(p);
            for grid in &grids {
                assert_eq!(grid.position(p, a), exact_position(p, grid.count()));
            }
        }
    }

    #[test]
    fn trimmed_max_is_the_value_a_full_selection_finds() {
        let mut uniform = crate::test_rng::uniform(0x9e37_79b9_7f4a_7c15);
        let mut next = || 0.05 + uniform();
        for n in [7, 8, 50, 401, 5000] {
            let random: Vec<f64> = (0..n).map(|_| next()).collect();
            let mut rising = random.clone();
            rising.sort_by(f64::total_cmp);
            let falling: Vec<f64> = rising.iter().rev().copied().collect();
            let few: Vec<f64> = random.iter().map(|v| (v * 4.0).round() / 4.0).collect();
            let extreme: Vec<f64> = random
                .iter()
                .map(|v| if *v < 0.5 { 1e-300 } else { 1e300 })
                .collect();
            for values in [random, rising, falling, few, extreme, vec![0.5; n]] {
                for trim in [3, n / 100, FEW - 1, FEW, n / 3, n - 1] {
                    let trim = trim.clamp(TRIM.min(n - 1), n - 1);
                    let mut all = values.clone();
                    let want = *all.select_nth_unstable_by(n - 1 - trim, f64::total_cmp).1;
                    assert_eq!(trimmed_max(values.clone(), trim), want, "n {n} trim {trim}");
                }
            }
        }
    }

    /// Tracks that cross many rays a segment: jumps over the square and across neutral
    /// (some exactly through it), points on the rays and at an angle that rounds to 2π, a
    /// slow sweep with bursts of jumps, and gaps that unjoin the track.
    fn jumpy_tracks() -> Vec<Vec<Visit>> {
        let mut uniform = crate::test_rng::uniform(0x51ed_270b_2702_53f1);
        let mut jumps = |n: usize, half: f64| -> Vec<P2> {
            (0..n)
                .map(|_| {
                    [
                        half * (2.0 * uniform() - 1.0),
                        half * (2.0 * uniform() - 1.0),
                    ]
                })
                .collect()
        };
        let square = jumps(20_000, 0.6);
        // Jumps over a disk: every ray's largest crossings are alike, so the lowest floor is
        // close to every ray's own.
        let disk: Vec<P2> = jumps(40_000, 0.7)
            .into_iter()
            .filter(|p| p[0] * p[0] + p[1] * p[1] <= 0.49)
            .collect();
        let wide = jumps(6_000, 1.0);
        let mut through: Vec<P2> = Vec::new();
        for (i, &p) in jumps(3_000, 0.9).iter().enumerate() {
            through.push(p);
            if i % 3 == 0 {
                through.push([-p[0], -p[1]]); // the segment runs through neutral
            }
        }
        // On the rays of its own count (8,000 visits).
        let mut on_rays: Vec<P2> = Vec::new();
        let rays = ray_count(8_000);
        for i in 0..4_000 {
            let e = ray(i % rays, rays);
            let r = 0.3 + 0.6 * ((i * 7919) % 1000) as f64 / 1000.0;
            on_rays.push([r * e[0], r * e[1]]);
            on_rays.push([0.5, -1e-320]); // fast_angle rounds this to 2π
        }
        // Runs of points along one ray's direction: a segment between two of them is in line
        // with neutral to within rounding, its ends on either side of the ray by the floors,
        // and the sign of its turn is rounding's.
        let rays = ray_count(20_000);
        let radial: Vec<P2> = (0..20_000)
            .map(|i| {
                let e = ray((i / 5) % rays, rays);
                let r = 0.1 + 0.2 * (i % 5) as f64;
                [r * e[0], r * e[1]]
            })
            .collect();
        let mut swept = bay_sweep(12_000, 0.7, 0.4);
        let burst = jumps(3_000, 0.8);
        for (b, chunk) in burst.chunks(300).enumerate() {
            let at = 1_000 * (b + 1);
            swept.splice(at..at, chunk.iter().copied());
        }
        let joined = |points: &[P2], gap: usize| -> Vec<Visit> {
            points
                .iter()
                .enumerate()
                .map(|(i, &p)| Visit {
                    p,
                    polar: polar(p),
                    joined: gap == 0 || i % gap != 0,
                })
                .collect()
        };
        vec![
            joined(&square, 0),
            joined(&square, 7),
            joined(&disk, 0),
            joined(&wide, 0),
            joined(&through, 0),
            joined(&on_rays, 0),
            joined(&radial, 0),
            joined(&swept, 0),
            joined(&swept, 50),
        ]
    }

    #[test]
    fn counting_and_keeping_the_largest_find_what_storing_every_observation_finds() {
        for (t, visits) in jumpy_tracks().iter().enumerate() {
            let rays = Rays::new(ray_count(visits.len()));
            let every = all_observations(visits.iter().copied(), visits.len(), &rays, usize::MAX)
                .expect("no budget");
            let counts: Vec<usize> = every.iter().map(Vec::len).collect();
            assert_eq!(counted(visits.iter().copied(), &rays), counts, "track {t}");
            let bounded = observations(visits.iter().copied(), visits.len(), &rays, 0);
            assert_eq!(bounded.counts, counts, "track {t}");
            let least = least(counts.iter().sum(), rays.count());
            let mut supported = 0;
            for (k, (all, kept)) in every.into_iter().zip(bounded.values).enumerate() {
                if counts[k] < least {
                    assert!(kept.is_empty(), "track {t} ray {k}");
                    continue;
                }
                supported += 1;
                let trim = trim(counts[k]);
                assert!(
                    kept.len() <= 2 * (trim + 1),
                    "track {t} ray {k}: {}",
                    kept.len()
                );
                assert_eq!(
                    trimmed_max(kept, trim).to_bits(),
                    trimmed_max(all, trim).to_bits(),
                    "track {t} ray {k}"
                );
            }
            assert!(
                supported >= rays.count() / 8,
                "track {t}: {supported} supported rays"
            );
            // And so the same polygon, bit for bit.
            assert_eq!(
                star_polygon_within(visits.iter().copied(), 0),
                star_polygon_within(visits.iter().copied(), usize::MAX),
                "track {t}"
            );
        }
    }

    #[test]
    fn a_track_of_long_jumps_keeps_a_small_share_of_its_observations() {
        // 20,000 jumps over the square cross about a quarter of the 136 rays each: storing
        // every crossing took some 700,000 values, where the radii need the largest 1%.
        let visits = &jumpy_tracks()[0];
        let len = visits.len();
        let rays = Rays::new(ray_count(len));
        let budget = CROSSINGS_PER_VISIT * len + 1024;
        let obs = observations(visits.iter().copied(), len, &rays, budget);
        let total: usize = obs.counts.iter().sum();
        let stored: usize = obs.values.iter().map(Vec::len).sum();
        assert!(total > 20 * len, "{total}");
        assert!(stored <= total / 40, "{stored} of {total}");
    }

    #[test]
    fn ray_count_follows_the_data_within_its_limits() {
        assert_eq!(ray_count(0), MIN_RAYS);
        assert_eq!(ray_count(100), MIN_RAYS);
        assert_eq!(ray_count(10_000), 96);
        assert_eq!(ray_count(10_000_000), MAX_RAYS);
        assert_eq!(ray_count(10_000) % 8, 0);
    }

    #[test]
    fn a_bay_stays_a_bay() {
        let poly = star_polygon(track(&bay_sweep(6000, 0.8, 0.4)));
        assert!(radius_at(&poly, 135.0) < 0.5, "{}", radius_at(&poly, 135.0));
        for deg in [0.0, 45.0, 90.0, 200.0, 300.0] {
            assert!((radius_at(&poly, deg) - 0.8).abs() < 0.03, "{deg}");
        }
    }

    #[test]
    fn a_single_stray_sample_does_not_set_a_radius() {
        let mut t = bay_sweep(6000, 0.5, 0.5);
        let calm = star_polygon(track(&t));
        t.push([0.95, 0.0]); // one spasm sample out along +x, and back
        t.push([0.5, 0.0]);
        let poly = star_polygon(track(&t));
        assert_eq!(poly.len(), calm.len());
        assert!((radius_at(&poly, 0.0) - radius_at(&calm, 0.0)).abs() < 1e-3);
    }

    #[test]
    fn segments_fill_rays_that_no_sample_lands_near() {
        // Eight samples on a circle, far apart: only the crossings of the segments reach the
        // rays between them, so the polygon still spans the circle's inscribed octagon.
        let mut t = Vec::new();
        for lap in 0..8 {
            for i in 0..8 {
                let a = TAU * (i as f64 + 0.5) / 8.0 + lap as f64 * 1e-3;
                t.push([0.6 * a.cos(), 0.6 * a.sin()]);
            }
        }
        let poly = star_polygon(track(&t));
        let octagon = 0.6 * (TAU / 16.0).cos();
        for deg in [0.0, 90.0, 180.0, 270.0] {
            assert!((radius_at(&poly, deg) - octagon).abs() < 0.02, "{deg}");
        }
    }

    #[test]
    fn no_usable_data_gives_no_polygon_and_one_sided_data_leaves_the_origin_on_the_boundary() {
        assert!(star_polygon(track(&[])).is_empty());
        let mut t = Vec::new();
        for i in 0..400 {
            let a = 0.3 * (i as f64 / 40.0).sin(); // only to the right
            t.push([0.5 * a.cos(), 0.5 * a.sin()]);
        }
        let poly = star_polygon(track(&t));
        assert!(polygon_area(&poly) > 0.0);
        assert_eq!(radius_at(&poly, 180.0), 0.0);
    }
}
