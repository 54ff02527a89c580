//! The bias profile ξ: moments, coverage, polar reach, twist reach, per-bin reach polygons with
//! their vertex support, and the guard's speed bound.

use super::omission::Omission;
use super::options::Options;
use super::reach::{
    bin_reach, split_by_bin, BinReach, ReachModel, MIN_HULL_AREA, VERTEX_SUPPORT_RADIUS,
};
use super::samples::Samples;
use crate::hull::{polygon_area, polygon_centroid, P2};
use crate::mapping::Bins;
use crate::parallel::{join, map_by_size, PARALLEL_SAMPLES};
use crate::radial::{Gate, Reach};
use crate::stats::{mean_std, quantile};
use crate::support::{count, Clear, SupportGrid};

/// Quantile of the kept speed that bounds plausible motion for the guard.
pub const SPEED_QUANTILE: f64 = 0.999;
/// Number of angles in the polar reach profile.
pub const REACH_ANGLES: usize = 360;

/// The bias profile ξ: the person's reach and how the data supports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    pub n_samples: usize,
    pub n_kept: usize,
    pub n_omitted_unstable: usize,
    pub n_omitted_deadzone: usize,
    pub mean: [f64; 3],
    pub std: [f64; 3],
    /// The reach model every polygon below (except the convex ones) comes from.
    pub reach_model: ReachModel,
    pub centroid: P2,
    pub coverage: f64,
    /// R_H / R_U at REACH_ANGLES evenly spaced angles on the pooled reach polygon.
    pub reach: Vec<f64>,
    /// The same on the pooled convex hull (equal to `reach` for the hull model).
    pub convex_reach: Vec<f64>,
    /// (Z-, Z+) as measured, before any floor.
    pub z_reach: (f64, f64),
    pub hull: Vec<P2>,
    pub hull_weights: Vec<usize>,
    pub bin_edges: Vec<f64>,
    pub bin_hulls: Vec<Vec<P2>>,
    pub bin_weights: Vec<Vec<usize>>,
    pub fallback_bins: Vec<usize>,
    /// The convex hulls of the same samples, pooled and per bin (pooled for fallback bins).
    pub convex_hull: Vec<P2>,
    pub bin_convex_hulls: Vec<Vec<P2>>,
    pub speed_bound: f64,
    pub gate: Gate,
}

/// R_H(θ) / R_U(θ) of a polygon at REACH_ANGLES evenly spaced angles.
pub fn reach_ratios(poly: &[P2], gate: Gate) -> Vec<f64> {
    let reach = Reach::from_hull(poly);
    (0..REACH_ANGLES)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / REACH_ANGLES as f64;
            let d = [a.cos(), a.sin()];
            reach.distance(d) / gate.radius(d)
        })
        .collect()
}

/// Support of each vertex: how many kept samples lie within VERTEX_SUPPORT_RADIUS of it, for the
/// pooled hull (all kept samples) and for each bin's hull (that bin's samples). `per_bin` is
/// `split_by_bin`'s (each list starts with the origin, which is not a sample). Each count is
/// linear in its samples however many vertices the hull has (`crate::support`). Each bin's
/// samples are placed on the grid once, for its own count and the pooled one; the pooled count
/// and the bins' are separate jobs for the cores.
pub fn vertex_support(
    per_bin: &[Vec<P2>],
    pooled: &[P2],
    bin_hulls: &[Vec<P2>],
) -> (Vec<usize>, Vec<Vec<usize>>) {
    let samples: Vec<&[P2]> = per_bin.iter().map(|p| &p[1.min(p.len())..]).collect();
    let grid = SupportGrid::new(VERTEX_SUPPORT_RADIUS);
    let nb = samples.len();
    let placed = map_by_size(
        nb,
        |j| samples[j].len(),
        |j| {
            let clear = Clear::new(VERTEX_SUPPORT_RADIUS, &[&bin_hulls[j], pooled]);
            grid.place(samples[j], &clear)
        },
    );
    // Jobs 0..nb are the bins, job nb the pooled hull against every sample.
    let all = samples.iter().map(|s| s.len()).sum::<usize>();
    let mut counts = map_by_size(
        nb + 1,
        |j| if j < nb { samples[j].len() } else { all },
        |j| {
            if j < nb {
                count(&bin_hulls[j], &grid, &placed[j..=j])
            } else {
                count(pooled, &grid, &placed)
            }
        },
    );
    let pooled_counts = counts.pop().unwrap_or_default();
    (pooled_counts, counts)
}

