//! Radial distances: how far a ray from neutral travels before it leaves the reach hull (R_H)
//! or the control space (R_U).

use crate::hull::P2;

/// The shape of the x–y control space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gate {
    Square,
    Circle,
}

impl Gate {
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "square" => Ok(Gate::Square),
            "circle" => Ok(Gate::Circle),
            _ => Err(format!(
                "gate must be \"square\" or \"circle\", got {name:?}"
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Gate::Square => "square",
            Gate::Circle => "circle",
        }
    }

    /// R_U(d): distance from neutral to the gate boundary along the unit direction d.
    #[inline]
    pub fn radius(self, d: P2) -> f64 {
        match self {
            Gate::Square => 1.0 / d[0].abs().max(d[1].abs()),
            Gate::Circle => 1.0,
        }
    }

    pub fn area(self) -> f64 {
        match self {
            Gate::Square => 4.0,
            Gate::Circle => std::f64::consts::PI,
        }
    }
}

/// A polygon that contains the origin, stored as half-planes n·x ≤ c (n unit, c ≥ 0).
///
/// Convex polygons: the ray from the origin along d leaves the polygon at the first half-plane
/// boundary it crosses, so R_H(d) = min over edges facing d (n·d > 0) of c / (n·d): exact, no
/// marching. An angular index keeps that to a few edges per query: each bucket of directions
/// lists the edges whose angular span (seen from the origin) overlaps it. The edge a ray really
/// leaves through is always listed, so the minimum over the listed edges is the minimum over all.
///
/// Star-shaped polygons (every ray from the origin meets the boundary once, vertices in angular
/// order; the star reach model): the ray leaves through the one edge whose angular span holds d,
/// so among the listed edges only those whose span holds d count. Directions no edge clear of
/// the origin spans (the polygon touches the origin there) have distance 0.
#[derive(Clone, Debug)]
pub struct Reach {
    /// Outward normals of edges through the origin: they bound the directions the polygon does
    /// not reach at all.
    through_origin: Vec<P2>,
    /// Bucket b lists its edges as `listed[starts[b]..starts[b + 1]]`: each edge clear of the
    /// origin as n / c, so the ray leaves through the listed edge where (n / c)·d is largest, at
    /// distance 1 / that (one division a query, not one an edge). The edges are copied into
    /// every bucket they list in, so a query reads one short contiguous run.
    starts: Vec<u32>,
    listed: Vec<P2>,
    /// For a polygon that is not convex, instead of `listed`: each entry with the angular span
    /// of its edge (one record, so a query reads one run).
    star_listed: Option<Vec<(P2, Arc)>>,
    /// buckets / 4: a pseudo-angle times this is its bucket.
    per_pseudo: f64,
    /// For a polygon whose buckets list at most MAX_PADDED edges (and, if convex, none through
    /// the origin): the longest bucket's length, and every bucket's run repeated out to that
    /// many entries in `padded` (a repeated edge leaves the largest dot unchanged), so that a
    /// query reads a fixed number of entries and a run of queries has no branch of its own.
    /// 0 otherwise, and queries read the listed runs.
    width: usize,
    padded: Vec<P2>,
    /// The same of a star polygon's entries, each with the span of its edge.
    star_padded: Vec<(P2, Arc)>,
}

/// Buckets an index has at least and at most.
const MIN_BUCKETS: usize = 128;
const MAX_BUCKETS: usize = 1 << 17;

/// Most entries a padded bucket holds: past this (many tiny edges in one bucket) padding every
/// bucket would cost more than it saves.
const MAX_PADDED: usize = 8;

/// Slack, in pseudo-angle, on the span an edge is listed over: far beyond the rounding of the
/// pseudo-angles of a vertex and of a direction towards it. A query's bucket is monotone in its
/// pseudo-angle, so a direction within the slack of an edge's span lands in a bucket that lists
/// the edge.
const LIST_SLACK: f64 = 1e-9;

