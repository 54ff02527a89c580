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

    /// Rows that reach every case of a batch: a short last block, the centre, the deadzone,
    /// bin edges, values past the range, signed zeros and every kind of non-finite value.
    fn hostile_rows(cols: usize, n: usize) -> Vec<f64> {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e300,
            -1e300,
            0.05,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE / 4.0,
        ];
        let mut rows: Vec<f64> = (0..cols * n)
            .map(|i| {
                if i % 7 == 3 {
                    special[(i / 7) % special.len()]
                } else {
                    ((i as f64 * 0.618_033_988_7) % 2.4) - 1.2
                }
            })
            .collect();
        // Inputs so near the centre that |u|² underflows (a ray by hypot), in the last rows.
        let near = [
            [1e-160, 1e-160],
            [-3e-170, 2e-155],
            [f64::MIN_POSITIVE / 4.0, 0.0],
        ];
        for (row, xy) in rows.chunks_exact_mut(cols).rev().zip(near) {
            row[..2].copy_from_slice(&xy);
        }
        rows
    }

    #[test]
    fn every_batch_form_equals_one_sample_at_a_time_bit_for_bit() {
        // A batch picks its loop by column count, deadzone and blend (and by the processor);
        // one sample always takes the general form. They must agree to the bit, signed zeros
        // included, for every form and lookup.
        let (xyz3, t) = sweep(3000);
        let xy: Vec<f64> = xyz3.chunks_exact(3).flat_map(|r| [r[0], r[1]]).collect();
        for (cols, xyz) in [(3, &xyz3), (2, &xy)] {
            let s = Samples::new(xyz, cols, Some(&t), 60.0).unwrap();
            for lookup in [Lookup::Nearest, Lookup::Bilinear, Lookup::Exact] {
                for (deadzone, blend) in [(0.0, 0.0), (0.1, 0.0), (0.0, 0.5), (0.1, 0.5)] {
                    let o = Options {
                        lookup,
                        deadzone,
                        twist_deadzone: deadzone,
                        blend,
                        ..Options::default()
                    };
                    let (_, m) = build(&s, &o).unwrap();
                    for n in [0, 1, 63, 64, 65, 1000] {
                        let rows = hostile_rows(cols, n);
                        let mut out = vec![f64::NAN; rows.len()];
                        m.apply_rows(&rows, cols, &mut out);
                        for (r, o) in rows.chunks_exact(cols).zip(out.chunks_exact(cols)) {
                            let z = if cols == 3 { r[2] } else { 0.0 };
                            let one = m.apply([r[0], r[1], z]);
                            let bits =
                                |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                            assert_eq!(
                                bits(&one[..cols]),
                                bits(o),
                                "{lookup:?} cols {cols} deadzone {deadzone} blend {blend} row {r:?}"
                            );
                        }
                    }
                }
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
