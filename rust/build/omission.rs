//! Omission: which samples a build leaves out (unstable by inflection frequency, or inside the
//! x–y deadzone), and why.

use super::options::Options;
use super::samples::Samples;
use crate::inflection::frequency_per_sample;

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