/// The buckets an edge with pseudo-angle span (pa, pb) is listed in: those its span, widened by
/// LIST_SLACK, overlaps, as a run first..=last offset by `buckets` (so that it stays positive)
/// and taken modulo `buckets` (`wrap_bucket`).
fn bucket_run((pa, pb): (f64, f64), buckets: usize) -> std::ops::RangeInclusive<usize> {
    let per_pseudo = buckets as f64 / 4.0;
    // p in (-1, 9): floor(p · per_pseudo) + buckets is in [0, 3·buckets).
    let at = |p: f64| ((p * per_pseudo).floor() + buckets as f64) as usize;
    let first = at(pa - LIST_SLACK);
    // A span that wraps past angle 0 ends a turn later.
    let end = if pb < pa { pb + 4.0 } else { pb };
    first..=at(end + LIST_SLACK).min(first + buckets - 1)
}

/// k modulo `buckets` for k in a run (below 3·buckets), without a division.
#[inline]
fn wrap_bucket(k: usize, buckets: usize) -> usize {
    if k >= 2 * buckets {
        k - 2 * buckets
    } else if k >= buckets {
        k - buckets
    } else {
        k
    }
}

/// Where each bucket's run starts in the listing (and, last, the total): a counting pass, so
/// no list per bucket (a hull can have 10⁵ vertices).
fn bucket_starts(spans: &[(f64, f64)], buckets: usize) -> Vec<u32> {
    let mut starts = vec![0u32; buckets + 1];
    for k in spans.iter().flat_map(|&span| bucket_run(span, buckets)) {
        starts[wrap_bucket(k, buckets) + 1] += 1;
    }
    for b in 0..buckets {
        starts[b + 1] += starts[b];
    }
    starts
}

/// The most edges any bucket lists.
fn longest(starts: &[u32]) -> usize {
    starts
        .windows(2)
        .map(|w| (w[1] - w[0]) as usize)
        .max()
        .unwrap_or(0)
}

/// Every bucket's run out to `width` entries, its last entry repeated (an empty bucket's as
/// `empty`, an entry whose dot is 0, which gives distance 0 as an empty run does).
fn pad_buckets<T: Copy>(starts: &[u32], listed: &[T], width: usize, empty: T) -> Vec<T> {
    if width == 0 {
        return Vec::new();
    }
    let mut padded = Vec::with_capacity((starts.len() - 1) * width);
    for w in starts.windows(2) {
        let run = &listed[w[0] as usize..w[1] as usize];
        let fill = run.last().copied().unwrap_or(empty);
        padded.extend_from_slice(run);
        padded.extend(std::iter::repeat_n(fill, width - run.len()));
    }
    padded
}

/// Slack (in pseudo-angle) on an edge's span, so a direction exactly at a vertex belongs to both
/// of its edges despite rounding.
const SPAN_SLACK: f64 = 1e-12;

/// A difference of two pseudo-angles in [0, 4), brought into [0, 4) by one wrap (no fmod).
#[inline]
fn wrap(v: f64) -> f64 {
    if v < 0.0 {
        v + 4.0
    } else {
        v
    }
}

/// The counter-clockwise arc of pseudo-angles from `from` to `to`, with SPAN_SLACK at both
/// ends; its width is worked out once, when the polygon is indexed.
#[derive(Clone, Copy, Debug)]
struct Arc {
    from: f64,
    /// The width plus SPAN_SLACK.
    width: f64,
}

impl Arc {
    fn new(from: f64, to: f64) -> Self {
        Arc {
            from,
            width: wrap(to - from) + SPAN_SLACK,
        }
    }

    /// Whether pseudo-angle p lies on the arc.
    #[inline]
    fn holds(&self, p: f64) -> bool {
        let w = wrap(p - self.from);
        w <= self.width || w >= 4.0 - SPAN_SLACK
    }
}

/// Whether counter-clockwise vertices make a convex polygon (collinear runs allowed).
fn is_convex(poly: &[P2]) -> bool {
    let n = poly.len();
    (0..n).all(|i| {
        let (a, b, c) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) >= -1e-12
    })
}

/// Edges with an offset at most this are taken to pass through the origin.
const ON_ORIGIN: f64 = 1e-12;

/// A cheap angle: strictly increasing counter-clockwise over [0, 4), 0 along +x.
#[inline]
pub fn pseudo_angle(d: P2) -> f64 {
    let p = d[1] / (d[0].abs() + d[1].abs());
    if d[0] < 0.0 {
        2.0 - p
    } else if d[1] < 0.0 {
        4.0 + p
    } else {
        p
    }
}

