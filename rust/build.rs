//! The build pipeline, one module a stage: `options` and `samples` (validation) → `omission` →
//! `profile` (the bias profile ξ) → `reach` (the reach model per twist bin) → `assembly` (the
//! map φ). This module only runs the stages in order.

mod assembly;
mod omission;
mod options;
mod profile;
mod reach;
mod samples;

pub use assembly::map_from_hulls;
pub use omission::Omission;
pub use options::{Options, MAX_RESOLUTION, MAX_TABLE_CELLS, MAX_Z_BINS};
pub use profile::{
    checked_speed_bound, reach_ratios, vertex_support, Profile, REACH_ANGLES, SPEED_QUANTILE,
};
pub use reach::{
    bin_reach, reach_hulls, robust_hull, split_by_bin, support, BinReach, ReachModel, Tracks,
    MIN_HULL_AREA, ROBUST_MIN_SUPPORT, VERTEX_SUPPORT_RADIUS,
};
pub use samples::Samples;

use crate::mapping::MapModel;

/// Computes the bias profile of a recording.
pub fn profile(s: &Samples, o: &Options) -> Result<Profile, String> {
    o.validate()?;
    Profile::new(s, &Omission::new(s, o), o)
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
    use crate::table::Lookup;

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
