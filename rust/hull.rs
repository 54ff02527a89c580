//! Convex hulls of 2-D point sets: the reach model of one twist bin.
//!
//! Andrew's monotone chain after an Akl–Toussaint prefilter: one pass drops the points well
//! inside the hull of a sparse subsample (most samples of a reach), a sort orders the rest, and
//! two chain walks keep the strict left turns. O(n log n) in the candidates, which for recorded
//! reach are few; degenerate input (no points, one point, collinear points) gives a degenerate
//! hull, never a panic.

use crate::table::index_below;

pub type P2 = [f64; 2];

/// Twice the signed area of the triangle (a, b, c): positive when c lies left of a→b.
#[inline]
fn cross(a: P2, b: P2, c: P2) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Below this a triangle of points in [-1, 1]² counts as flat (rounding, not geometry).
const FLAT: f64 = 1e-14;

/// Counter-clockwise hull vertices without repeats or collinear vertices, starting at the
/// lexicographically smallest point.
///
/// Degenerate input gives a degenerate hull rather than a panic: no points → empty, one distinct
/// point → that point, collinear points → the two extreme points.
pub fn convex_hull_ccw(points: &[P2]) -> Vec<P2> {
    chain(candidates(points))
}

/// Andrew's monotone chain over the points (any order; sorted here).
fn chain(mut pts: Vec<P2>) -> Vec<P2> {
    // By value (-0.0 = 0.0, so equal points meet and are merged); the points are finite. A
    // stable sort finds the runs already in order (a sweep along the edge of the reach, the
    // chains of hulls being merged), so the many-candidate cases cost little more than a pass.
    let mut keys: Vec<u128> = pts
        .iter()
        .map(|p| (order_key(p[0]) as u128) << 64 | order_key(p[1]) as u128)
        .collect();
    keys.sort();
    keys.dedup();
    pts.clear();
    pts.extend(
        keys.iter()
            .map(|&k| [from_order_key((k >> 64) as u64), from_order_key(k as u64)]),
    );
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<P2> = Vec::with_capacity(pts.len().min(1024));
    // Lower chain left to right, then upper chain right to left; each keeps strict left turns.
    for pass in 0..2 {
        let floor = hull.len();
        let mut push = |p: P2| {
            while hull.len() >= floor + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= FLAT
            {
                hull.pop();
            }
            hull.push(p);
        };
        if pass == 0 {
            pts.iter().for_each(|&p| push(p));
        } else {
            pts.iter().rev().for_each(|&p| push(p));
        }
        hull.pop(); // each chain's last point starts the other chain
    }
    hull
}

/// An integer that orders finite doubles as their values do (-0.0 and 0.0 alike), so the sort
/// compares integers: a point's two keys make one u128.
#[inline]
fn order_key(v: f64) -> u64 {
    let bits = (v + 0.0).to_bits(); // -0.0 + 0.0 is 0.0
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | 1 << 63
    }
}

/// The double `order_key` came from.
#[inline]
fn from_order_key(key: u64) -> f64 {
    f64::from_bits(if key >> 63 == 1 {
        key & !(1 << 63)
    } else {
        !key
    })
}

/// The points that can be hull vertices: all but those well inside Q, the hull of a sparse
/// subsample (an Akl–Toussaint filter with a finer polygon than the extreme points'). Q's
/// vertices are input points, so Q lies inside the hull and a point well inside Q is no vertex.
/// Small inputs are passed through.
fn candidates(points: &[P2]) -> Vec<P2> {
    let n = points.len();
    if n < 1024 {
        return points.to_vec();
    }
    let sample: Vec<P2> = points.iter().step_by(n / 256).copied().collect();
    let q = chain(sample);
    if q.len() < 3 {
        return points.to_vec();
    }
    let inner = Bands::inside(&q);
    let mut out = Vec::with_capacity(n / 8);
    out.extend(points.iter().filter(|&&p| !inner.holds(p)));
    out
}