impl Reach {
    /// From counter-clockwise vertices of a polygon that encloses the origin (it may lie on the
    /// boundary): a convex hull, or a polygon star-shaped around the origin.
    pub fn from_hull(hull: &[P2]) -> Self {
        let n = hull.len();
        let mut scaled = Vec::with_capacity(n);
        let mut spans = Vec::with_capacity(n);
        let mut through_origin = Vec::new();
        for i in 0..n {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = e[0].hypot(e[1]);
            if len == 0.0 {
                continue;
            }
            // Counter-clockwise: the interior is on the left, so the outward normal points right.
            let nrm = [e[1] / len, -e[0] / len];
            let c = nrm[0] * a[0] + nrm[1] * a[1];
            // Rounding can put the origin a hair outside an edge through it; it is on the edge.
            if c <= ON_ORIGIN {
                through_origin.push(nrm);
            } else {
                scaled.push([nrm[0] / c, nrm[1] / c]);
                spans.push((pseudo_angle(a), pseudo_angle(b)));
            }
        }
        // About four buckets an edge: a bucket then lists one or two edges besides the slack.
        // A star polygon's query tests each listed edge's span too, so it gets sixteen, and a
        // bucket lists little more than the one edge the ray leaves through.
        let star = !is_convex(hull);
        let mut buckets = (if star { 16 * n } else { 4 * n }).clamp(MIN_BUCKETS, MAX_BUCKETS);
        let mut starts = bucket_starts(&spans, buckets);
        // A convex polygon's buckets are made finer, up to 16 an edge, until none lists more
        // than two edges: the padded width is the longest run (see `padded`).
        let convex_clear = !star && through_origin.is_empty();
        let finest = (16 * n).clamp(MIN_BUCKETS, MAX_BUCKETS);
        while convex_clear && longest(&starts) > 2 && 2 * buckets <= finest {
            buckets *= 2;
            starts = bucket_starts(&spans, buckets);
        }
        let total = starts[buckets] as usize;
        let (mut listed, mut star_listed) = if star {
            (Vec::new(), vec![([0.0; 2], Arc::new(0.0, 0.0)); total])
        } else {
            (vec![[0.0; 2]; total], Vec::new())
        };
        let mut next: Vec<u32> = starts[..buckets].to_vec();
        for (e, span) in spans.iter().enumerate() {
            for k in bucket_run(*span, buckets) {
                let b = wrap_bucket(k, buckets);
                let at = next[b] as usize;
                next[b] += 1;
                if star {
                    star_listed[at] = (scaled[e], Arc::new(span.0, span.1));
                } else {
                    listed[at] = scaled[e];
                }
            }
        }
        // A star polygon has no edges through the origin that bound it (see below).
        let width = if (convex_clear || star) && longest(&starts) <= MAX_PADDED {
            longest(&starts)
        } else {
            0
        };
        // One of the two listings is empty: a polygon is convex or star-shaped.
        let padded = pad_buckets(&starts, &listed, if star { 0 } else { width }, [0.0; 2]);
        let star_padded = pad_buckets(
            &starts,
            &star_listed,
            if star { width } else { 0 },
            ([0.0; 2], Arc::new(0.0, 0.0)),
        );
        Reach {
            // A star polygon's edges through the origin do not bound it to one side.
            through_origin: if star { Vec::new() } else { through_origin },
            starts,
            listed,
            star_listed: star.then_some(star_listed),
            per_pseudo: buckets as f64 / 4.0,
            width,
            padded,
            star_padded,
        }
    }

    /// R_H(d) for a unit direction d; 0 where the polygon has no extent along d.
    #[inline]
    pub fn distance(&self, d: P2) -> f64 {
        self.distance_at(d, pseudo_angle(d))
    }