/// Largest speed bound a profile may hold (units of U per second): far beyond any hand. A
/// larger one means the time steps are not in seconds, and it would turn the guard's check off.
pub const MAX_SPEED_BOUND: f64 = 1e6;

/// The guard's speed bound: SPEED_QUANTILE of |Δu|/Δt between consecutive kept samples, or the
/// largest such speed when the quantile is 0 (a recording that almost never moves). Always
/// finite and positive: time steps so small that it is not are refused, with the reason.
pub fn checked_speed_bound(s: &Samples, kept: &[usize]) -> Result<f64, String> {
    let mut speeds = speeds(s, kept);
    let bound = quantile(&mut speeds, SPEED_QUANTILE);
    let bound = if bound == 0.0 {
        speeds.iter().copied().fold(0.0, f64::max)
    } else {
        bound
    };
    if !(bound > 0.0 && bound <= MAX_SPEED_BOUND) {
        let smallest = kept
            .windows(2)
            .map(|w| s.t[w[1]] - s.t[w[0]])
            .fold(f64::INFINITY, f64::min);
        return Err(format!(
            "the speed bound (the {}th percentile of |du|/dt between kept samples) would be \
             {bound} units/s, which is not a positive number up to {MAX_SPEED_BOUND:e}: the \
             time steps (the smallest is {smallest:e} s) are too small to be seconds, or the \
             kept samples do not move",
            SPEED_QUANTILE * 100.0
        ));
    }
    Ok(bound)
}

fn speeds(s: &Samples, kept: &[usize]) -> Vec<f64> {
    kept.windows(2)
        .map(|w| {
            let (i, j) = (w[0], w[1]);
            let d = [
                s.xy[j][0] - s.xy[i][0],
                s.xy[j][1] - s.xy[i][1],
                s.z[j] - s.z[i],
            ];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / (s.t[j] - s.t[i])
        })
        .collect()
}

/// What one pass over the samples finds: the kept ones, how many were omitted and why, and
/// the stable z range (twist reach and bins come from every stable sample, deadzone or not:
/// twisting with the stick centred is real twist reach).
struct Census {
    kept: Vec<usize>,
    n_unstable: usize,
    n_deadzone: usize,
    /// (+inf, -inf) when no sample is stable.
    z_lo: f64,
    z_hi: f64,
}

impl Census {
    fn new(s: &Samples, om: &Omission) -> Self {
        let mut c = Census {
            kept: Vec::with_capacity(s.len()),
            n_unstable: 0,
            n_deadzone: 0,
            z_lo: f64::INFINITY,
            z_hi: f64::NEG_INFINITY,
        };
        for (i, (&unstable, &in_deadzone)) in om.unstable.iter().zip(&om.in_deadzone).enumerate() {
            c.n_unstable += unstable as usize;
            c.n_deadzone += in_deadzone as usize;
            if !unstable {
                c.z_lo = c.z_lo.min(s.z[i]);
                c.z_hi = c.z_hi.max(s.z[i]);
                if !in_deadzone {
                    c.kept.push(i);
                }
            }
        }
        c
    }
}

