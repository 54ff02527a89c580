//! Build options and their validation: every option with its default, and the limits that keep
//! a build sensible.

use super::reach::ReachModel;
use crate::inflection::InflectionParams;
use crate::mapping::Twist;
use crate::radial::Gate;
use crate::table::Lookup;

/// Every build option, with their defaults.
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
    pub reach: ReachModel,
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
            reach: ReachModel::Hull,
        }
    }
}

/// Largest table side and bin count accepted: beyond these a table no longer fits in memory
/// sensibly, which is a typo rather than a wish.
pub const MAX_RESOLUTION: usize = 4096;
pub const MAX_Z_BINS: usize = 256;
/// Largest table in cells (z_bins × resolution²): 256 MiB of values.
pub const MAX_TABLE_CELLS: usize = 1 << 24;
/// Largest min_bin_samples accepted (more than any recording holds).
pub const MAX_MIN_BIN_SAMPLES: usize = 1_000_000_000;

/// `Err(msg())` unless `ok`: the shape of every validation check.
pub(crate) fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), String> {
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
        self.inflection.validate()?;
        check(self.min_bin_samples <= MAX_MIN_BIN_SAMPLES, || {
            format!(
                "min_bin_samples must be between 0 and {MAX_MIN_BIN_SAMPLES}, got {}",
                self.min_bin_samples
            )
        })?;
        check(self.f_omit.is_finite() && self.f_omit >= 0.0, || {
            format!(
                "f_omit must be a non-negative number of Hz, got {}",
                self.f_omit
            )
        })?;
        positive("sample_rate", self.sample_rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