    /// R_H(d) when the caller already has `pseudo_angle(d)` (shared by every bin's table).
    #[inline]
    pub fn distance_at(&self, d: P2, pseudo: f64) -> f64 {
        match self.width {
            1 => self.padded_distance::<1>(d, pseudo),
            2 => self.padded_distance::<2>(d, pseudo),
            3 => self.padded_distance::<3>(d, pseudo),
            4 => self.padded_distance::<4>(d, pseudo),
            5 => self.padded_distance::<5>(d, pseudo),
            6 => self.padded_distance::<6>(d, pseudo),
            7 => self.padded_distance::<7>(d, pseudo),
            8 => self.padded_distance::<8>(d, pseudo),
            _ => self.listed_distance(d, pseudo),
        }
    }

    /// `distance_at` of many directions: out[i] is R_H(d[i]), pseudo[i] being d[i]'s
    /// pseudo-angle. The form of the index is decided once, so a padded one runs a loop of
    /// fixed work per direction.
    #[inline(always)]
    pub fn distances_at(&self, d: &[P2], pseudo: &[f64], out: &mut [f64]) {
        #[inline(always)]
        fn each(d: &[P2], pseudo: &[f64], out: &mut [f64], f: impl Fn(P2, f64) -> f64) {
            for ((o, &d), &p) in out.iter_mut().zip(d).zip(pseudo) {
                *o = f(d, p);
            }
        }
        match self.width {
            1 => each(d, pseudo, out, |d, p| self.padded_distance::<1>(d, p)),
            2 => each(d, pseudo, out, |d, p| self.padded_distance::<2>(d, p)),
            3 => each(d, pseudo, out, |d, p| self.padded_distance::<3>(d, p)),
            4 => each(d, pseudo, out, |d, p| self.padded_distance::<4>(d, p)),
            5 => each(d, pseudo, out, |d, p| self.padded_distance::<5>(d, p)),
            6 => each(d, pseudo, out, |d, p| self.padded_distance::<6>(d, p)),
            7 => each(d, pseudo, out, |d, p| self.padded_distance::<7>(d, p)),
            8 => each(d, pseudo, out, |d, p| self.padded_distance::<8>(d, p)),
            _ => each(d, pseudo, out, |d, p| self.listed_distance(d, p)),
        }
    }

    /// The bucket of pseudo-angle p ≥ 0, below `buckets`.
    #[inline(always)]
    fn bucket(&self, pseudo: f64, buckets: usize) -> usize {
        // pseudo ≥ 0, so truncation is floor (and much cheaper than f64::floor); through i32,
        // which x86-64 converts in one instruction, unlike usize.
        ((pseudo * self.per_pseudo) as i32 as usize).min(buckets - 1)
    }

    /// The distance through the padded index: W entries a query, no run bounds to read. A star
    /// polygon's entries count only where their edge's span holds the direction.
    #[inline(always)]
    fn padded_distance<const W: usize>(&self, d: P2, pseudo: f64) -> f64 {
        let dot = |q: &P2| q[0] * d[0] + q[1] * d[1];
        // The largest dot; a select, not f64::max, which also tests for NaN (d is finite).
        let larger = |most: f64, v: f64| if v > most { v } else { most };
        let most = if self.star_padded.is_empty() {
            let (rows, _) = self.padded.as_chunks::<W>();
            let row = &rows[self.bucket(pseudo, rows.len())];
            row.iter().map(dot).fold(0.0, larger)
        } else {
            let (rows, _) = self.star_padded.as_chunks::<W>();
            let row = &rows[self.bucket(pseudo, rows.len())];
            row.iter()
                .map(|(q, arc)| if arc.holds(pseudo) { dot(q) } else { 0.0 })
                .fold(0.0, larger)
        };
        if most > 0.0 {
            1.0 / most
        } else {
            0.0
        }
    }

