//! The reach model of each twist bin: the polygon a bin's map stretches onto the gate, with the
//! pooled fallback for bins too sparse or too flat to have their own.

use super::samples::Samples;
use crate::hull::{convex_hull_ccw, polygon_area, P2};
use crate::mapping::Bins;

/// Area below which a hull counts as degenerate.
pub const MIN_HULL_AREA: f64 = 1e-6;

/// The kept samples' x–y, one list per twist bin, each starting with the origin (the stick's
/// spring always brings it back to neutral, so neutral is always reachable).
pub fn split_by_bin(s: &Samples, kept: &[usize], bins: &Bins) -> Vec<Vec<P2>> {
    let mut counts = vec![0usize; bins.count];
    let index: Vec<usize> = kept.iter().map(|&i| bins.index(s.z[i])).collect();
    index.iter().for_each(|&b| counts[b] += 1);
    let mut per_bin: Vec<Vec<P2>> = counts.iter().map(|&c| Vec::with_capacity(c + 1)).collect();
    per_bin.iter_mut().for_each(|p| p.push([0.0, 0.0]));
    for (&i, &b) in kept.iter().zip(&index) {
        per_bin[b].push(s.xy[i]);
    }
    per_bin
}

/// Each bin's hull, and the pooled hull: since the bins partition the kept samples, the hull
/// of the bins' hulls.
pub fn reach_hulls(per_bin: &[Vec<P2>]) -> (Vec<Vec<P2>>, Vec<P2>) {
    let hulls: Vec<Vec<P2>> = per_bin.iter().map(|p| convex_hull_ccw(p)).collect();
    let pooled = convex_hull_ccw(&hulls.concat());
    (hulls, pooled)
}

/// The reach polygons of a build: one per bin, and the pooled one of all kept samples.
#[derive(Clone, Debug, PartialEq)]
pub struct BinReach {
    pub pooled: Vec<P2>,
    /// One polygon per bin; a fallback bin holds a copy of the pooled one.
    pub bins: Vec<Vec<P2>>,
    /// Bins with fewer than `min_bin_samples` samples or a degenerate polygon.
    pub fallback_bins: Vec<usize>,
}

/// Each bin's reach polygon, falling back to the pooled one where the bin is too sparse or flat.
pub fn bin_reach(per_bin: &[Vec<P2>], min_bin_samples: usize) -> BinReach {
    let (raw_hulls, pooled) = reach_hulls(per_bin);
    let mut fallback_bins = Vec::new();
    let mut bins = Vec::with_capacity(per_bin.len());
    for (b, (pts, h)) in per_bin.iter().zip(raw_hulls).enumerate() {
        // pts starts with the origin, which is not a sample.
        if pts.len() - 1 < min_bin_samples || polygon_area(&h) < MIN_HULL_AREA {
            fallback_bins.push(b);
            bins.push(pooled.clone());
        } else {
            bins.push(h);
        }
    }
    BinReach {
        pooled,
        bins,
        fallback_bins,
    }
}
