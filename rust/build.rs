//! The build pipeline: validate → omission → bias profile → reach model per bin → map.

use crate::hull::{convex_hull_ccw, polygon_area, polygon_centroid, P2};
use crate::inflection::{frequency_per_sample, InflectionParams};
use crate::mapping::{Bins, Curve, MapModel, Twist, TwistMap};
use crate::radial::{Gate, Reach};
use crate::stats::{mean_std, quantile, VertexGrid};
use crate::table::Lookup;

/// Every build option, with DESIGN.md's defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub resolution: usize,
    pub z_bins: usize,
    pub gate: Gate,
    pub lookup: Lookup,
    pub deadzone: f64,
    pub max_gain: Option<f64>,
    pub gamma: f64,
    pub anti_deadzone: f64,
    pub twist: Twist,
    pub twist_deadzone: f64,
    pub blend: f64,
    pub omit_unstable: bool,
    pub inflection: InflectionParams,
    pub f_omit: f64,
    pub sample_rate: f64,
    pub min_bin_samples: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            resolution: 160,
            z_bins: 5,
            gate: Gate::Square,
            lookup: Lookup::Nearest,
            deadzone: 0.0,
            max_gain: Some(5.0),
            gamma: 1.0,
            anti_deadzone: 0.0,
            twist: Twist::Stretch,
            twist_deadzone: 0.0,
            blend: 0.0,
            omit_unstable: true,
            inflection: InflectionParams::default(),
            f_omit: 8.0,
            sample_rate: 60.0,
            min_bin_samples: 20,
        }
    }
}

/// Largest table side and bin count accepted: beyond these a table no longer fits in memory
/// sensibly, which is a typo rather than a wish.
pub const MAX_RESOLUTION: usize = 4096;
pub const MAX_Z_BINS: usize = 256;
/// Largest table in cells (z_bins × resolution²): 256 MiB of values.
pub const MAX_TABLE_CELLS: usize = 1 << 24;

/// Area below which a hull counts as degenerate.
pub const MIN_HULL_AREA: f64 = 1e-6;
/// Kept samples within this distance of a hull vertex count as its support.
pub const VERTEX_SUPPORT_RADIUS: f64 = 0.05;
/// Quantile of the kept speed that bounds plausible motion for the guard.
pub const SPEED_QUANTILE: f64 = 0.999;
/// Number of angles in the polar reach profile.
pub const REACH_ANGLES: usize = 360;

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(msg())
    }
}

impl Options {
    /// Refuses option values that cannot make a sensible map, naming the option and value.
    pub fn validate(&self) -> Result<(), String> {
        let unit = |name: &str, v: f64| {
            check(v.is_finite() && (0.0..1.0).contains(&v), || {
                format!("{name} must be in [0, 1), got {v}")
            })
        };
        let positive = |name: &str, v: f64| {
            check(v.is_finite() && v > 0.0, || {
                format!("{name} must be a positive number, got {v}")
            })
        };
        check((2..=MAX_RESOLUTION).contains(&self.resolution), || {
            format!(
                "resolution must be between 2 and {MAX_RESOLUTION} cells per axis, got {}",
                self.resolution
            )
        })?;
        check((1..=MAX_Z_BINS).contains(&self.z_bins), || {
            format!(
                "z_bins must be between 1 and {MAX_Z_BINS}, got {}",
                self.z_bins
            )
        })?;
        let cells = self.z_bins * self.resolution * self.resolution;
        check(cells <= MAX_TABLE_CELLS, || {
            format!(
                "the tables would hold {cells} cells (z_bins {} x resolution {}^2); at most {MAX_TABLE_CELLS}",
                self.z_bins, self.resolution
            )
        })?;
        unit("deadzone", self.deadzone)?;
        unit("anti_deadzone", self.anti_deadzone)?;
        unit("twist_deadzone", self.twist_deadzone)?;
        if let Some(g) = self.max_gain {
            check(g.is_finite() && g >= 1.0, || {
                format!("max_gain must be at least 1 (or None), got {g}")
            })?;
        }
        positive("gamma", self.gamma)?;
        check(
            self.blend.is_finite() && (0.0..=1.0).contains(&self.blend),
            || format!("blend must be in [0, 1], got {}", self.blend),
        )?;
        positive("f_rate", self.inflection.f_rate)?;
        check(self.inflection.window >= 1, || {
            "window must be at least 1 step".to_string()
        })?;
        check(
            self.inflection.turn_deg.is_finite()
                && self.inflection.turn_deg > 0.0
                && self.inflection.turn_deg <= 180.0,
            || {
                format!(
                    "turn_deg must be in (0, 180], got {}",
                    self.inflection.turn_deg
                )
            },
        )?;
        check(
            self.inflection.min_step.is_finite() && self.inflection.min_step >= 0.0,
            || {
                format!(
                    "min_step must be a non-negative number, got {}",
                    self.inflection.min_step
                )
            },
        )?;
        check(self.f_omit.is_finite() && self.f_omit >= 0.0, || {
            format!(
                "f_omit must be a non-negative number of Hz, got {}",
                self.f_omit
            )
        })?;
        positive("sample_rate", self.sample_rate)
    }
}