impl Profile {
    pub fn new(s: &Samples, om: &Omission, o: &Options) -> Result<Self, String> {
        let n = s.len();
        let Census {
            kept,
            n_unstable,
            n_deadzone,
            z_lo,
            z_hi,
        } = Census::new(s, om);
        let too_few = |why: String| {
            format!(
                "too few usable samples to build a map: {why}; {} of {n} samples kept, \
                 {n_unstable} omitted as unstable (inflection frequency above f_omit = {} Hz), \
                 {n_deadzone} omitted inside the deadzone ({})",
                kept.len(),
                o.f_omit,
                o.deadzone
            )
        };
        if kept.len() < 3 {
            return Err(too_few("at least 3 are needed".to_string()));
        }

        let z_bins = if s.two_axis { 1 } else { o.z_bins };
        let bins = Bins {
            count: z_bins,
            z_lo,
            z_hi,
            blend: o.blend,
        };

        // The speed bound and the moments read only the kept samples: they run beside the
        // reach polygons and their support.
        let moments = || mean_std(kept.iter().map(|&i| [s.xy[i][0], s.xy[i][1], s.z[i]]));
        let beside = || (checked_speed_bound(s, &kept), moments());
        let (reached, (speed_bound, [(mx, sx), (my, sy), (mz, sz)])) = join(
            kept.len() >= PARALLEL_SAMPLES,
            || {
                let per_bin = split_by_bin(s, &kept, &bins);
                let reach = bin_reach(s, &kept, &bins, &per_bin, o.reach, o.min_bin_samples);
                let convex_area = polygon_area(&reach.convex_pooled);
                if convex_area < MIN_HULL_AREA {
                    return Err(too_few(format!(
                        "the kept samples span an area of {convex_area:.3e}, under \
                         {MIN_HULL_AREA:.0e}"
                    )));
                }
                let area = polygon_area(&reach.pooled);
                if area < MIN_HULL_AREA {
                    return Err(too_few(format!(
                        "the {} reach model of the kept samples has an area of {area:.3e}, \
                         under {MIN_HULL_AREA:.0e} (reach=\"hull\" needs the least data)",
                        reach.model.name()
                    )));
                }
                let weights = vertex_support(&per_bin, &reach.pooled, &reach.bins);
                Ok((reach, area, weights))
            },
            beside,
        );
        let (reach, area, (pooled_weights, mut bin_weights)) = reached?;
        let BinReach {
            model,
            pooled: hull,
            bins: bin_hulls,
            fallback_bins,
            convex_pooled,
            convex_bins,
        } = reach;
        for &b in &fallback_bins {
            // A fallback bin's hull is the pooled one, with the pooled support.
            bin_weights[b] = pooled_weights.clone();
        }

        let reach = reach_ratios(&hull, o.gate);
        let convex_reach = if model == ReachModel::Hull {
            reach.clone()
        } else {
            reach_ratios(&convex_pooled, o.gate)
        };

        Ok(Profile {
            n_samples: n,
            n_kept: kept.len(),
            n_omitted_unstable: n_unstable,
            n_omitted_deadzone: n_deadzone,
            mean: [mx, my, mz],
            std: [sx, sy, sz],
            reach_model: model,
            centroid: polygon_centroid(&hull),
            coverage: area / o.gate.area(),
            reach,
            convex_reach,
            z_reach: (-z_lo, z_hi),
            hull,
            hull_weights: pooled_weights,
            bin_edges: bins.edges(),
            bin_hulls,
            bin_weights,
            fallback_bins,
            convex_hull: convex_pooled,
            bin_convex_hulls: convex_bins,
            speed_bound: speed_bound?,
            gate: o.gate,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::convex_hull_ccw;

    fn moving(n: usize, dt: f64) -> Samples {
        let xyz: Vec<f64> = (0..n)
            .flat_map(|i| {
                [
                    0.5 * (i as f64 * 0.7).sin(),
                    0.5 * (i as f64 * 0.3).cos(),
                    0.0,
                ]
            })
            .collect();
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        Samples::new(&xyz, 3, Some(&t), 60.0).unwrap()
    }

    #[test]
    fn the_census_counts_and_ranges_like_separate_passes() {
        let s = moving(500, 1.0 / 60.0);
        // z with both zeros (their order shows in min and max) and a range to find.
        let mut s = s;
        s.z = (0..500)
            .map(|i| match i % 4 {
                0 => 0.0,
                1 => -0.0,
                _ => ((i * 37 % 101) as f64 - 50.0) / 60.0,
            })
            .collect();
        let flags = |every: usize, offset: usize| (0..500).map(|i| i % every == offset).collect();
        for om in [
            Omission {
                frequency: vec![0.0; 500],
                unstable: flags(3, 0),
                in_deadzone: flags(5, 1),
            },
            // Every sample unstable: nothing kept, no z range.
            Omission {
                frequency: vec![0.0; 500],
                unstable: vec![true; 500],
                in_deadzone: flags(2, 0),
            },
            Omission {
                frequency: vec![0.0; 500],
                unstable: vec![false; 500],
                in_deadzone: vec![true; 500],
            },
        ] {
            let c = Census::new(&s, &om);
            let n = s.len();
            let kept: Vec<usize> = (0..n).filter(|&i| om.kept(i)).collect();
            let stable_z = (0..n).filter(|&i| om.stable(i)).map(|i| s.z[i]);
            let z_lo = stable_z.clone().fold(f64::INFINITY, f64::min);
            let z_hi = stable_z.fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(c.kept, kept);
            assert_eq!(c.n_unstable, om.unstable.iter().filter(|&&u| u).count());
            assert_eq!(c.n_deadzone, om.in_deadzone.iter().filter(|&&d| d).count());
            assert_eq!(c.z_lo.to_bits(), z_lo.to_bits());
            assert_eq!(c.z_hi.to_bits(), z_hi.to_bits());
        }
    }

    #[test]
    fn speed_bound_is_finite_and_positive_or_refused() {
        let kept: Vec<usize> = (0..50).collect();
        let b = checked_speed_bound(&moving(50, 1.0 / 60.0), &kept).unwrap();
        assert!(b.is_finite() && b > 0.0);
        // Time steps of the smallest double: |du|/dt is infinite, the percentile NaN.
        let err = checked_speed_bound(&moving(50, 5e-324), &kept).unwrap_err();
        assert!(err.contains("too small"), "{err}");
    }

    #[test]
    fn a_recording_that_almost_never_moves_gets_its_largest_speed() {
        let mut xyz = vec![0.0; 3 * 5000];
        xyz[3 * 4000] = 0.5; // one step out and back in 5000 samples
        let t: Vec<f64> = (0..5000).map(|i| i as f64 / 60.0).collect();
        let s = Samples::new(&xyz, 3, Some(&t), 60.0).unwrap();
        let kept: Vec<usize> = (0..5000).collect();
        let b = checked_speed_bound(&s, &kept).unwrap();
        assert!((b - 0.5 * 60.0).abs() < 1e-9, "{b}");
    }

    #[test]
    fn vertex_support_counts_each_bin_and_the_pool_like_brute_force() {
        // Bins of samples (each list led by the origin, which is no sample), their hulls and
        // the pooled hull, as the profile has them; the pool's counts are over every bin.
        let near = |p: &P2, q: &P2| {
            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)
                <= VERTEX_SUPPORT_RADIUS * VERTEX_SUPPORT_RADIUS
        };
        let brute = |hull: &[P2], samples: &[P2]| -> Vec<usize> {
            hull.iter()
                .map(|q| samples.iter().filter(|p| near(p, q)).count())
                .collect()
        };
        let per_bin: Vec<Vec<P2>> = (0..4)
            .map(|b| {
                let reach = 0.3 + 0.15 * b as f64;
                std::iter::once([0.0, 0.0])
                    .chain((0..3000).map(|i| {
                        let a = i as f64 * 2.399_963_229_728_653;
                        let r = reach * ((i % 7) as f64 / 6.0).sqrt();
                        [r * a.cos(), 0.8 * r * a.sin()]
                    }))
                    .collect()
            })
            .collect();
        let bin_hulls: Vec<Vec<P2>> = per_bin.iter().map(|p| convex_hull_ccw(&p[1..])).collect();
        let all: Vec<P2> = per_bin
            .iter()
            .flat_map(|p| p[1..].iter().copied())
            .collect();
        let pooled = convex_hull_ccw(&all);
        let (pooled_weights, bin_weights) = vertex_support(&per_bin, &pooled, &bin_hulls);
        assert_eq!(pooled_weights, brute(&pooled, &all));
        for (b, weights) in bin_weights.iter().enumerate() {
            assert_eq!(weights, &brute(&bin_hulls[b], &per_bin[b][1..]), "bin {b}");
        }
        assert!(pooled_weights.iter().all(|&w| w > 0));
    }
}
