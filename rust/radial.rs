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
        let buckets = (if star { 16 * n } else { 4 * n }).clamp(128, 1 << 17);
        let per_pseudo = buckets as f64 / 4.0;
        let bucket = |p: f64| ((p * per_pseudo) as usize).min(buckets - 1);
        // The buckets an edge is listed in: its span's, with one bucket of slack on each side to
        // absorb rounding in the pseudo-angles, as a run first..=last taken modulo `buckets`.
        let run = |&(pa, pb): &(f64, f64)| {
            let first = bucket(pa) + buckets - 1;
            let mut last = bucket(pb) + buckets + 1;
            if pb < pa {
                last += buckets; // the span wraps past angle 0
            }
            first..=last.min(first + buckets - 1)
        };
        // k modulo `buckets` for k in a run (below 3·buckets), without a division.
        let wrap = |k: usize| {
            if k >= 2 * buckets {
                k - 2 * buckets
            } else if k >= buckets {
                k - buckets
            } else {
                k
            }
        };
        // Counting pass, then fill: no list per bucket (a hull can have 10⁵ vertices).
        let mut starts = vec![0u32; buckets + 1];
        for k in spans.iter().flat_map(run) {
            starts[wrap(k) + 1] += 1;
        }
        for b in 0..buckets {
            starts[b + 1] += starts[b];
        }
        let total = starts[buckets] as usize;
        let (mut listed, mut star_listed) = if star {
            (Vec::new(), vec![([0.0; 2], Arc::new(0.0, 0.0)); total])
        } else {
            (vec![[0.0; 2]; total], Vec::new())
        };
        let mut next: Vec<u32> = starts[..buckets].to_vec();
        for (e, span) in spans.iter().enumerate() {
            for k in run(span) {
                let at = next[wrap(k)] as usize;
                next[wrap(k)] += 1;
                if star {
                    star_listed[at] = (scaled[e], Arc::new(span.0, span.1));
                } else {
                    listed[at] = scaled[e];
                }
            }
        }
        Reach {
            // A star polygon's edges through the origin do not bound it to one side.
            through_origin: if star { Vec::new() } else { through_origin },
            starts,
            listed,
            star_listed: star.then_some(star_listed),
            per_pseudo,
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
        if self
            .through_origin
            .iter()
            .any(|n| n[0] * d[0] + n[1] * d[1] > 0.0)
        {
            return 0.0;
        }
        let last = self.starts.len() - 2;
        // pseudo ≥ 0, so truncation is floor (and much cheaper than f64::floor); through i32,
        // which x86-64 converts in one instruction, unlike usize.
        let k = ((pseudo * self.per_pseudo) as i32 as usize).min(last);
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
