//! Discrete tables of φ at cell centres (the paper's m × m grid per twist bin), and lookups.

use crate::hull::P2;

/// How an input is turned into a map value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// The value of the cell that holds the input (the paper).
    Nearest,
    /// Bilinear interpolation between cell centres: no steps.
    Bilinear,
    /// φ evaluated directly, no table.
    Exact,
}

impl Lookup {
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "nearest" => Ok(Lookup::Nearest),
            "bilinear" => Ok(Lookup::Bilinear),
            "exact" => Ok(Lookup::Exact),
            _ => Err(format!(
                "lookup must be \"nearest\", \"bilinear\" or \"exact\", got {name:?}"
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Lookup::Nearest => "nearest",
            Lookup::Bilinear => "bilinear",
            Lookup::Exact => "exact",
        }
    }
}

/// Per-bin tables, flat in [bin][ix][iy][component] order.
#[derive(Clone, Debug, PartialEq)]
pub struct Tables {
    pub resolution: usize,
    pub bins: usize,
    pub values: Vec<f64>,
}

/// Clips a finite v to [lo, hi] with one max and one min (`f64::clamp` also checks on every
/// call that lo <= hi). A NaN comes out as lo.
#[inline(always)]
pub(crate) fn clip(v: f64, lo: f64, hi: f64) -> f64 {
    let v = if v > lo { v } else { lo };
    if v < hi {
        v
    } else {
        hi
    }
}

/// ⌊p⌋ as an index below n (n ≥ 1): p is clipped to [0, n] first (a NaN to 0), where
/// truncation is floor and the conversion needs none of the range checks of `as`, so a loop
/// of these vectorises.
#[inline(always)]
pub(crate) fn index_below(p: f64, n: u32) -> u32 {
    let p = clip(p, 0.0, n.min(1 << 30) as f64);
    // SAFETY: p is finite and within [0, 2^30], so it fits in an i32.
    let k = unsafe { p.to_int_unchecked::<i32>() } as u32;
    k.min(n - 1)
}

/// Centre of cell i of m over [-1, 1].
#[inline]
pub fn cell_centre(i: usize, m: usize) -> f64 {
    -1.0 + (i as f64 + 0.5) * 2.0 / m as f64
}

impl Tables {
    /// Fills every cell of every bin: `phi(centre, out)` writes the cell's value for each bin
    /// into `out` (one entry per bin). A cell at a time, for the tests of the lookups; maps fill
    /// their tables with `fill_columns`.
    #[cfg(test)]
    pub fn fill(resolution: usize, bins: usize, phi: impl Fn(P2, &mut [P2]) + Sync) -> Self {
        Self::fill_columns(resolution, bins, |x, ys, columns| {
            let mut cell = vec![[0.0; 2]; bins];
            for (iy, &y) in ys.iter().enumerate() {
                phi([x, y], &mut cell);
                for (column, v) in columns.iter_mut().zip(&cell) {
                    column[2 * iy..2 * iy + 2].copy_from_slice(v);
                }
            }
        })
    }

    /// Fills the tables a column of cells at a time: `column(x, ys, columns)` writes the value
    /// of cell (x, ys[i]) in bin b to `columns[b][2i..2i + 2]`, so work that a whole column or
    /// a whole cell shares is done once. Columns are independent: each thread takes a run of
    /// them and writes its part of every bin's table in place.
    pub fn fill_columns(
        resolution: usize,
        bins: usize,
        column: impl Fn(f64, &[f64], &mut [&mut [f64]]) + Sync,
    ) -> Self {
        let m = resolution;
        let centres: Vec<f64> = (0..m).map(|i| cell_centre(i, m)).collect();
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(m.div_ceil(16))
            .max(1);
        let per_thread = m.div_ceil(threads);
        let mut values = vec![0.0; bins * m * m * 2];
        // parts[t][b]: thread t's columns of bin b's table.
        let mut parts: Vec<Vec<&mut [f64]>> =
            (0..threads).map(|_| Vec::with_capacity(bins)).collect();
        for table in values.chunks_mut(m * m * 2) {
            for (t, columns) in table.chunks_mut(per_thread * m * 2).enumerate() {
                parts[t].push(columns);
            }
        }
        let fill_part = |first: usize, mut part: Vec<&mut [f64]>| {
            let count = part.first().map_or(0, |p| p.len() / (m * 2));
            let mut columns: Vec<&mut [f64]> = Vec::with_capacity(bins);
            for k in 0..count {
                // Each bin's next column is split off the front of what is left of its part.
                columns.clear();
                for rest in part.iter_mut() {
                    let (next, after) = std::mem::take(rest).split_at_mut(m * 2);
                    columns.push(next);
                    *rest = after;
                }
                column(centres[first + k], &centres, &mut columns);
            }
        };
        if threads == 1 {
            parts.into_iter().for_each(|part| fill_part(0, part));
        } else {
            std::thread::scope(|scope| {
                for (t, part) in parts.into_iter().enumerate() {
                    let fill_part = &fill_part;
                    scope.spawn(move || fill_part(t * per_thread, part));
                }
            });
        }
        Tables {
            resolution,
            bins,
            values,
        }
    }