/// Horizontal bands of the prefilter's inner polygon.
const BANDS: usize = 64;

/// How far inside Q a point must be to be dropped: far beyond rounding, so a point that could
/// be a hull vertex never is.
const MARGIN: f64 = 1e-9;

/// Q cut into BANDS horizontal bands, each with the edges of Q that meet it (and 2 MARGIN
/// beyond it, more than rounding can misplace a point by), so that a point is inside Q when it
/// is inside its band's edges: Q is convex, and the edges where a horizontal line through the
/// point meets Q's boundary are among them. Most points are inside the rectangle each band
/// holds in Q, which costs a product and two comparisons; the edges are asked of the others.
struct Bands {
    y0: f64,
    per_y: f64,
    /// Per band, x within which the band's rectangle lies MARGIN inside Q.
    spans: [[f64; 2]; BANDS],
    /// Band b's edges are edges[starts[b]..starts[b + 1]].
    starts: [u32; BANDS + 1],
    edges: Vec<Edge>,
}

/// An edge of Q as the line a point must be MARGIN inside (left of `from` → `from` + `d`).
#[derive(Clone, Copy)]
struct Edge {
    from: P2,
    d: P2,
    at_least: f64,
}

impl Edge {
    fn new(a: P2, b: P2) -> Self {
        let d = [b[0] - a[0], b[1] - a[1]];
        Edge {
            from: a,
            d,
            at_least: MARGIN * d[0].hypot(d[1]),
        }
    }

    #[inline]
    fn holds(&self, p: P2) -> bool {
        let (a, d) = (self.from, self.d);
        d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0]) > self.at_least
    }
}

impl Bands {
    /// The bands of Q: convex, counter-clockwise, at least 3 vertices, not collinear. Linear in
    /// Q's vertices and the bands: each edge visits only the bands it meets.
    fn inside(q: &[P2]) -> Self {
        let y0 = q.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min);
        let y1 = q.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max);
        let h = (y1 - y0) / BANDS as f64;
        let bottom = |k: usize| y0 + k as f64 * h - 2.0 * MARGIN;
        let top = |k: usize| y0 + (k + 1) as f64 * h + 2.0 * MARGIN;
        let sides: Vec<(P2, P2)> = (0..q.len()).map(|i| (q[i], q[(i + 1) % q.len()])).collect();
        // The bands a side meets: those of its ends' heights (and a band more each side than
        // rounding could need), each checked exactly.
        let meets = |&(a, b): &(P2, P2)| {
            let (lo, hi) = (a[1].min(b[1]), a[1].max(b[1]));
            let band = |y: f64| index_below((y - y0) / h, BANDS as u32) as usize;
            let near =
                band(lo - 2.0 * MARGIN).saturating_sub(2)..BANDS.min(band(hi + 2.0 * MARGIN) + 3);
            near.filter(move |&k| lo <= top(k) && bottom(k) <= hi)
        };
        let mut starts = [0u32; BANDS + 1];
        for side in &sides {
            meets(side).for_each(|k| starts[k + 1] += 1);
        }
        for k in 0..BANDS {
            starts[k + 1] += starts[k];
        }
        let mut next = starts;
        let mut edges = vec![Edge::new([0.0; 2], [0.0; 2]); starts[BANDS] as usize];
        // Where the band's bottom and top lines meet Q's boundary: the least and greatest x
        // (none where a line misses Q; a horizontal side's ends are its neighbours' too).
        let mut under = [[f64::INFINITY, f64::NEG_INFINITY]; BANDS];
        let mut over = under;
        let widen = |x: &mut [f64; 2], (a, b): (P2, P2), y: f64| {
            let (lo, hi) = (a[1].min(b[1]), a[1].max(b[1]));
            if lo <= y && y <= hi && lo < hi {
                let at = a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                *x = [x[0].min(at), x[1].max(at)];
            }
        };
        for side in &sides {
            for k in meets(side) {
                edges[next[k] as usize] = Edge::new(side.0, side.1);
                next[k] += 1;
                widen(&mut under[k], *side, bottom(k));
                widen(&mut over[k], *side, top(k));
            }
        }
        // Q is convex, so over a band it is narrowest at the bottom or the top (the first and
        // last bands reach past Q and have no rectangle).
        let spans = std::array::from_fn(|k| {
            [
                under[k][0].max(over[k][0]) + MARGIN,
                under[k][1].min(over[k][1]) - MARGIN,
            ]
        });
        Bands {
            y0,
            per_y: 1.0 / h,
            spans,
            starts,
            edges,
        }
    }

    /// Whether p is MARGIN inside Q. A point below or above Q is put in the first or last band,
    /// whose edges include those at Q's lowest (highest) point: it is
    /// outside one of them.
    #[inline]
    fn holds(&self, p: P2) -> bool {
        let b = index_below((p[1] - self.y0) * self.per_y, BANDS as u32) as usize;
        let [lo, hi] = self.spans[b];
        (lo <= p[0] && p[0] <= hi)
            || self.edges[self.starts[b] as usize..self.starts[b + 1] as usize]
                .iter()
                .all(|e| e.holds(p))
    }
}

