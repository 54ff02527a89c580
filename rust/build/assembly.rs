//! Assembly: the map φ from per-bin reach polygons, the twist reach and the options.

use super::options::Options;
use crate::hull::P2;
use crate::mapping::{Bins, Curve, MapModel, TwistMap};

/// Assembles the map from per-bin hulls and the measured twist reach (Z-, Z+): what a build
/// does after the profile, and how a saved map is rebuilt from its parts.
pub fn map_from_hulls(
    bin_hulls: Vec<Vec<P2>>,
    z_reach: (f64, f64),
    o: &Options,
    two_axis: bool,
) -> MapModel {
    let (z_minus_raw, z_plus_raw) = z_reach;
    let bins = Bins {
        count: bin_hulls.len(),
        z_lo: -z_minus_raw,
        z_hi: z_plus_raw,
        blend: o.blend,
    };
    let curve = Curve {
        gate: o.gate,
        deadzone: o.deadzone,
        max_gain: o.max_gain,
        gamma: o.gamma,
        anti_deadzone: o.anti_deadzone,
    };
    let twist = TwistMap::new(
        o.twist,
        z_plus_raw,
        z_minus_raw,
        o.max_gain,
        o.twist_deadzone,
    );
    MapModel::new(
        bin_hulls,
        curve,
        twist,
        bins,
        o.lookup,
        o.resolution,
        two_axis,
    )
}