    #[inline]
    fn offset(&self, bin: usize, ix: usize, iy: usize) -> usize {
        let m = self.resolution;
        ((bin * m + ix) * m + iy) * 2
    }

    #[cfg(test)]
    fn at(&self, bin: usize, ix: usize, iy: usize) -> P2 {
        self.value(self.offset(bin, ix, iy))
    }

    /// The value stored at `offset` (an offset from `nearest_at` or a `Corners`).
    #[inline]
    pub fn value(&self, offset: usize) -> P2 {
        [self.values[offset], self.values[offset + 1]]
    }

    /// The cell that holds coordinate v in [-1, 1].
    #[inline]
    fn cell_index(&self, v: f64) -> u32 {
        let m = self.resolution as u32;
        index_below((v + 1.0) / 2.0 * m as f64, m)
    }

    /// Where the nearest lookup of u reads: the offset of the cell that holds it. Lookups are
    /// split into finding the cells and reading them so that a batch can find a whole run of
    /// cells first and then read them with many memory loads in flight.
    #[inline]
    pub fn nearest_at(&self, bin: usize, u: P2) -> usize {
        self.offset(
            bin,
            self.cell_index(u[0]) as usize,
            self.cell_index(u[1]) as usize,
        )
    }

    /// `nearest_at` / 2 in 32-bit arithmetic, which vectorises; for tables of fewer than 2³¹
    /// values (`offsets_fit_i32`), where it cannot overflow.
    #[inline(always)]
    pub fn nearest_cell(&self, bin: usize, u: P2) -> u32 {
        let m = self.resolution as u32;
        (bin as u32 * m + self.cell_index(u[0])) * m + self.cell_index(u[1])
    }

    /// Whether every offset fits in an i32, as `nearest_cell` needs.
    pub fn offsets_fit_i32(&self) -> bool {
        self.values.len() <= i32::MAX as usize
    }

    #[inline]
    pub fn nearest(&self, bin: usize, u: P2) -> P2 {
        self.value(self.nearest_at(bin, u))
    }

    /// Lower neighbouring centre and the fraction towards the next one (held at the edges).
    #[inline]
    fn between_centres(&self, v: f64) -> (usize, f64) {
        let m = self.resolution;
        let p = (v + 1.0) / 2.0 * m as f64 - 0.5;
        let i0 = index_below(p, m as u32 - 1);
        (i0 as usize, clip(p - i0 as f64, 0.0, 1.0))
    }

    /// Where the bilinear lookup of u reads: the lower corner and the fractions.
    #[inline]
    pub fn bilinear_at(&self, bin: usize, u: P2) -> Corners {
        let (i, fx) = self.between_centres(u[0]);
        let (j, fy) = self.between_centres(u[1]);
        Corners {
            offset: self.offset(bin, i, j),
            fx,
            fy,
        }
    }

    /// The bilinear mix of the four cells around `c`.
    #[inline(always)]
    pub fn bilinear_value(&self, c: Corners) -> P2 {
        // Two runs of two cells, at ix and at the next ix: two bounds checks, not eight.
        let row = 2 * self.resolution;
        let lower = &self.values[c.offset..c.offset + 4];
        let upper = &self.values[c.offset + row..c.offset + row + 4];
        let (fx, fy) = (c.fx, c.fy);
        // A convex combination of values in [-1, 1], but its rounding can land one ulp past 1.
        let mix = |k: usize| {
            let v = (1.0 - fx) * (1.0 - fy) * lower[k]
                + fx * (1.0 - fy) * upper[k]
                + (1.0 - fx) * fy * lower[2 + k]
                + fx * fy * upper[2 + k];
            clip(v, -1.0, 1.0)
        };
        [mix(0), mix(1)]
    }

    #[inline]
    pub fn bilinear(&self, bin: usize, u: P2) -> P2 {
        self.bilinear_value(self.bilinear_at(bin, u))
    }
}