/// Area of a counter-clockwise polygon (shoelace); 0 for fewer than three vertices.
pub fn polygon_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    (0..n)
        .map(|i| cross([0.0, 0.0], poly[i], poly[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// Area centroid of a polygon; the vertex mean for degenerate (zero-area) polygons.
pub fn polygon_centroid(poly: &[P2]) -> P2 {
    let n = poly.len();
    if n == 0 {
        return [0.0, 0.0];
    }
    let area = polygon_area(poly);
    if area.abs() < 1e-15 {
        let k = n as f64;
        return [
            poly.iter().map(|p| p[0]).sum::<f64>() / k,
            poly.iter().map(|p| p[1]).sum::<f64>() / k,
        ];
    }
    let (mut cx, mut cy) = (0.0, 0.0);
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let w = a[0] * b[1] - b[0] * a[1];
        cx += (a[0] + b[0]) * w;
        cy += (a[1] + b[1]) * w;
    }
    [cx / (6.0 * area), cy / (6.0 * area)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same_set(mut a: Vec<P2>, mut b: Vec<P2>) -> bool {
        let key = |p: &P2, q: &P2| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1]));
        a.sort_by(key);
        b.sort_by(key);
        a == b
    }

    #[test]
    fn empty_input_gives_empty_hull() {
        assert!(convex_hull_ccw(&[]).is_empty());
    }

    #[test]
    fn one_point_gives_that_point() {
        assert_eq!(convex_hull_ccw(&[[0.3, -0.2]]), vec![[0.3, -0.2]]);
    }

    #[test]
    fn identical_points_give_one_vertex() {
        assert_eq!(convex_hull_ccw(&[[0.1, 0.1]; 7]), vec![[0.1, 0.1]]);
    }

    #[test]
    fn two_points_give_a_segment() {
        let h = convex_hull_ccw(&[[0.5, 0.0], [-0.5, 0.2]]);
        assert!(same_set(h, vec![[0.5, 0.0], [-0.5, 0.2]]));
    }

    #[test]
    fn collinear_points_give_the_two_ends() {
        let pts: Vec<P2> = (0..11)
            .map(|i| [-0.5 + 0.1 * i as f64, 0.2 * (-0.5 + 0.1 * i as f64)])
            .collect();
        let h = convex_hull_ccw(&pts);
        assert_eq!(h.len(), 2);
        assert!(same_set(h, vec![pts[0], pts[10]]));
    }

    #[test]
    fn square_with_duplicates_and_edge_points_keeps_only_corners() {
        let mut pts = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.0],
            [1.0, 0.5],
        ];
        pts.extend_from_slice(&[[1.0, 1.0], [0.0, 0.0], [0.5, 0.5], [0.0, 0.5]]);
        let h = convex_hull_ccw(&pts);
        assert!(same_set(
            h.clone(),
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        ));
        assert!(
            polygon_area(&h) > 0.0,
            "vertices must run counter-clockwise"
        );
    }

    #[test]
    fn hull_is_ccw_and_contains_every_point() {
        // A deterministic scatter: the golden-angle spiral.
        let pts: Vec<P2> = (0..500)
            .map(|i| {
                let r = (i as f64 / 500.0).sqrt() * 0.9;
                let a = i as f64 * 2.399_963_229_728_653;
                [r * a.cos(), 0.6 * r * a.sin()]
            })
            .collect();
        let h = convex_hull_ccw(&pts);
        let n = h.len();
        assert!(n >= 3);
        for i in 0..n {
            assert!(
                cross(h[i], h[(i + 1) % n], h[(i + 2) % n]) > 0.0,
                "strictly convex, CCW"
            );
            for p in &pts {
                assert!(
                    cross(h[i], h[(i + 1) % n], *p) >= -1e-12,
                    "point outside the hull"
                );
            }
        }
    }

    #[test]
    fn the_prefilter_drops_no_vertex() {
        // A disc of points, a square's edges (collinear runs) and repeats of its corners.
        let mut pts: Vec<P2> = (0..4000)
            .map(|i| {
                let r = (i as f64 / 4000.0).sqrt() * 0.7;
                let a = i as f64 * 2.399_963_229_728_653;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        for i in 0..=40 {
            let s = -0.5 + i as f64 / 40.0;
            pts.extend_from_slice(&[[s, -0.5], [0.5, s], [s, 0.5], [-0.5, s]]);
        }
        pts.extend_from_slice(&[[0.5, 0.5]; 9]);
        let h = convex_hull_ccw(&pts);
        assert_eq!(h, chain(pts.clone()));
        assert!(candidates(&pts).len() < pts.len() / 4);
        // A circle: every point is a vertex, and none is dropped.
        let ring: Vec<P2> = (0..3000)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 3000.0;
                [0.6 * a.cos(), 0.6 * a.sin()]
            })
            .collect();
        assert_eq!(convex_hull_ccw(&ring).len(), 3000);
    }

    /// Whether p is at least `by` inside convex, counter-clockwise Q: by brute force, from
    /// every edge.
    fn inside_by(q: &[P2], p: P2, by: f64) -> bool {
        (0..q.len()).all(|i| {
            let (a, b) = (q[i], q[(i + 1) % q.len()]);
            cross(a, b, p) > by * (b[0] - a[0]).hypot(b[1] - a[1])
        })
    }

    /// Point sets that stress the prefilter: a dense rim, a square clipped like a gate (flat
    /// edges at ±1 with points along them and repeats of its corners), a sliver, a tiny cloud,
    /// a circle (every point a vertex), and the same cloud at many scales.
    fn hostile_sets() -> Vec<Vec<P2>> {
        let mut next = crate::test_rng::uniform(0x2545_f491_4f6c_dd1d);
        let mut sets = Vec::new();
        let rim: Vec<P2> = (0..20_000)
            .map(|_| {
                let (a, r) = (std::f64::consts::TAU * next(), 0.8 * next().powf(0.1));
                [r * a.cos(), 0.7 * r * a.sin()]
            })
            .collect();
        sets.push(rim);
        let mut gate: Vec<P2> = (0..5000)
            .map(|_| {
                [
                    (2.4 * next() - 1.2).clamp(-1.0, 1.0),
                    (2.4 * next() - 1.2).clamp(-1.0, 1.0),
                ]
            })
            .collect();
        gate.extend_from_slice(&[[1.0, 1.0]; 5]);
        sets.push(gate);
        let sliver: Vec<P2> = (0..3000).map(|_| [next() - 0.5, 1e-7 * next()]).collect();
        sets.push(sliver);
        let tiny: Vec<P2> = (0..3000)
            .map(|_| [1e-8 * next(), 0.3 + 1e-8 * next()])
            .collect();
        sets.push(tiny);
        let circle: Vec<P2> = (0..3000)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 3000.0;
                [0.6 * a.cos(), 0.6 * a.sin()]
            })
            .collect();
        sets.push(circle);
        for scale in [1e-6, 1e-3, 1.0] {
            sets.push(
                (0..2000)
                    .map(|_| [scale * next(), scale * next()])
                    .collect(),
            );
        }
        sets
    }

    #[test]
    fn the_bands_hold_exactly_the_points_well_inside_q() {
        for (case, pts) in hostile_sets().iter().enumerate() {
            let q = chain(pts.iter().step_by(pts.len() / 256).copied().collect());
            if q.len() < 3 {
                continue;
            }
            let bands = Bands::inside(&q);
            for &p in pts {
                // Held: MARGIN inside Q. Not held: not 3 MARGIN inside (outside Q, or near it).
                if bands.holds(p) {
                    assert!(inside_by(&q, p, MARGIN), "case {case}: {p:?} held");
                } else {
                    assert!(
                        !inside_by(&q, p, 3.0 * MARGIN),
                        "case {case}: {p:?} not held"
                    );
                }
            }
        }
    }

    #[test]
    fn the_prefilter_keeps_every_vertex_and_drops_only_inner_points() {
        for (case, pts) in hostile_sets().iter().enumerate() {
            let hull = chain(pts.clone());
            // Below this area FLAT is no longer negligible and the chain's output depends on
            // interior points too (as it did before the bands); the profile refuses such hulls.
            if polygon_area(&hull) < 1e-6 {
                continue;
            }
            assert_eq!(convex_hull_ccw(pts), hull, "case {case}");
            let bits = |p: &P2| (p[0].to_bits(), p[1].to_bits());
            let mut kept: Vec<_> = candidates(pts).iter().map(bits).collect();
            assert!(
                kept.len() < pts.len() / 3 || case == 4,
                "case {case}: {}",
                kept.len()
            );
            kept.sort_unstable();
            for p in pts.iter().filter(|p| kept.binary_search(&bits(p)).is_err()) {
                assert!(inside_by(&hull, *p, MARGIN), "case {case}: {p:?} dropped");
            }
        }
    }

    #[test]
    fn vertex_set_matches_parrys_quickhull() {
        use parry2d_f64::na::Point2;
        // Random point sets in general position (the tests' xorshift):
        // uniform in a square, and on a circle with jitter. Lattices with collinear runs and
        // repeats are checked against Qhull in the Python tests (parry keeps some collinear
        // points, which the monotone chain drops on purpose).
        let mut uniform = crate::test_rng::uniform(0x9E37_79B9_7F4A_7C15);
        let mut next = move || uniform() * 2.0 - 1.0;
        for case in 0..60 {
            let n = 3 + case * 37;
            let pts: Vec<P2> = (0..n)
                .map(|_| {
                    if case % 2 == 0 {
                        [next(), next()]
                    } else {
                        let a = next() * std::f64::consts::PI;
                        let r = 0.8 + 0.01 * next();
                        [r * a.cos(), r * a.sin()]
                    }
                })
                .collect();
            let ours = convex_hull_ccw(&pts);
            if ours.len() < 3 {
                continue; // parry's quickhull is for proper (non-flat) sets only
            }
            let theirs: Vec<P2> = parry2d_f64::transformation::convex_hull(
                &pts.iter()
                    .map(|p| Point2::new(p[0], p[1]))
                    .collect::<Vec<_>>(),
            )
            .iter()
            .map(|p| [p.x, p.y])
            .collect();
            assert!(
                same_set(ours, theirs),
                "case {case}: hull vertex sets differ"
            );
        }
    }

    #[test]
    fn area_and_centroid_of_a_worked_triangle() {
        let tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!((polygon_area(&tri) - 0.5).abs() < 1e-15);
        let c = polygon_centroid(&tri);
        assert!((c[0] - 1.0 / 3.0).abs() < 1e-15 && (c[1] - 1.0 / 3.0).abs() < 1e-15);
    }
}
