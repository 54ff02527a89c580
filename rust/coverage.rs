//! Live polar coverage while a recording is made: how far the stick has gone in each direction
//! sector, per twist bin, so a calibration screen can show the reach growing and what is still
//! unvisited.
//!
//! Samples land in fine twist cells over [-1, 1] (the twist bins are only known once the
//! recording's twist range is, and that range grows while recording); a bin's reach in a sector
//! is the largest over the cells whose centre falls in the bin. This is a display of the data
//! seen so far (a star-shaped outline around neutral), not the reach model a build makes.

use crate::radial::Gate;

/// Direction sectors around neutral (5° each).
pub const SECTORS: usize = 72;
/// Twist cells over [-1, 1].
pub const Z_CELLS: usize = 40;

/// The largest radius seen per (twist cell, direction sector).
#[derive(Clone, Debug)]
pub struct PolarCoverage {
    reach: Vec<f64>,
    z_lo: f64,
    z_hi: f64,
    samples: usize,
}

impl Default for PolarCoverage {
    fn default() -> Self {
        Self::new()
    }
}

/// The sector of direction (x, y): sector k spans angles [k, k + 1) · 360° / SECTORS.
pub fn sector_of(x: f64, y: f64, sectors: usize) -> usize {
    let a = y.atan2(x).rem_euclid(std::f64::consts::TAU);
    ((a / std::f64::consts::TAU * sectors as f64) as usize).min(sectors - 1)
}

fn cell_of(z: f64) -> usize {
    (((z + 1.0) / 2.0 * Z_CELLS as f64) as usize).min(Z_CELLS - 1)
}

impl PolarCoverage {
    pub fn new() -> Self {
        PolarCoverage {
            reach: vec![0.0; Z_CELLS * SECTORS],
            z_lo: f64::INFINITY,
            z_hi: f64::NEG_INFINITY,
            samples: 0,
        }
    }

    /// Adds one sample (clipped to [-1, 1]); a non-finite one is ignored.
    pub fn add(&mut self, u: [f64; 3]) {
        if !u.iter().all(|v| v.is_finite()) {
            return;
        }
        let [x, y, z] = u.map(|v| v.clamp(-1.0, 1.0));
        self.samples += 1;
        self.z_lo = self.z_lo.min(z);
        self.z_hi = self.z_hi.max(z);
        let r = x.hypot(y);
        if r > 0.0 {
            let i = cell_of(z) * SECTORS + sector_of(x, y, SECTORS);
            self.reach[i] = self.reach[i].max(r);
        }
    }

    pub fn samples(&self) -> usize {
        self.samples
    }

    /// (min, max) twist seen, None before the first sample.
    pub fn z_range(&self) -> Option<(f64, f64)> {
        (self.samples > 0).then_some((self.z_lo, self.z_hi))
    }

    /// Per twist bin (`z_bins` equal bins over the twist range seen), the reach ratio
    /// R / R_U(θ) per sector (at the sector's middle direction), in [0, 1].
    pub fn bins(&self, z_bins: usize, gate: Gate) -> Vec<Vec<f64>> {
        let z_bins = z_bins.max(1);
        let mut out = vec![vec![0.0; SECTORS]; z_bins];
        let Some((lo, hi)) = self.z_range() else {
            return out;
        };
        let w = (hi - lo) / z_bins as f64;
        for c in 0..Z_CELLS {
            let centre = -1.0 + (c as f64 + 0.5) * 2.0 / Z_CELLS as f64;
            let b = if w > 0.0 {
                (((centre.clamp(lo, hi) - lo) / w) as usize).min(z_bins - 1)
            } else {
                0
            };
            let cell = &self.reach[c * SECTORS..(c + 1) * SECTORS];
            for (o, &r) in out[b].iter_mut().zip(cell) {
                *o = o.max(r);
            }
        }
        for row in &mut out {
            for (k, r) in row.iter_mut().enumerate() {
                let a = (k as f64 + 0.5) * std::f64::consts::TAU / SECTORS as f64;
                *r = (*r / gate.radius([a.cos(), a.sin()])).min(1.0);
            }
        }
        out
    }

    /// Area of each bin's outline (sector wedges of radius R) as a fraction of the gate's area.
    pub fn coverage(&self, z_bins: usize, gate: Gate) -> Vec<f64> {
        let wedge = std::f64::consts::TAU / SECTORS as f64;
        self.bins(z_bins, gate)
            .iter()
            .map(|row| {
                let area: f64 = row
                    .iter()
                    .enumerate()
                    .map(|(k, ratio)| {
                        let a = (k as f64 + 0.5) * wedge;
                        let r = ratio * gate.radius([a.cos(), a.sin()]);
                        0.5 * r * r * wedge
                    })
                    .sum();
                area / gate.area()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sectors_go_counter_clockwise_from_plus_x() {
        assert_eq!(sector_of(1.0, 0.0, 8), 0);
        assert_eq!(sector_of(1.0, 1.0, 8), 1);
        assert_eq!(sector_of(0.0, 1.0, 8), 2);
        assert_eq!(sector_of(-1.0, -1e-9, 8), 4);
        assert_eq!(sector_of(-1.0, 1e-12, 8), 3);
        assert_eq!(sector_of(1.0, -1e-9, 8), 7);
    }

    #[test]
    fn reach_is_the_largest_radius_per_sector_and_bin() {
        let mut c = PolarCoverage::new();
        c.add([0.5, 0.0, -0.5]);
        c.add([0.3, 0.0, -0.5]);
        c.add([0.0, 0.8, 0.5]);
        let gate = Gate::Circle;
        let bins = c.bins(2, gate);
        assert_eq!(bins[0][0], 0.5);
        assert_eq!(bins[0][SECTORS / 4], 0.0);
        assert_eq!(bins[1][SECTORS / 4], 0.8);
        let pooled = c.bins(1, gate);
        assert_eq!(pooled[0][0], 0.5);
        assert_eq!(pooled[0][SECTORS / 4], 0.8);
        assert_eq!(c.z_range(), Some((-0.5, 0.5)));
    }

    #[test]
    fn full_reach_on_a_circle_covers_the_circle() {
        let mut c = PolarCoverage::new();
        for k in 0..SECTORS {
            let a = (k as f64 + 0.5) * std::f64::consts::TAU / SECTORS as f64;
            c.add([a.cos(), a.sin(), 0.0]);
        }
        let cov = c.coverage(1, Gate::Circle)[0];
        // Wedges of the unit radius: the area of the circle exactly.
        assert!((cov - 1.0).abs() < 1e-12, "{cov}");
    }

    #[test]
    fn non_finite_samples_are_ignored_and_values_clipped() {
        let mut c = PolarCoverage::new();
        c.add([f64::NAN, 0.0, 0.0]);
        assert_eq!(c.samples(), 0);
        assert_eq!(c.z_range(), None);
        c.add([3.0, 0.0, 2.0]);
        assert_eq!(c.z_range(), Some((1.0, 1.0)));
        // Sector 0's middle direction is 2.5°, where the square gate is 1 / cos(2.5°) away.
        let mid = (2.5f64).to_radians();
        assert!((c.bins(1, Gate::Square)[0][0] - mid.cos()).abs() < 1e-12);
    }
}