    /// The distance through the listed runs: any polygon.
    fn listed_distance(&self, d: P2, pseudo: f64) -> f64 {
        if self
            .through_origin
            .iter()
            .any(|n| n[0] * d[0] + n[1] * d[1] > 0.0)
        {
            return 0.0;
        }
        let k = self.bucket(pseudo, self.starts.len() - 1);
        let (from, to) = (self.starts[k] as usize, self.starts[k + 1] as usize);
        let dot = |q: &P2| q[0] * d[0] + q[1] * d[1];
        let most = match &self.star_listed {
            None => self.listed[from..to].iter().map(dot).fold(0.0, f64::max),
            Some(listed) => listed[from..to]
                .iter()
                .filter(|(_, arc)| arc.holds(pseudo))
                .map(|(q, _)| dot(q))
                .fold(0.0, f64::max),
        };
        if most > 0.0 {
            1.0 / most
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(a: f64) -> P2 {
        [a.cos(), a.sin()]
    }

    #[test]
    fn square_gate_radius_is_one_over_max_component() {
        assert!((Gate::Square.radius([1.0, 0.0]) - 1.0).abs() < 1e-15);
        let diag = unit(std::f64::consts::FRAC_PI_4);
        assert!((Gate::Square.radius(diag) - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(Gate::Circle.radius(diag), 1.0);
    }

    #[test]
    fn centred_square_hull_distance_matches_worked_value() {
        let h = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]];
        let r = Reach::from_hull(&h);
        for k in 0..360 {
            let d = unit(k as f64 * std::f64::consts::PI / 180.0);
            let expected = 0.5 / d[0].abs().max(d[1].abs());
            assert!((r.distance(d) - expected).abs() < 1e-12, "angle {k}");
        }
    }

    #[test]
    fn off_centre_triangle_distance_matches_ray_edge_intersection() {
        // Triangle (-0.2,-0.3), (0.8,-0.1), (0.1,0.6); along +x the ray meets edge b→c.
        let h = [[-0.2, -0.3], [0.8, -0.1], [0.1, 0.6]];
        let r = Reach::from_hull(&h);
        // Edge b→c is x + y = 0.7, so along +x the hit is at x = 0.7.
        assert!((r.distance([1.0, 0.0]) - 0.7).abs() < 1e-12);
        // Along +y edge c→a cuts x = 0 first, at y = 0.6 - 0.9 / 3 = 0.3.
        assert!((r.distance([0.0, 1.0]) - 0.3).abs() < 1e-12);
        // Along -y: edge a→b is y = -0.3 + 0.2 (x + 0.2), at x = 0 it is y = -0.26.
        assert!((r.distance([0.0, -1.0]) - 0.26).abs() < 1e-12);
    }

    /// The definition itself, straight from the vertices: the nearest crossing of the ray with
    /// any edge line it runs towards (c / (n·d) over edges facing d).
    fn distance_by_scan(hull: &[P2], d: P2) -> f64 {
        let n = hull.len();
        let mut best = f64::INFINITY;
        for i in 0..n {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = ex.hypot(ey);
            let nrm = [ey / len, -ex / len];
            let nd = nrm[0] * d[0] + nrm[1] * d[1];
            if nd > 0.0 {
                best = best.min((nrm[0] * a[0] + nrm[1] * a[1]).max(0.0) / nd);
            }
        }
        if best.is_finite() {
            best
        } else {
            0.0
        }
    }

    #[test]
    fn angular_index_gives_the_same_distance_as_a_scan_of_every_edge() {
        // Many-sided polygons around the origin, off-centre, and with the origin on an edge.
        let ring = |k: usize, cx: f64, cy: f64, rx: f64| -> Vec<P2> {
            (0..k)
                .map(|i| {
                    let a = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
                    [cx + rx * a.cos(), cy + 0.7 * rx * a.sin()]
                })
                .collect()
        };
        let cases = vec![
            ring(7, 0.0, 0.0, 0.5),
            ring(500, 0.1, -0.05, 0.6),
            ring(64, 0.45, 0.0, 0.5),
            vec![[0.0, 0.0], [0.6, -0.2], [0.5, 0.4]],
            vec![[0.0, -0.5], [0.5, 0.0], [0.0, 0.5]],
        ];
        for h in cases {
            let r = Reach::from_hull(&h);
            for k in 0..3600 {
                let d = unit(k as f64 * std::f64::consts::PI / 1800.0 + 1e-4);
                let (fast, scan) = (r.distance(d), distance_by_scan(&h, d));
                assert!(
                    (fast - scan).abs() <= 1e-12 * scan.max(1.0),
                    "{} vertices, step {k}: {fast} vs {scan}",
                    h.len()
                );
            }
            // Directions exactly at the vertices.
            for v in &h {
                let len = v[0].hypot(v[1]);
                if len > 0.0 {
                    let d = [v[0] / len, v[1] / len];
                    assert!((r.distance(d) - distance_by_scan(&h, d)).abs() < 1e-12);
                }
            }
        }
    }

    /// Convex polygons around the origin with the shapes a hull takes: a few long edges, many
    /// short ones, and clusters of tiny edges (near-duplicate vertices) that crowd a bucket.
    fn convex_cases() -> Vec<Vec<P2>> {
        let ring = |k: usize, jitter: f64| -> Vec<P2> {
            (0..k)
                .map(|i| {
                    let a = std::f64::consts::TAU * (i as f64 + jitter * (i % 3) as f64) / k as f64;
                    [0.1 + 0.6 * a.cos(), -0.05 + 0.4 * a.sin()]
                })
                .collect()
        };
        let mut clustered = ring(24, 0.0);
        // Three vertices a hair apart on the circle's arc near 60°, and two near 200°.
        for (at, a) in [
            (5, 1.05),
            (5, 1.0500001),
            (5, 1.0500002),
            (14, 3.49),
            (14, 3.4900003),
        ] {
            clustered.insert(at, [0.1 + 0.6 * f64::cos(a), -0.05 + 0.4 * f64::sin(a)]);
        }
        clustered.sort_by(|p, q| {
            let angle = |v: &P2| (v[1] + 0.05).atan2(v[0] - 0.1);
            angle(p).total_cmp(&angle(q))
        });
        vec![
            ring(3, 0.0),
            ring(7, 0.3),
            ring(107, 0.2),
            ring(5000, 0.0),
            clustered,
        ]
    }

    fn directions(count: usize) -> impl Iterator<Item = P2> {
        (0..count).map(move |k| unit(k as f64 * std::f64::consts::TAU / count as f64 + 1e-4))
    }

    /// Star polygons around the origin: 40 rays with a deep bay around 135°, and the same
    /// with one ray at the origin (a spike of no reach).
    fn star_cases() -> Vec<Vec<P2>> {
        let bay = |spike: bool| -> Vec<P2> {
            (0..40)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 40.0;
                    let bay = 0.5 * (-((a - 2.356) / 0.25).powi(2)).exp();
                    let r = if spike && i == 30 { 0.0 } else { 0.8 - bay };
                    [r * a.cos(), r * a.sin()]
                })
                .collect()
        };
        vec![bay(false), bay(true)]
    }