/// A validated recording: x–y, z (0 for a 2-axis recording) and time.
#[derive(Clone, Debug)]
pub struct Samples {
    pub xy: Vec<P2>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
    pub two_axis: bool,
}

/// Values this far outside [-1, 1] are rounding and are clipped; beyond it they are refused.
const RANGE_SLACK: f64 = 1e-9;

impl Samples {
    /// Checks rows of `cols` values (2 or 3) and optional times; clips rounding excess.
    pub fn new(
        xyz: &[f64],
        cols: usize,
        t: Option<&[f64]>,
        sample_rate: f64,
    ) -> Result<Self, String> {
        check(cols == 2 || cols == 3, || {
            format!("xyz must have 2 or 3 columns, got {cols}")
        })?;
        let n = xyz.len() / cols;
        check(n > 0, || "xyz has no samples".to_string())?;
        let axis = ["x", "y", "z"];
        let mut xy = Vec::with_capacity(n);
        let mut z = Vec::with_capacity(n);
        for (i, row) in xyz.chunks_exact(cols).enumerate() {
            for (c, &v) in row.iter().enumerate() {
                check(v.is_finite(), || {
                    format!("xyz row {i} is not finite: {} = {v}", axis[c])
                })?;
                check(v.abs() <= 1.0 + RANGE_SLACK, || {
                    format!("xyz row {i} is outside [-1, 1]: {} = {v}", axis[c])
                })?;
            }
            let clip = |v: f64| v.clamp(-1.0, 1.0);
            xy.push([clip(row[0]), clip(row[1])]);
            z.push(if cols == 3 { clip(row[2]) } else { 0.0 });
        }
        let t = match t {
            None => (0..n).map(|i| i as f64 / sample_rate).collect(),
            Some(t) => {
                check(t.len() == n, || {
                    format!("t has {} values but xyz has {n} rows", t.len())
                })?;
                for (i, &v) in t.iter().enumerate() {
                    check(v.is_finite(), || format!("t[{i}] is not finite: {v}"))?;
                    if i > 0 {
                        let p = t[i - 1];
                        check(v > p, || {
                            format!(
                                "t must increase: t[{i}] = {v:.6} s is not after t[{}] = {p:.6} s",
                                i - 1
                            )
                        })?;
                    }
                }
                t.to_vec()
            }
        };
        Ok(Samples {
            xy,
            z,
            t,
            two_axis: cols == 2,
        })
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Why each sample was or was not used.
#[derive(Clone, Debug)]
pub struct Omission {
    /// Inflection frequency (Hz) per sample.
    pub frequency: Vec<f64>,
    pub unstable: Vec<bool>,
    /// Stable, but with no direction (inside the x–y deadzone).
    pub in_deadzone: Vec<bool>,
}

impl Omission {
    pub fn new(s: &Samples, o: &Options) -> Self {
        let frequency = frequency_per_sample(&s.xy, &s.t, o.inflection);
        let unstable: Vec<bool> = frequency
            .iter()
            .map(|&f| o.omit_unstable && f > o.f_omit)
            .collect();
        let in_deadzone =
            s.xy.iter()
                .zip(&unstable)
                .map(|(p, &u)| !u && o.deadzone > 0.0 && p[0].hypot(p[1]) < o.deadzone)
                .collect();
        Omission {
            frequency,
            unstable,
            in_deadzone,
        }
    }

    pub fn kept(&self, i: usize) -> bool {
        !self.unstable[i] && !self.in_deadzone[i]
    }

    pub fn stable(&self, i: usize) -> bool {
        !self.unstable[i]
    }
}

/// The bias profile ξ: the person's reach and how the data supports it.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    pub n_samples: usize,
    pub n_kept: usize,
    pub n_omitted_unstable: usize,
    pub n_omitted_deadzone: usize,
    pub mean: [f64; 3],
    pub std: [f64; 3],
    pub centroid: P2,
    pub coverage: f64,
    /// R_H / R_U at REACH_ANGLES evenly spaced angles on the pooled hull.
    pub reach: Vec<f64>,
    /// (Z-, Z+) as measured, before any floor.
    pub z_reach: (f64, f64),
    pub hull: Vec<P2>,
    pub hull_weights: Vec<usize>,
    pub bin_edges: Vec<f64>,
    pub bin_hulls: Vec<Vec<P2>>,
    pub bin_weights: Vec<Vec<usize>>,
    pub fallback_bins: Vec<usize>,
    pub speed_bound: f64,
    pub gate: Gate,
}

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

/// Support of each vertex: how many kept samples lie within VERTEX_SUPPORT_RADIUS of it, for the
/// pooled hull (all kept samples) and for each bin's hull (that bin's samples). One pass over
/// the samples against a grid of the few vertices.
pub fn vertex_support(
    s: &Samples,
    kept: &[usize],
    bins: &Bins,
    pooled: &[P2],
    bin_hulls: &[Vec<P2>],
) -> (Vec<usize>, Vec<Vec<usize>>) {
    let mut hulls: Vec<&[P2]> = vec![pooled];
    hulls.extend(bin_hulls.iter().map(|h| h.as_slice()));
    let grid = VertexGrid::new(&hulls, VERTEX_SUPPORT_RADIUS);
    let mut support: Vec<Vec<usize>> = hulls.iter().map(|h| vec![0; h.len()]).collect();
    for &i in kept {
        let mut own = None;
        grid.near(s.xy[i], VERTEX_SUPPORT_RADIUS, |h, v| {
            let own = *own.get_or_insert_with(|| 1 + bins.index(s.z[i]));
            if h == 0 || h == own {
                support[h][v] += 1;
            }
        });
    }
    let pooled_support = support.remove(0);
    (pooled_support, support)
}

/// The guard's speed bound: SPEED_QUANTILE of |Δu|/Δt between consecutive kept samples.
pub fn speed_bound(s: &Samples, kept: &[usize]) -> f64 {
    let mut speeds: Vec<f64> = kept
        .windows(2)
        .map(|w| {
            let (i, j) = (w[0], w[1]);
            let d = [
                s.xy[j][0] - s.xy[i][0],
                s.xy[j][1] - s.xy[i][1],
                s.z[j] - s.z[i],
            ];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / (s.t[j] - s.t[i])
        })
        .collect();
    quantile(&mut speeds, SPEED_QUANTILE)
}

impl Profile {
    pub fn new(s: &Samples, om: &Omission, o: &Options) -> Result<Self, String> {
        let n = s.len();
        let kept: Vec<usize> = (0..n).filter(|&i| om.kept(i)).collect();
        let n_unstable = om.unstable.iter().filter(|&&u| u).count();
        let n_deadzone = om.in_deadzone.iter().filter(|&&d| d).count();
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

        // Twist reach and bins come from every stable sample, deadzone or not: twisting with
        // the stick centred is real twist reach.
        let stable_z = (0..n).filter(|&i| om.stable(i)).map(|i| s.z[i]);
        let z_lo = stable_z.clone().fold(f64::INFINITY, f64::min);
        let z_hi = stable_z.fold(f64::NEG_INFINITY, f64::max);
        let z_bins = if s.two_axis { 1 } else { o.z_bins };
        let bins = Bins {
            count: z_bins,
            z_lo,
            z_hi,
            blend: o.blend,
        };

        let per_bin = split_by_bin(s, &kept, &bins);
        let (raw_hulls, hull) = reach_hulls(&per_bin);
        let area = polygon_area(&hull);
        if area < MIN_HULL_AREA {
            return Err(too_few(format!(
                "the kept samples span an area of {area:.3e}, under {MIN_HULL_AREA:.0e}"
            )));
        }

        let mut fallback_bins = Vec::new();
        let mut bin_hulls = Vec::with_capacity(z_bins);
        for (b, (pts, h)) in per_bin.iter().zip(raw_hulls).enumerate() {
            // pts starts with the origin, which is not a sample.
            if pts.len() - 1 < o.min_bin_samples || polygon_area(&h) < MIN_HULL_AREA {
                fallback_bins.push(b);
                bin_hulls.push(hull.clone());
            } else {
                bin_hulls.push(h);
            }
        }
        let (pooled_weights, mut bin_weights) = vertex_support(s, &kept, &bins, &hull, &bin_hulls);
        for &b in &fallback_bins {
            // A fallback bin's hull is the pooled one, with the pooled support.
            bin_weights[b] = pooled_weights.clone();
        }

        let stat = |axis: usize| {
            mean_std(
                kept.iter()
                    .map(move |&i| if axis < 2 { s.xy[i][axis] } else { s.z[i] }),
            )
        };
        let (mx, sx) = stat(0);
        let (my, sy) = stat(1);
        let (mz, sz) = stat(2);

        let pooled_reach = Reach::from_hull(&hull);
        let reach = (0..REACH_ANGLES)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / REACH_ANGLES as f64;
                let d = [a.cos(), a.sin()];
                pooled_reach.distance(d) / o.gate.radius(d)
            })
            .collect();