/// The four cells a bilinear lookup mixes: the offset of the lower one and the fractions
/// towards the next cell centre in x and y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Corners {
    pub offset: usize,
    pub fx: f64,
    pub fy: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_below_is_floor_held_to_its_range() {
        for (p, n, want) in [
            (0.0, 5, 0),
            (0.999_999, 5, 0),
            (1.0, 5, 1),
            (4.5, 5, 4),
            (5.0, 5, 4),
            (7.0, 5, 4),
            (-0.5, 5, 0),
            (-0.0, 5, 0),
            (f64::NAN, 5, 0),
            (f64::INFINITY, 5, 4),
            (f64::NEG_INFINITY, 5, 0),
            (1e300, 4096, 4095),
            (0.7, 1, 0),
            (3e9, u32::MAX, 1 << 30),
        ] {
            assert_eq!(index_below(p, n), want, "p {p} n {n}");
        }
        // Against floor and a clamp over a sweep, ties at every integer included.
        for i in 0..=4000 {
            let p = i as f64 / 100.0 - 5.0;
            let want = (p.floor().max(0.0) as u32).min(29);
            assert_eq!(index_below(p, 30), want, "p {p}");
        }
    }

    fn linear_table(m: usize) -> Tables {
        Tables::fill(m, 2, |u, out| {
            for (b, o) in out.iter_mut().enumerate() {
                *o = [u[0] + b as f64, 2.0 * u[1]];
            }
        })
    }

    #[test]
    fn cell_centres_are_evenly_spaced_inside_the_square() {
        assert!((cell_centre(0, 4) + 0.75).abs() < 1e-15);
        assert!((cell_centre(3, 4) - 0.75).abs() < 1e-15);
    }

    #[test]
    fn nearest_returns_the_value_of_the_holding_cell() {
        let t = linear_table(4);
        assert_eq!(t.nearest(0, [0.1, -0.6]), [0.25, -1.5]);
        assert_eq!(t.nearest(1, [1.0, 1.0]), [1.75, 1.5]);
        assert_eq!(t.nearest(0, [-1.0, -1.0]), [-0.75, -1.5]);
    }

    #[test]
    fn bilinear_reproduces_a_linear_function_between_centres() {
        // Values inside [-1, 1], as every map's are.
        let t = Tables::fill(8, 2, |u, out| {
            for (b, o) in out.iter_mut().enumerate() {
                *o = [0.5 * u[0] + 0.25 * b as f64, 0.5 * u[1]];
            }
        });
        let v = t.bilinear(1, [0.3, -0.4]);
        assert!((v[0] - 0.4).abs() < 1e-12 && (v[1] + 0.2).abs() < 1e-12);
        // Beyond the outer centres it holds the edge value.
        let edge = t.bilinear(0, [1.0, 0.0]);
        assert!((edge[0] - 0.5 * cell_centre(7, 8)).abs() < 1e-12);
    }

    #[test]
    fn bilinear_never_rounds_past_the_unit_interval() {
        // The four cells and fractions of a reported case (a 161-cell map near y = -1): a
        // convex mix of -1, -1, -0.9999999999999999 and -1 that rounded to -1.0000000000000002.
        let t = Tables {
            resolution: 2,
            bins: 1,
            values: vec![
                0.5125,
                -1.0,
                0.5189873417721519,
                -0.9999999999999999,
                0.525,
                -1.0,
                0.5316455696202532,
                -1.0,
            ],
        };
        let v = t.bilinear(
            0,
            [
                0.984_389_280_214_585_9 - 0.5,
                0.004_603_769_023_665_882 - 0.5,
            ],
        );
        assert!(v[1] >= -1.0, "{v:?}");
    }

    #[test]
    fn every_cell_of_every_bin_is_filled_whatever_the_thread_split() {
        for m in [2, 3, 17, 33, 160] {
            let t = Tables::fill(m, 3, |u, out| {
                for (b, o) in out.iter_mut().enumerate() {
                    *o = [u[0] * 10.0 + b as f64, u[1]];
                }
            });
            for b in 0..3 {
                for ix in 0..m {
                    for iy in 0..m {
                        assert_eq!(
                            t.at(b, ix, iy),
                            [cell_centre(ix, m) * 10.0 + b as f64, cell_centre(iy, m)]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn layout_is_bin_ix_iy_component() {
        let t = linear_table(3);
        let m = 3;
        let k = ((m + 2) * m + 1) * 2; // bin 1, ix 2, iy 1
        assert_eq!(t.values[k], cell_centre(2, 3) + 1.0);
        assert_eq!(t.values[k + 1], 2.0 * cell_centre(1, 3));
    }
}