    #[test]
    fn padded_index_gives_the_listed_distance_bit_for_bit() {
        for h in star_cases() {
            let r = Reach::from_hull(&h);
            assert!(r.width > 0 && !r.star_padded.is_empty(), "star not padded");
            for d in directions(20_000) {
                let p = pseudo_angle(d);
                let (padded, listed) = (r.distance_at(d, p), r.listed_distance(d, p));
                assert_eq!(padded.to_bits(), listed.to_bits(), "star, {d:?}");
                assert!((padded - star_distance_by_scan(&h, d)).abs() < 1e-12);
            }
        }
        for h in convex_cases() {
            let r = Reach::from_hull(&h);
            assert!(r.width > 0, "{} vertices: not padded", h.len());
            let mut dirs: Vec<P2> = directions(20_000).collect();
            // Directions exactly towards the vertices, where two edges meet.
            dirs.extend(h.iter().map(|v| {
                let (x, y) = (v[0], v[1]);
                [x / x.hypot(y), y / x.hypot(y)]
            }));
            for d in dirs {
                let p = pseudo_angle(d);
                let (padded, listed) = (r.distance_at(d, p), r.listed_distance(d, p));
                assert_eq!(
                    padded.to_bits(),
                    listed.to_bits(),
                    "{} vertices, {d:?}",
                    h.len()
                );
                let scan = distance_by_scan(&h, d);
                assert!((padded - scan).abs() <= 1e-12 * scan.max(1.0));
            }
        }
    }

