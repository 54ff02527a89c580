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
            _ => Err(format!("lookup must be \"nearest\", \"bilinear\" or \"exact\", got {name:?}")),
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

/// Centre of cell i of m over [-1, 1].
#[inline]
pub fn cell_centre(i: usize, m: usize) -> f64 {
    -1.0 + (i as f64 + 0.5) * 2.0 / m as f64
}

impl Tables {
    /// Fills every cell of every bin: `phi(centre, out)` writes the cell's value for each bin
    /// into `out` (one entry per bin), so work that depends only on the cell is done once.
    /// Cells are independent, so contiguous runs of ix go to separate threads.
    pub fn fill(resolution: usize, bins: usize, phi: impl Fn(P2, &mut [P2]) + Sync) -> Self {
        let m = resolution;
        let centres: Vec<f64> = (0..m).map(|i| cell_centre(i, m)).collect();
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(m.div_ceil(16)).max(1);
        let per_thread = m.div_ceil(threads);
        // Each thread fills columns ix in [first, first + count) for every bin, in its own buffer
        // laid out [ix][iy][bin]; the buffers are then scattered into [bin][ix][iy] order.
        let fill_columns = |first: usize, count: usize| -> Vec<P2> {
            let mut buf = vec![[0.0; 2]; count * m * bins];
            for (k, cells) in buf.chunks_exact_mut(m * bins).enumerate() {
                let x = centres[first + k];
                for (iy, out) in cells.chunks_exact_mut(bins).enumerate() {
                    phi([x, centres[iy]], out);
                }
            }
            buf
        };
        let parts: Vec<(usize, Vec<P2>)> = if threads == 1 {
            vec![(0, fill_columns(0, m))]
        } else {
            std::thread::scope(|scope| {
                let handles: Vec<_> = (0..threads)
                    .map(|t| (t * per_thread, per_thread.min(m.saturating_sub(t * per_thread))))
                    .filter(|&(_, count)| count > 0)
                    .map(|(first, count)| (first, scope.spawn(move || fill_columns(first, count))))
                    .collect();
                handles.into_iter().map(|(first, h)| (first, h.join().expect("table thread"))).collect()
            })
        };
        let mut values = vec![0.0; bins * m * m * 2];
        for (first, buf) in parts {
            for (k, cells) in buf.chunks_exact(m * bins).enumerate() {
                let ix = first + k;
                for (iy, per_bin) in cells.chunks_exact(bins).enumerate() {
                    for (b, v) in per_bin.iter().enumerate() {
                        let at = ((b * m + ix) * m + iy) * 2;
                        values[at] = v[0];
                        values[at + 1] = v[1];
                    }
                }
            }
        }
        Tables { resolution, bins, values }
    }

    #[inline]
    fn at(&self, bin: usize, ix: usize, iy: usize) -> P2 {
        let m = self.resolution;
        let k = ((bin * m + ix) * m + iy) * 2;
        [self.values[k], self.values[k + 1]]
    }

    /// The cell that holds coordinate v in [-1, 1].
    #[inline]
    fn cell_index(&self, v: f64) -> usize {
        let m = self.resolution;
        let k = ((v + 1.0) / 2.0 * m as f64).floor();
        (k.max(0.0) as usize).min(m - 1)
    }

    #[inline]
    pub fn nearest(&self, bin: usize, u: P2) -> P2 {
        self.at(bin, self.cell_index(u[0]), self.cell_index(u[1]))
    }

    /// Lower neighbouring centre and the fraction towards the next one (held at the edges).
    #[inline]
    fn between_centres(&self, v: f64) -> (usize, f64) {
        let m = self.resolution;
        let p = (v + 1.0) / 2.0 * m as f64 - 0.5;
        let i0 = (p.floor().max(0.0) as usize).min(m - 2);
        (i0, (p - i0 as f64).clamp(0.0, 1.0))
    }

    #[inline]
    pub fn bilinear(&self, bin: usize, u: P2) -> P2 {
        let (i, fx) = self.between_centres(u[0]);
        let (j, fy) = self.between_centres(u[1]);
        let (a, b, c, d) = (self.at(bin, i, j), self.at(bin, i + 1, j), self.at(bin, i, j + 1), self.at(bin, i + 1, j + 1));
        let mix = |k: usize| {
            (1.0 - fx) * (1.0 - fy) * a[k] + fx * (1.0 - fy) * b[k] + (1.0 - fx) * fy * c[k] + fx * fy * d[k]
        };
        [mix(0), mix(1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let t = linear_table(8);
        let v = t.bilinear(1, [0.3, -0.4]);
        assert!((v[0] - 1.3).abs() < 1e-12 && (v[1] + 0.8).abs() < 1e-12);
        // Beyond the outer centres it holds the edge value.
        let edge = t.bilinear(0, [1.0, 0.0]);
        assert!((edge[0] - cell_centre(7, 8)).abs() < 1e-12);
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
