//! The star-shaped reach model: a radius at each of K evenly spaced ray angles, joined by
//! straight segments (piecewise-linear in x–y), so the boundary meets every ray from the origin
//! exactly once and a bay in the person's reach stays a bay.
//!
//! Each ray's radius comes from observations of how far the data reaches along it: every sample
//! counts for its nearest ray, and every segment between consecutive samples counts for each ray
//! it crosses (at the crossing), which keeps sparse, fast sweeps from leaving gaps. The radius is
//! a trimmed maximum (a high quantile), so a stray sample or two cannot set it; rays with too few
//! observations (fewer than the mean per ray: directions the person did not work in) are bridged
//! from their supported neighbours, as a hull would; one light circular smoothing pass follows. See docs/definitions.md for the exact rule.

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

/// Every ray's observations: the distance of each sample past REST for its nearest ray, and
/// the crossings of each joined segment.
fn observations(track: impl Iterator<Item = Visit>, len: usize, rays: &Rays) -> Vec<Vec<f64>> {
    let k = rays.count();
    // Each ray sees about its share of the samples, and as many crossings again.
    let share = 2 * len / k + 4;
    let mut obs: Vec<Vec<f64>> = (0..k).map(|_| Vec::with_capacity(share)).collect();
    // The previous sample, when it is past the rest radius: point, ⌊position in rays⌋.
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
        obs[near].push(r);
        match prev {
            Some((q, fq)) if joined && fq != f => crossings(q, fq, p, f, rays, &mut obs),
            _ => {}
        }
        prev = Some((p, f));
    }
    obs
}

/// The crossings of the segment q→p (⌊positions⌋ fq ≠ f) with the rays strictly between its
/// ends, walked the short way round; the exact crossing test decides (the positions only
/// choose which rays to test).
fn crossings(q: P2, fq: usize, p: P2, f: usize, rays: &Rays, obs: &mut [Vec<f64>]) {
    let k = rays.count();
    let turn = cross(q, p);
    if turn == 0.0 {
        return;
    }
    let (first, last) = if turn > 0.0 { (fq, f) } else { (f, fq) };
    let steps = (last + k - first) % k;
    for s in 1..=steps.min(k - 1) {
        let j = (first + s) % k;
        match crossing(rays.dirs[j], q, p) {
            Some(d) if d > REST => obs[j].push(d),
            _ => {}
        }
    }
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
pub fn star_polygon(track: impl ExactSizeIterator<Item = Visit>) -> Vec<P2> {
    let len = track.len();
    let grid = Rays::new(ray_count(len));
    let rays = grid.count();
    let obs = observations(track, len, &grid);
    let mut radii = vec![0.0; rays];
    let mut supported = vec![false; rays];
    let total: usize = obs.iter().map(Vec::len).sum();
    let least = MIN_OBSERVATIONS.max(total.div_ceil(rays));
    for (k, o) in obs.into_iter().enumerate() {
        let n = o.len();
        if n < least {
            continue;
        }
        radii[k] = trimmed_max(o, TRIM.max((TAIL * n as f64) as usize));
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
    fn track(points: &[P2]) -> impl ExactSizeIterator<Item = Visit> + '_ {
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