    #[test]
    fn a_batch_of_distances_equals_one_at_a_time() {
        let mut cases = convex_cases();
        // Unpadded: the origin on an edge, and a star polygon.
        cases.push(vec![[0.0, -0.5], [0.5, 0.0], [0.0, 0.5]]);
        cases.push(vec![
            [0.5, 0.0],
            [0.1, 0.1],
            [0.0, 0.5],
            [-0.5, 0.0],
            [0.0, -0.5],
        ]);
        for h in cases {
            let r = Reach::from_hull(&h);
            let d: Vec<P2> = directions(999).collect();
            let p: Vec<f64> = d.iter().map(|&d| pseudo_angle(d)).collect();
            let mut out = vec![f64::NAN; d.len()];
            r.distances_at(&d, &p, &mut out);
            for i in 0..d.len() {
                assert_eq!(out[i].to_bits(), r.distance_at(d[i], p[i]).to_bits());
            }
        }
    }

    #[test]
    fn an_edge_is_listed_wherever_its_widened_span_reaches() {
        // Spans that start and end on bucket boundaries, at 0 and 4, and wrap past angle 0.
        let spans = [
            (0.0, 0.5),
            (0.5, 1.0),
            (3.9, 4.0),
            (3.5, 0.25),
            (1.0, 1.0),
            (2.0, 2.0000001),
        ];
        for buckets in [128, 1000, 1 << 17] {
            let probe = Reach {
                through_origin: Vec::new(),
                starts: Vec::new(),
                listed: Vec::new(),
                star_listed: None,
                per_pseudo: buckets as f64 / 4.0,
                width: 0,
                padded: Vec::new(),
                star_padded: Vec::new(),
            };
            for &(pa, pb) in &spans {
                let listed: Vec<usize> = bucket_run((pa, pb), buckets)
                    .map(|k| wrap_bucket(k, buckets))
                    .collect();
                let end = if pb < pa { pb + 4.0 } else { pb };
                // Up to 1e-10 past either end: rounding of pseudo-angles is far less.
                for i in 0..=1000 {
                    let p = pa - 1e-10 + (end - pa + 2e-10) * i as f64 / 1000.0;
                    let p = p.rem_euclid(4.0);
                    let k = probe.bucket(p, buckets);
                    assert!(
                        listed.contains(&k),
                        "span {pa}..{pb}, {buckets} buckets: {p}"
                    );
                }
            }
        }
    }

    #[test]
    fn origin_on_the_boundary_gives_zero_outside_the_hull() {
        // Right half only: origin is a vertex.
        let h = [[0.0, -0.5], [0.5, 0.0], [0.0, 0.5]];
        let r = Reach::from_hull(&h);
        assert_eq!(r.distance([-1.0, 0.0]), 0.0);
        assert!((r.distance([1.0, 0.0]) - 0.5).abs() < 1e-12);
    }

    /// The one crossing of the ray with a star polygon's boundary, found by scanning every edge
    /// for the one whose angular span holds d.
    fn star_distance_by_scan(poly: &[P2], d: P2) -> f64 {
        let n = poly.len();
        let cross = |a: P2, b: P2| a[0] * b[1] - a[1] * b[0];
        for i in 0..n {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            if cross(a, b) > 1e-15 && cross(a, d) >= 0.0 && cross(d, b) >= 0.0 {
                let e = [b[0] - a[0], b[1] - a[1]];
                return cross(a, b) / cross(d, e);
            }
        }
        0.0
    }

    #[test]
    fn star_polygon_distance_is_the_one_crossing_of_the_ray() {
        // 40 rays with a deep bay around 135°, one ray at the origin (a spike of no reach).
        let k = 40;
        let poly: Vec<P2> = (0..k)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / k as f64;
                let bay = 0.5 * (-((a - 2.356) / 0.25).powi(2)).exp();
                let r = if i == 30 { 0.0 } else { 0.8 - bay };
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let r = Reach::from_hull(&poly);
        for j in 0..3600 {
            let d = unit(j as f64 * std::f64::consts::TAU / 3600.0 + 1e-4);
            let expected = star_distance_by_scan(&poly, d);
            assert!(
                (r.distance(d) - expected).abs() < 1e-12,
                "direction {j}: {} vs {expected}",
                r.distance(d)
            );
        }
        // Along the bay the convex rule (nearest edge line) would be wrong: the star keeps it.
        assert!(r.distance(unit(2.356)) < 0.31);
    }
}