        Ok(Profile {
            n_samples: n,
            n_kept: kept.len(),
            n_omitted_unstable: n_unstable,
            n_omitted_deadzone: n_deadzone,
            mean: [mx, my, mz],
            std: [sx, sy, sz],
            centroid: polygon_centroid(&hull),
            coverage: area / o.gate.area(),
            reach,
            z_reach: (-z_lo, z_hi),
            hull,
            hull_weights: pooled_weights,
            bin_edges: bins.edges(),
            bin_hulls,
            bin_weights,
            fallback_bins,
            speed_bound: speed_bound(s, &kept),
            gate: o.gate,
        })
    }
}

/// Computes the bias profile of a recording.
pub fn profile(s: &Samples, o: &Options) -> Result<Profile, String> {
    o.validate()?;
    Profile::new(s, &Omission::new(s, o), o)
}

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

/// The whole build: a profile and the map made from it.
pub fn build(s: &Samples, o: &Options) -> Result<(Profile, MapModel), String> {
    let p = profile(s, o)?;
    let m = map_from_hulls(p.bin_hulls.clone(), p.z_reach, o, s.two_axis);
    Ok((p, m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slow sweep over an ellipse of radii (0.6, 0.4), with twist over [-0.3, 0.5].
    fn sweep(n: usize) -> (Vec<f64>, Vec<f64>) {
        let mut xyz = Vec::with_capacity(3 * n);
        let mut t = Vec::with_capacity(n);
        for i in 0..n {
            let s = i as f64 / 60.0;
            let r = 0.5 + 0.5 * (0.37 * s).sin().abs();
            xyz.extend_from_slice(&[
                0.6 * r * (0.8 * s).cos(),
                0.4 * r * (0.8 * s).sin(),
                0.1 + 0.4 * (0.23 * s).sin(),
            ]);
            t.push(s);
        }
        (xyz, t)
    }

    #[test]
    fn validation_names_row_and_axis() {
        let err = Samples::new(&[0.0, 0.0, 0.0, 0.2, f64::NAN, 0.0], 3, None, 60.0).unwrap_err();
        assert!(err.contains("row 1") && err.contains("y"), "{err}");
        let err = Samples::new(&[0.0, 0.0, 1.5], 3, None, 60.0).unwrap_err();
        assert!(
            err.contains("outside [-1, 1]") && err.contains("z = 1.5"),
            "{err}"
        );
        let err = Samples::new(&[0.0; 6], 3, Some(&[0.0, 0.0]), 60.0).unwrap_err();
        assert!(err.contains("t[1]") && err.contains("t[0]"), "{err}");
        // Rounding excess is clipped, not refused.
        let s = Samples::new(&[1.0 + 1e-12, 0.0, 0.0], 3, None, 60.0).unwrap();
        assert_eq!(s.xy[0][0], 1.0);
    }

    #[test]
    fn options_outside_their_range_are_refused() {
        let bad = [
            Options {
                resolution: 1,
                ..Options::default()
            },
            Options {
                z_bins: 0,
                ..Options::default()
            },
            Options {
                max_gain: Some(0.5),
                ..Options::default()
            },
            Options {
                blend: 1.5,
                ..Options::default()
            },
            Options {
                gamma: 0.0,
                ..Options::default()
            },
            Options {
                deadzone: 1.0,
                ..Options::default()
            },
            Options {
                resolution: 4096,
                z_bins: 256,
                ..Options::default()
            },
        ];
        for o in bad {
            assert!(o.validate().is_err(), "{o:?}");
        }
        assert!(Options::default().validate().is_ok());
    }

    #[test]
    fn build_of_a_sweep_stretches_the_reach_to_the_gate() {
        let (xyz, t) = sweep(6000);
        let s = Samples::new(&xyz, 3, Some(&t), 60.0).unwrap();
        let (p, m) = build(
            &s,
            &Options {
                max_gain: None,
                lookup: Lookup::Exact,
                ..Options::default()
            },
        )
        .unwrap();
        assert_eq!(p.n_kept, 6000);
        assert!(
            p.coverage > 0.1 && p.coverage < 0.25,
            "coverage {}",
            p.coverage
        );
        assert!(p.fallback_bins.is_empty());
        // The far end of the pooled reach along +x lands on the gate boundary in its bin.
        let b = m.bins.index(0.1);
        let rx = m.reach(b).distance([1.0, 0.0]);
        let out = m.apply([rx, 0.0, 0.1]);
        assert!((out[0] - 1.0).abs() < 1e-9, "{out:?}");
        assert_eq!(m.apply([0.0, 0.0, 0.0]), [0.0, 0.0, 0.0]);
        assert_eq!(m.apply([f64::NAN, 0.0, 0.0]), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn batch_lookup_split_across_threads_equals_one_sample_at_a_time() {
        let (xyz, t) = sweep(4000);
        let s = Samples::new(&xyz, 3, Some(&t), 60.0).unwrap();
        for lookup in [Lookup::Nearest, Lookup::Bilinear, Lookup::Exact] {
            let (_, m) = build(
                &s,
                &Options {
                    lookup,
                    blend: 0.5,
                    ..Options::default()
                },
            )
            .unwrap();
            let rows: Vec<f64> = (0..3 * 100_003)
                .map(|i| ((i as f64 * 0.618_033_988_7) % 2.2) - 1.1)
                .collect();
            let mut out = vec![0.0; rows.len()];
            m.apply_rows(&rows, 3, &mut out);
            for (r, o) in rows.chunks_exact(3).zip(out.chunks_exact(3)) {
                assert_eq!(m.apply([r[0], r[1], r[2]]), [o[0], o[1], o[2]]);
            }
        }
    }

    #[test]
    fn too_few_samples_says_how_many_were_kept_and_why() {
        let err = build(
            &Samples::new(&[0.1, 0.1, 0.0, 0.2, 0.1, 0.0], 3, None, 60.0).unwrap(),
            &Options::default(),
        )
        .unwrap_err();
        assert!(err.contains("2 of 2 samples kept"), "{err}");
        let line: Vec<f64> = (0..100)
            .flat_map(|i| [i as f64 / 200.0, 0.0, 0.0])
            .collect();
        let err = build(
            &Samples::new(&line, 3, None, 60.0).unwrap(),
            &Options::default(),
        )
        .unwrap_err();
        assert!(err.contains("area"), "{err}");
    }

    #[test]
    fn deadzone_samples_count_for_twist_but_not_for_hulls() {
        let (mut xyz, t) = sweep(3000);
        // A pure twist to 0.9 with the stick centred.
        xyz[3 * 1500] = 0.0;
        xyz[3 * 1500 + 1] = 0.0;
        xyz[3 * 1500 + 2] = 0.9;
        let s = Samples::new(&xyz, 3, Some(&t), 60.0).unwrap();
        let o = Options {
            deadzone: 0.05,
            omit_unstable: false,
            ..Options::default()
        };
        let p = profile(&s, &o).unwrap();
        assert_eq!(p.z_reach.1, 0.9);
        assert!(p.n_omitted_deadzone >= 1);
    }
}
