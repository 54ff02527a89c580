//! Convex hulls of 2-D point sets: the reach model of one twist bin.
//!
//! parry's quickhull does the work for proper point sets; the degenerate cases it panics on
//! (fewer than two points, all points identical) and the collinear case are handled here first.

use parry2d_f64::na::Point2 as Point;
use parry2d_f64::transformation::convex_hull;

pub type P2 = [f64; 2];

/// Twice the signed area of the triangle (a, b, c): positive when c lies left of a→b.
fn cross(a: P2, b: P2, c: P2) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Below this a triangle of points in [-1, 1]² counts as flat (rounding, not geometry).
const FLAT: f64 = 1e-14;

/// Counter-clockwise hull vertices without repeats or collinear vertices.
///
/// Degenerate input gives a degenerate hull rather than a panic: no points → empty, one distinct
/// point → that point, collinear points → the two extreme points.
pub fn convex_hull_ccw(points: &[P2]) -> Vec<P2> {
    let Some(&first) = points.first() else {
        return Vec::new();
    };
    // Extreme points in lexicographic order are always hull vertices.
    let lex = |p: &&P2, q: &&P2| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1]));
    let lo = *points.iter().min_by(lex).unwrap_or(&first);
    let hi = *points.iter().max_by(lex).unwrap_or(&first);
    if lo == hi {
        return vec![lo];
    }
    if points.iter().all(|&p| cross(lo, hi, p).abs() <= FLAT) {
        return vec![lo, hi];
    }
    let pts: Vec<Point<f64>> = points.iter().map(|p| Point::new(p[0], p[1])).collect();
    let hull: Vec<P2> = convex_hull(&pts).iter().map(|p| [p.x, p.y]).collect();
    drop_flat_vertices(hull)
}

/// Removes repeated vertices and vertices on a straight run, so the vertex set matches Qhull's.
/// One pass with a stack (each vertex is pushed and popped at most once), then the seam.
fn drop_flat_vertices(hull: Vec<P2>) -> Vec<P2> {
    let mut out: Vec<P2> = Vec::with_capacity(hull.len());
    for p in hull {
        while out.len() >= 2 && cross(out[out.len() - 2], out[out.len() - 1], p) <= FLAT {
            out.pop();
        }
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    // The seam: the first and last vertices may still be flat with their wrapped neighbours.
    loop {
        let n = out.len();
        if n < 3 {
            break;
        }
        if cross(out[n - 2], out[n - 1], out[0]) <= FLAT || out[n - 1] == out[0] {
            out.pop();
        } else if cross(out[n - 1], out[0], out[1]) <= FLAT {
            out.remove(0);
        } else {
            break;
        }
    }
    out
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
    fn area_and_centroid_of_a_worked_triangle() {
        let tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!((polygon_area(&tri) - 0.5).abs() < 1e-15);
        let c = polygon_centroid(&tri);
        assert!((c[0] - 1.0 / 3.0).abs() < 1e-15 && (c[1] - 1.0 / 3.0).abs() < 1e-15);
    }
}
