//! Convex hulls of 2-D point sets: the reach model of one twist bin.
//!
//! Andrew's monotone chain after an Akl–Toussaint prefilter: one pass drops the points strictly
//! inside the octagon of the eight extreme points (most samples of a reach), a sort orders the
//! rest, and two chain walks keep the strict left turns. O(n log n) in the candidates, which for
//! recorded reach are few; degenerate input (no points, one point, collinear points) gives a
//! degenerate hull, never a panic.

use crate::radial::pseudo_angle;

pub type P2 = [f64; 2];

/// Twice the signed area of the triangle (a, b, c): positive when c lies left of a→b.
#[inline]
fn cross(a: P2, b: P2, c: P2) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Below this a triangle of points in [-1, 1]² counts as flat (rounding, not geometry).
const FLAT: f64 = 1e-14;

/// A point counts as inside the prefilter's octagon only this far (in cross-product units)
/// inside every edge: far beyond rounding, so no point that could be a hull vertex is dropped.
const INSIDE: f64 = 1e-9;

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
/// subsample (an Akl–Toussaint filter with a finer polygon than the extreme points'). Q's vertices are input points, so Q lies inside the hull
/// and a point strictly inside Q is no vertex. Small inputs are passed through.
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
    // Seen from c (the vertex mean, strictly inside Q), each of SECTORS equal pseudo-angle
    // sectors gets a radius within which the disc sector lies in Q: the least distance, over
    // the sector's directions, to the line of each edge that crosses it. Neighbouring sectors'
    // radii are folded in, so rounding of the angle near a sector's edge cannot put a point in
    // a sector with a larger radius.
    let k = q.len() as f64;
    let c = [
        q.iter().map(|v| v[0]).sum::<f64>() / k,
        q.iter().map(|v| v[1]).sum::<f64>() / k,
    ];
    let per = SECTORS as f64 / 4.0;
    let sector =
        |v: P2| ((pseudo_angle([v[0] - c[0], v[1] - c[1]]) * per) as i32 as usize).min(SECTORS - 1);
    let rays: Vec<P2> = (0..=SECTORS).map(|s| direction(s as f64 / per)).collect();
    let mut radius = [f64::INFINITY; SECTORS];
    // The edges of Q that cross each sector (as seen from c).
    let mut crossing: Vec<Vec<usize>> = vec![Vec::new(); SECTORS];
    for i in 0..q.len() {
        let (a, b) = (q[i], q[(i + 1) % q.len()]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let line = cross(a, b, c) / len; // c's distance to the edge's line
        let normal = [(b[1] - a[1]) / len, (a[0] - b[0]) / len]; // outward
        let foot = sector([c[0] + normal[0], c[1] + normal[1]]);
        let (from, to) = (sector(a), sector(b));
        let mut s = from;
        loop {
            // Along direction u the line is line / (u·normal) away: least at the foot.
            let cos = |u: P2| u[0] * normal[0] + u[1] * normal[1];
            let r = if s == foot {
                line
            } else {
                line / cos(rays[s]).max(cos(rays[s + 1])).max(1e-300)
            };
            radius[s] = radius[s].min(r);
            crossing[s].push(i);
            if s == to {
                break;
            }
            s = (s + 1) % SECTORS;
        }
    }
    // Neighbouring sectors' radii and edges are folded in, so rounding of an angle near a
    // sector's edge (a point's, or a vertex's) cannot give a point a larger radius or leave out
    // the edge its ray from c crosses.
    let around = |s: usize| [(s + SECTORS - 1) % SECTORS, s, (s + 1) % SECTORS];
    let inner: Vec<f64> = (0..SECTORS)
        .map(|s| {
            let r = around(s)
                .iter()
                .map(|&t| radius[t])
                .fold(f64::INFINITY, f64::min);
            let r = (r * (1.0 - 1e-9) - INSIDE).max(0.0);
            r * r
        })
        .collect();
    let mut starts = Vec::with_capacity(SECTORS + 1);
    let mut edges: Vec<(P2, P2)> = Vec::new();
    let mut listed: Vec<usize> = Vec::new();
    for s in 0..SECTORS {
        starts.push(edges.len());
        listed.clear();
        for t in around(s) {
            for &i in &crossing[t] {
                if !listed.contains(&i) {
                    listed.push(i);
                    edges.push((q[i], q[(i + 1) % q.len()]));
                }
            }
        }
    }
    starts.push(edges.len());
    // Q is convex and c strictly inside it, so a point on the inner side of the edge its ray
    // from c crosses is inside Q; this asks it of every edge that ray may cross, with a margin.
    let in_q = |p: P2, s: usize| {
        edges[starts[s]..starts[s + 1]]
            .iter()
            .all(|&(a, b)| cross(a, b, p) > INSIDE)
    };
    let mut out = Vec::with_capacity(n / 8);
    for &p in points {
        let d = [p[0] - c[0], p[1] - c[1]];
        let s = sector(p);
        if d[0] * d[0] + d[1] * d[1] >= inner[s] && !in_q(p, s) {
            out.push(p);
        }
    }
    out
}

/// The unit direction at pseudo-angle a (the inverse of `pseudo_angle`).
fn direction(a: f64) -> P2 {
    let f = a - a.floor();
    let d = match a as usize % 4 {
        0 => [1.0 - f, f],
        1 => [-f, 1.0 - f],
        2 => [f - 1.0, -f],
        _ => [f, f - 1.0],
    };
    let n = d[0].hypot(d[1]);
    [d[0] / n, d[1] / n]
}

/// Sectors of the prefilter's inner polygon.
const SECTORS: usize = 256;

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

    #[test]
    fn vertex_set_matches_parrys_quickhull() {
        use parry2d_f64::na::Point2;
        // Random point sets in general position (a xorshift, so the test needs no other crate):
        // uniform in a square, and on a circle with jitter. Lattices with collinear runs and
        // repeats are checked against Qhull in the Python tests (parry keeps some collinear
        // points, which the monotone chain drops on purpose).
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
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
