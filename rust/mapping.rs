//! The map φ: per twist bin, stretch the reach hull onto the gate; twist by its own reach; blend
//! between neighbouring bins; look up through tables or evaluate exactly.

use crate::hull::P2;
use crate::parallel::map_by_size;
use crate::radial::{pseudo_angle, Gate, Reach};
use crate::table::{clip, index_below, Corners, Lookup, Tables};

/// How the twist axis is mapped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Twist {
    Stretch,
    Keep,
}

impl Twist {
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "stretch" => Ok(Twist::Stretch),
            "keep" => Ok(Twist::Keep),
            _ => Err(format!(
                "twist must be \"stretch\" or \"keep\", got {name:?}"
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Twist::Stretch => "stretch",
            Twist::Keep => "keep",
        }
    }
}

/// The response curve shared by every bin: deadzone, gain cap, anti-deadzone and gamma.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curve {
    pub gate: Gate,
    pub deadzone: f64,
    pub max_gain: Option<f64>,
    pub gamma: f64,
    pub anti_deadzone: f64,
}

/// |u|: the fast form where it is exact enough, hypot where the squares would underflow.
#[inline]
fn radius(u: P2) -> f64 {
    let r2 = u[0] * u[0] + u[1] * u[1];
    if r2 > 1e-300 {
        r2.sqrt()
    } else {
        u[0].hypot(u[1])
    }
}

/// The direction-only part of φ at one input: shared by every bin.
#[derive(Clone, Copy, Debug, Default)]
pub struct Ray {
    r: f64,
    d: P2,
    pseudo: f64,
    r_u: f64,
    /// The least R_eff along this ray: the gain cap's R_U / max_gain, and just past the deadzone.
    r_floor: f64,
}

impl Curve {
    /// The ray through u (already clipped to [-1, 1]²); None inside the deadzone or at 0.
    #[inline]
    pub fn ray(&self, u: P2) -> Option<Ray> {
        let r = radius(u);
        if r == 0.0 || r <= self.deadzone {
            return None;
        }
        Some(self.ray_of_length(u, r))
    }

    /// The ray through u given its length r > 0. No branches, so a block of rows vectorises.
    #[inline(always)]
    fn ray_of_length(&self, u: P2, r: f64) -> Ray {
        let d = [u[0] / r, u[1] / r];
        let r_u = self.gate.radius(d);
        let capped = self.max_gain.map_or(0.0, |g| r_u / g);
        Ray {
            r,
            d,
            pseudo: pseudo_angle(d),
            r_u,
            r_floor: capped.max(self.deadzone + 1e-9),
        }
    }

    /// φ_b along a ray, for one bin's reach.
    #[inline]
    pub fn along(&self, reach: &Reach, ray: &Ray) -> P2 {
        self.along_reach::<false>(ray, reach.distance_at(ray.d, ray.pseudo))
    }

    /// φ_b along a ray where the reach R_H along it is `reach_h`. `LINEAR` says that gamma is 1,
    /// so that no power is taken and a block of rows vectorises.
    #[inline(always)]
    fn along_reach<const LINEAR: bool>(&self, ray: &Ray, reach_h: f64) -> P2 {
        let Ray {
            r, d, r_u, r_floor, ..
        } = *ray;
        let r_eff = reach_h.max(r_floor);
        // r > deadzone and r_eff > deadzone: s is a positive number, which `clip` keeps as
        // `f64::clamp` would, without the latter's test that its bounds are in order.
        let s = clip((r - self.deadzone) / (r_eff - self.deadzone), 0.0, 1.0);
        let level = if s == 0.0 {
            0.0
        } else if LINEAR || self.gamma == 1.0 {
            self.anti_deadzone + (1.0 - self.anti_deadzone) * s
        } else {
            self.anti_deadzone + (1.0 - self.anti_deadzone) * s.powf(self.gamma)
        };
        let out = [d[0] * r_u * level, d[1] * r_u * level];
        match self.gate {
            // Rounding only: the square gate's corner directions can land a few ulps past 1.
            Gate::Square => [clip(out[0], -1.0, 1.0), clip(out[1], -1.0, 1.0)],
            Gate::Circle => out,
        }
    }

    /// φ_b(u) for one bin's reach; u already clipped to [-1, 1]².
    #[inline]
    pub fn apply(&self, reach: &Reach, u: P2) -> P2 {
        self.ray(u)
            .map_or([0.0, 0.0], |ray| self.along(reach, &ray))
    }
}

/// The twist map: each side stretched by its own reach, with its own deadzone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwistMap {
    pub z_plus: f64,
    pub z_minus: f64,
    pub deadzone: f64,
}

impl TwistMap {
    /// Reach limits after the floors: a side with no reach stays identity, the gain cap floors
    /// the rest, and nothing falls inside the twist deadzone.
    pub fn new(
        mode: Twist,
        z_plus_raw: f64,
        z_minus_raw: f64,
        max_gain: Option<f64>,
        deadzone: f64,
    ) -> Self {
        let side = |raw: f64| {
            let z = match mode {
                Twist::Keep => 1.0,
                Twist::Stretch if raw <= 0.0 => 1.0,
                Twist::Stretch => max_gain.map_or(raw, |g| raw.max(1.0 / g)),
            };
            z.max(deadzone + 1e-9)
        };
        TwistMap {
            z_plus: side(z_plus_raw),
            z_minus: side(z_minus_raw),
            deadzone,
        }
    }

    #[inline]
    pub fn apply(&self, z: f64) -> f64 {
        // Written as selects, not early returns, so that a batch of rows vectorises.
        let a = z.abs();
        let reach = if z > 0.0 { self.z_plus } else { self.z_minus };
        // copysign, not signum × s: the same value without signum's NaN test.
        let s = clip((a - self.deadzone) / (reach - self.deadzone), 0.0, 1.0).copysign(z);
        if a <= self.deadzone {
            0.0
        } else {
            s
        }
    }
}

/// Equal-width twist bins over the stable z range, and the blend between neighbours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bins {
    pub count: usize,
    pub z_lo: f64,
    pub z_hi: f64,
    pub blend: f64,
}

impl Bins {
    pub fn width(&self) -> f64 {
        (self.z_hi - self.z_lo) / self.count as f64
    }

    pub fn edges(&self) -> Vec<f64> {
        let w = self.width();
        let mut e: Vec<f64> = (0..=self.count).map(|i| self.z_lo + w * i as f64).collect();
        e[self.count] = self.z_hi;
        e
    }

    /// The bin that holds raw z (clipped to the range).
    #[inline]
    pub fn index(&self, z: f64) -> usize {
        self.index_in(z, self.width())
    }

    /// `index` with the width already worked out (a batch does that once).
    #[inline(always)]
    fn index_in(&self, z: f64, w: f64) -> usize {
        // The clip makes the quotient >= 0; a select, not a branch, for an empty range (w = 0).
        let q = (clip(z, self.z_lo, self.z_hi) - self.z_lo) / w;
        index_below(if w > 0.0 { q } else { 0.0 }, self.count as u32) as usize
    }

    /// The bins and weights that make up the output at raw z: (lower, upper, weight of upper).
    /// Away from inner edges both bins are the same and the weight is 0.
    #[inline]
    pub fn weights(&self, z: f64) -> (usize, usize, f64) {
        let w = self.width();
        self.weights_in(z, w, self.half_blend(w))
    }

    /// Half the width of the blend around each inner edge, from the bins' width w.
    #[inline(always)]
    fn half_blend(&self, w: f64) -> f64 {
        self.blend * w / 2.0
    }

    /// `weights` with the width and half-blend h already worked out.
    #[inline(always)]
    fn weights_in(&self, z: f64, w: f64, h: f64) -> (usize, usize, f64) {
        let b = self.index_in(z, w);
        if h <= 0.0 {
            return (b, b, 0.0);
        }
        let z = clip(z, self.z_lo, self.z_hi);
        // Only the nearest inner edge can be within h ≤ w/2.
        for j in [b, b + 1] {
            if j == 0 || j >= self.count {
                continue;
            }
            let e = self.z_lo + w * j as f64;
            if (z - e).abs() < h {
                return (j - 1, j, (z - (e - h)) / (2.0 * h));
            }
        }
        (b, b, 0.0)
    }
}

/// What `prepare` needs of a map, with the parts that depend on the map alone worked out once
/// per call (a batch shares them over every row).
#[derive(Clone, Copy, Debug)]
struct Prep {
    bins: Bins,
    width: f64,
    half_blend: f64,
    deadzone: f64,
    twist: TwistMap,
    two_axis: bool,
}

impl Prep {
    /// Everything about one input that comes before reading a table: finiteness, clipping, the
    /// deadzone, the bins and their blend weight, and the twist. A non-finite input goes on as
    /// zeros, which come out neutral, so no row takes a branch of its own.
    ///
    /// `DEADZONE` and `BLEND` say whether the map may have a deadzone and a blend. With either
    /// off, the result is what the general form gives for a zero deadzone or blend; a batch picks
    /// the form once, so that most rows pay for neither.
    #[inline(always)]
    fn prepare<const DEADZONE: bool, const BLEND: bool>(&self, u: [f64; 3]) -> Prepared {
        // inf × 0 and NaN × 0 are NaN, a finite v × 0 is ±0: one comparison for all three.
        let finite = u[0] * 0.0 + u[1] * 0.0 + u[2] * 0.0 == 0.0;
        let c = u.map(|v| if finite { clip(v, -1.0, 1.0) } else { 0.0 });
        let xy = [c[0], c[1]];
        let neutral = if DEADZONE {
            radius(xy) <= self.deadzone
        } else {
            (xy[0] == 0.0) & (xy[1] == 0.0)
        };
        let (lo, hi, lam) = if BLEND {
            self.bins.weights_in(c[2], self.width, self.half_blend)
        } else {
            let b = self.bins.index_in(c[2], self.width);
            (b, b, 0.0)
        };
        let z = self.twist.apply(c[2]);
        let z = if self.two_axis { 0.0 } else { z };
        Prepared {
            xy,
            lo,
            hi,
            lam,
            neutral,
            z,
        }
    }
}

/// `fill_column` in the form for the curve, compiled for AVX2 too and picked at run time (the
/// same loops, wider: the values do not change).
fn fill_column_here(curve: &Curve, reaches: &[Reach], x: f64, ys: &[f64], out: &mut [&mut [f64]]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has just been found to support AVX2.
        return unsafe { fill_column_avx2(curve, reaches, x, ys, out) };
    }
    fill_column_in_form(curve, reaches, x, ys, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fill_column_avx2(curve: &Curve, reaches: &[Reach], x: f64, ys: &[f64], out: &mut [&mut [f64]]) {
    fill_column_in_form(curve, reaches, x, ys, out)
}

#[inline(always)]
fn fill_column_in_form(
    curve: &Curve,
    reaches: &[Reach],
    x: f64,
    ys: &[f64],
    out: &mut [&mut [f64]],
) {
    if curve.gamma == 1.0 {
        fill_column::<true>(curve, reaches, x, ys, out);
    } else {
        fill_column::<false>(curve, reaches, x, ys, out);
    }
}

/// The table cells (x, ys[i]) of every bin (columns[b][2i..2i + 2]), a block of cells at a time:
/// first the rays, which the bins share, then per bin the reach along each ray and the curve, in
/// loops without branches of their own. `LINEAR` says that the curve's gamma is 1.
#[inline(always)]
fn fill_column<const LINEAR: bool>(
    curve: &Curve,
    reaches: &[Reach],
    x: f64,
    ys: &[f64],
    columns: &mut [&mut [f64]],
) {
    let mut rays = [Ray::default(); BLOCK];
    let mut d = [[0.0; 2]; BLOCK];
    let mut pseudo = [0.0; BLOCK];
    let mut no_ray = [false; BLOCK];
    let mut reach_h = [0.0; BLOCK];
    for (block, ys) in ys.chunks(BLOCK).enumerate() {
        let n = ys.len();
        for (k, &y) in ys.iter().enumerate() {
            // A cell centre is at least 1/m from neutral, so |u|² does not underflow and the
            // plain square root is `radius`; what `Curve::ray` calls no ray comes out neutral.
            let r = (x * x + y * y).sqrt();
            no_ray[k] = (r == 0.0) | (r <= curve.deadzone);
            rays[k] = curve.ray_of_length([x, y], r);
            d[k] = rays[k].d;
            pseudo[k] = rays[k].pseudo;
        }
        for (reach, column) in reaches.iter().zip(columns.iter_mut()) {
            reach.distances_at(&d[..n], &pseudo[..n], &mut reach_h[..n]);
            let cells = column[2 * block * BLOCK..][..2 * n].chunks_exact_mut(2);
            let found = rays.iter().zip(&reach_h).zip(&no_ray);
            for (cell, ((ray, &reach_h), &no_ray)) in cells.zip(found) {
                let v = curve.along_reach::<LINEAR>(ray, reach_h);
                cell.copy_from_slice(&if no_ray { [0.0; 2] } else { v });
            }
        }
    }
}

/// A whole built map: per-bin reach, curve, twist, bins and (unless exact) tables.
#[derive(Clone, Debug)]
pub struct MapModel {
    pub hulls: Vec<Vec<P2>>,
    reaches: Vec<Reach>,
    pub curve: Curve,
    pub twist: TwistMap,
    pub bins: Bins,
    pub lookup: Lookup,
    pub tables: Tables,
    /// Built from x–y data only: takes and returns two columns.
    pub two_axis: bool,
}

impl MapModel {
    /// Assembles a map from its parts and fills the tables. `hulls` has one entry per bin.
    pub fn new(
        hulls: Vec<Vec<P2>>,
        curve: Curve,
        twist: TwistMap,
        bins: Bins,
        lookup: Lookup,
        resolution: usize,
        two_axis: bool,
    ) -> Self {
        // Hulls of 10⁵ vertices (a slow sweep along the edge of reach) are worth a core each.
        let reaches = map_by_size(
            hulls.len(),
            |b| hulls[b].len(),
            |b| Reach::from_hull(&hulls[b]),
        );
        let tables = Tables::fill_columns(resolution, reaches.len(), |x, ys, columns| {
            fill_column_here(&curve, &reaches, x, ys, columns)
        });
        MapModel {
            hulls,
            reaches,
            curve,
            twist,
            bins,
            lookup,
            tables,
            two_axis,
        }
    }

    pub fn reach(&self, bin: usize) -> &Reach {
        &self.reaches[bin]
    }

    /// Exact φ_b for one bin (no table).
    #[inline]
    pub fn phi(&self, bin: usize, u: P2) -> P2 {
        self.curve.apply(&self.reaches[bin], u)
    }

    /// The map applied to one raw sample (x, y, z); never leaves U, neutral for non-finite input.
    #[inline]
    pub fn apply(&self, u: [f64; 3]) -> [f64; 3] {
        let prep = self.prep();
        let t = &self.tables;
        match self.lookup {
            Lookup::Exact => Self::apply_with::<true, true>(&prep, u, |b, xy| self.phi(b, xy)),
            Lookup::Nearest => Self::apply_with::<true, true>(&prep, u, |b, xy| t.nearest(b, xy)),
            Lookup::Bilinear => Self::apply_with::<true, true>(&prep, u, |b, xy| t.bilinear(b, xy)),
        }
    }

    /// The map-only parts of `prepare`, worked out once per call.
    #[inline(always)]
    fn prep(&self) -> Prep {
        let width = self.bins.width();
        Prep {
            bins: self.bins,
            width,
            half_blend: self.bins.half_blend(width),
            deadzone: self.curve.deadzone,
            twist: self.twist,
            two_axis: self.two_axis,
        }
    }

    /// `apply` with bin b's value at xy given by `value` (a table read or exact φ_b), so that a
    /// batch matches the lookup mode once, not per row.
    #[inline(always)]
    fn apply_with<const DEADZONE: bool, const BLEND: bool>(
        prep: &Prep,
        u: [f64; 3],
        value: impl Fn(usize, P2) -> P2,
    ) -> [f64; 3] {
        let p = prep.prepare::<DEADZONE, BLEND>(u);
        // A neutral input still reads its cell (branch-free for tables); the value is dropped.
        let a = value(p.lo, p.xy);
        let v = if BLEND && p.lam != 0.0 {
            let b = value(p.hi, p.xy);
            let lam = p.lam;
            [
                (1.0 - lam) * a[0] + lam * b[0],
                (1.0 - lam) * a[1] + lam * b[1],
            ]
        } else {
            a
        };
        if p.neutral {
            [0.0, 0.0, p.z]
        } else {
            [v[0], v[1], p.z]
        }
    }

    /// Applies the map to rows of `cols` (2 or 3) values, writing the same layout into `out`.
    /// Large batches are split across the cores.
    pub fn apply_rows(&self, input: &[f64], cols: usize, out: &mut [f64]) {
        // A second thread pays once each has about 0.3 ms of work (measured on two shared
        // cores: below that, starting and joining it costs more wall time than it saves).
        let rows_per_thread = match self.lookup {
            Lookup::Nearest => 1 << 15,
            Lookup::Bilinear => 1 << 14,
            Lookup::Exact => 1 << 13,
        };
        let rows = input.len() / cols;
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(rows / rows_per_thread)
            .max(1);
        if threads == 1 {
            return self.apply_rows_here(input, cols, out);
        }
        let chunk = rows.div_ceil(threads) * cols;
        std::thread::scope(|scope| {
            for (src, dst) in input.chunks(chunk).zip(out.chunks_mut(chunk)) {
                scope.spawn(move || self.apply_rows_here(src, cols, dst));
            }
        });
    }

    /// `apply_rows` on this thread. Where the processor has AVX2, the same loops are compiled
    /// for it as well and run instead: no result changes (no fused multiply-adds, no
    /// reordering), and they take about a third fewer instructions a row (measured by callgrind
    /// for nearest).
    fn apply_rows_here(&self, input: &[f64], cols: usize, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has just been found to support AVX2.
            return unsafe { self.apply_rows_avx2(input, cols, out) };
        }
        self.rows_in_form(input, cols, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn apply_rows_avx2(&self, input: &[f64], cols: usize, out: &mut [f64]) {
        self.rows_in_form(input, cols, out)
    }

    /// Picks the loop for the column count and for whether the map has a deadzone and a blend.
    #[inline(always)]
    fn rows_in_form(&self, input: &[f64], cols: usize, out: &mut [f64]) {
        let prep = self.prep();
        let forms = (prep.deadzone > 0.0, prep.half_blend > 0.0);
        match (cols == 3, forms) {
            (true, (false, false)) => self.rows_in_mode::<3, false, false>(&prep, input, out),
            (true, (true, false)) => self.rows_in_mode::<3, true, false>(&prep, input, out),
            (true, (false, true)) => self.rows_in_mode::<3, false, true>(&prep, input, out),
            (true, (true, true)) => self.rows_in_mode::<3, true, true>(&prep, input, out),
            (false, (false, false)) => self.rows_in_mode::<2, false, false>(&prep, input, out),
            (false, (true, false)) => self.rows_in_mode::<2, true, false>(&prep, input, out),
            (false, (false, true)) => self.rows_in_mode::<2, false, true>(&prep, input, out),
            (false, (true, true)) => self.rows_in_mode::<2, true, true>(&prep, input, out),
        }
    }

    #[inline(always)]
    fn rows_in_mode<const C: usize, const DEADZONE: bool, const BLEND: bool>(
        &self,
        prep: &Prep,
        input: &[f64],
        out: &mut [f64],
    ) {
        let t = &self.tables;
        match self.lookup {
            Lookup::Exact if !BLEND && self.curve.gamma == 1.0 => {
                self.rows_exact::<C, DEADZONE>(prep, input, out)
            }
            Lookup::Exact => {
                Self::rows_with::<C, DEADZONE, BLEND>(prep, input, out, |b, xy| self.phi(b, xy))
            }
            Lookup::Nearest if !BLEND && t.offsets_fit_i32() => {
                Self::rows_located::<C, DEADZONE, u32>(
                    prep,
                    input,
                    out,
                    |b, xy| t.nearest_cell(b, xy),
                    |cell| t.value(2 * cell as usize),
                )
            }
            Lookup::Nearest => {
                Self::rows_with::<C, DEADZONE, BLEND>(prep, input, out, |b, xy| t.nearest(b, xy))
            }
            Lookup::Bilinear if !BLEND => Self::rows_located::<C, DEADZONE, Corners>(
                prep,
                input,
                out,
                |b, xy| t.bilinear_at(b, xy),
                |at| t.bilinear_value(at),
            ),
            Lookup::Bilinear => {
                Self::rows_with::<C, DEADZONE, BLEND>(prep, input, out, |b, xy| t.bilinear(b, xy))
            }
        }
    }

    /// Rows of C columns, each mapped as `apply` maps it and written straight to `out`. The loop
    /// body is short and branch-light, so the out-of-order core keeps many table reads in
    /// flight without help.
    #[inline(always)]
    fn rows_with<const C: usize, const DEADZONE: bool, const BLEND: bool>(
        prep: &Prep,
        input: &[f64],
        out: &mut [f64],
        value: impl Fn(usize, P2) -> P2,
    ) {
        for (row, dst) in input.chunks_exact(C).zip(out.chunks_exact_mut(C)) {
            let u = [row[0], row[1], if C == 3 { row[2] } else { 0.0 }];
            let v = Self::apply_with::<DEADZONE, BLEND>(prep, u, &value);
            dst.copy_from_slice(&v[..C]);
        }
    }

    /// Exact rows of a map without a blend and with a linear curve, a block at a time: the
    /// rays (a vectorised loop), then each row's reach along its ray (the one part that
    /// searches, row by row), then the curve (vectorised again). Rows too close to the centre
    /// for a plain square root (|u|² ≤ 1e-300) take the one-sample path.
    #[inline(always)]
    fn rows_exact<const C: usize, const DEADZONE: bool>(
        &self,
        prep: &Prep,
        input: &[f64],
        out: &mut [f64],
    ) {
        let curve = &self.curve;
        let mut u = [[0.0; BLOCK]; 3];
        let mut xy = [[0.0; 2]; BLOCK];
        let mut bin = [0usize; BLOCK];
        let mut z = [0.0; BLOCK];
        let mut rest = [false; BLOCK];
        let mut tiny = [false; BLOCK];
        let mut rays = [Ray::default(); BLOCK];
        let mut reach_h = [0.0; BLOCK];
        let mut v = [[0.0; 2]; BLOCK];
        for (rows, dst) in input.chunks(BLOCK * C).zip(out.chunks_mut(BLOCK * C)) {
            let n = rows.len() / C;
            columns_apart::<C>(rows, &mut u);
            for k in 0..BLOCK {
                let p = prep.prepare::<DEADZONE, false>([u[0][k], u[1][k], u[2][k]]);
                let r2 = p.xy[0] * p.xy[0] + p.xy[1] * p.xy[1];
                let r = r2.sqrt();
                tiny[k] = (r2 <= 1e-300) & !p.neutral;
                // What `Curve::ray` calls no ray, and what `prepare` calls neutral.
                rest[k] = p.neutral | (r == 0.0) | (r <= curve.deadzone);
                rays[k] = curve.ray_of_length(p.xy, r);
                xy[k] = p.xy;
                bin[k] = p.lo;
                z[k] = p.z;
            }
            for k in 0..n.min(BLOCK) {
                reach_h[k] = self.reaches[bin[k]].distance_at(rays[k].d, rays[k].pseudo);
            }
            for k in 0..BLOCK {
                v[k] = curve.along_reach::<true>(&rays[k], reach_h[k]);
            }
            for (k, dst) in dst.chunks_exact_mut(C).enumerate().take(BLOCK) {
                let w = if tiny[k] {
                    self.phi(bin[k], xy[k])
                } else if rest[k] {
                    [0.0; 2]
                } else {
                    v[k]
                };
                write_row::<C>(dst, w, z[k]);
            }
        }
    }

    /// Table rows of a map without a blend, a block at a time: the block's columns are copied
    /// apart, then each row's twist, bin and table position are found (`locate`) in a loop of
    /// fixed length without branches, which the compiler vectorises, and last the table is read
    /// (`read`) with nothing left to wait for.
    #[inline(always)]
    fn rows_located<const C: usize, const DEADZONE: bool, L: Copy + Default>(
        prep: &Prep,
        input: &[f64],
        out: &mut [f64],
        locate: impl Fn(usize, P2) -> L,
        read: impl Fn(L) -> P2,
    ) {
        let mut u = [[0.0; BLOCK]; 3];
        let mut at = [L::default(); BLOCK];
        let mut z = [0.0; BLOCK];
        let mut neutral = [false; BLOCK];
        for (rows, dst) in input.chunks(BLOCK * C).zip(out.chunks_mut(BLOCK * C)) {
            columns_apart::<C>(rows, &mut u);
            for k in 0..BLOCK {
                let p = prep.prepare::<DEADZONE, false>([u[0][k], u[1][k], u[2][k]]);
                at[k] = locate(p.lo, p.xy);
                z[k] = p.z;
                neutral[k] = p.neutral;
            }
            let slots = at.iter().zip(z.iter()).zip(neutral.iter());
            for (dst, ((&at, &z), &neutral)) in dst.chunks_exact_mut(C).zip(slots) {
                let v = read(at);
                write_row::<C>(dst, if neutral { [0.0; 2] } else { v }, z);
            }
        }
    }
}

/// Rows a batch loop takes at once: enough to keep a loop over them long, few enough that
/// its working arrays stay in the L1 cache.
const BLOCK: usize = 64;

/// Copies a block of rows of C columns (at most `BLOCK`) into one array a column, with z = 0
/// for two columns. Lanes past the rows of a short last block keep earlier, finite values:
/// the loops compute them and nothing writes them out.
#[inline(always)]
fn columns_apart<const C: usize>(rows: &[f64], u: &mut [[f64; BLOCK]; 3]) {
    for (k, row) in rows.chunks_exact(C).enumerate().take(BLOCK) {
        u[0][k] = row[0];
        u[1][k] = row[1];
        u[2][k] = if C == 3 { row[2] } else { 0.0 };
    }
}

/// Writes one output row of C columns: x–y, and z for three columns.
#[inline(always)]
fn write_row<const C: usize>(dst: &mut [f64], xy: P2, z: f64) {
    dst[0] = xy[0];
    dst[1] = xy[1];
    if C == 3 {
        dst[2] = z;
    }
}

/// One input after `Prep::prepare`: clipped x–y, its bins and blend weight, whether it is
/// neutral, and the mapped twist.
#[derive(Clone, Copy, Debug)]
struct Prepared {
    xy: P2,
    lo: usize,
    hi: usize,
    lam: f64,
    neutral: bool,
    z: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::cell_centre;

    fn square_curve(max_gain: Option<f64>) -> Curve {
        Curve {
            gate: Gate::Square,
            deadzone: 0.0,
            max_gain,
            gamma: 1.0,
            anti_deadzone: 0.0,
        }
    }

    fn half_square_reach() -> Reach {
        Reach::from_hull(&[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    }

    #[test]
    fn hull_boundary_maps_onto_gate_boundary() {
        let c = square_curve(None);
        let r = half_square_reach();
        let out = c.apply(&r, [0.5, 0.2]);
        assert!((out[0] - 1.0).abs() < 1e-12 && (out[1] - 0.4).abs() < 1e-12);
        // Halfway out maps halfway.
        let mid = c.apply(&r, [0.25, 0.1]);
        assert!((mid[0] - 0.5).abs() < 1e-12 && (mid[1] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn gain_cap_limits_the_stretch() {
        // Reach 0.1 along +x, cap 5: R_eff = 0.2, so u = 0.1 gives 0.5, not 1.
        let r = Reach::from_hull(&[[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]);
        let out = square_curve(Some(5.0)).apply(&r, [0.1, 0.0]);
        assert!((out[0] - 0.5).abs() < 1e-12 && out[1] == 0.0);
    }

    #[test]
    fn deadzone_anti_deadzone_and_gamma_follow_the_curve() {
        let r = half_square_reach();
        let c = Curve {
            gate: Gate::Circle,
            deadzone: 0.1,
            max_gain: None,
            gamma: 2.0,
            anti_deadzone: 0.2,
        };
        assert_eq!(c.apply(&r, [0.05, 0.0]), [0.0, 0.0]);
        // s = (0.3 - 0.1) / (0.5 - 0.1) = 0.5; level = 0.2 + 0.8 * 0.25 = 0.4.
        let out = c.apply(&r, [0.3, 0.0]);
        assert!((out[0] - 0.4).abs() < 1e-12);
    }

    #[test]
    fn twist_stretches_each_side_by_its_reach() {
        let tw = TwistMap::new(Twist::Stretch, 0.5, 0.25, Some(5.0), 0.0);
        assert!((tw.apply(0.25) - 0.5).abs() < 1e-12);
        assert!((tw.apply(-0.25) + 1.0).abs() < 1e-12);
        assert_eq!(tw.apply(0.9), 1.0);
        assert_eq!(tw.apply(0.0), 0.0);
        // No reach on the negative side: identity there.
        let one_sided = TwistMap::new(Twist::Stretch, 0.5, -0.1, Some(5.0), 0.0);
        assert!((one_sided.apply(-0.3) + 0.3).abs() < 1e-12);
        // Gain floor.
        let tiny = TwistMap::new(Twist::Stretch, 0.01, 0.01, Some(5.0), 0.0);
        assert!((tiny.z_plus - 0.2).abs() < 1e-15);
    }

    #[test]
    fn a_table_filled_by_columns_holds_phi_at_every_centre_bit_for_bit() {
        let hulls = vec![
            vec![[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
            (0..300)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 300.0;
                    [0.1 + 0.6 * a.cos(), 0.4 * a.sin()]
                })
                .collect(),
            // The origin on an edge: its index is not padded.
            vec![[0.0, -0.5], [0.5, 0.0], [0.0, 0.5]],
        ];
        let curves = [
            square_curve(None),
            square_curve(Some(2.0)),
            Curve {
                gate: Gate::Circle,
                deadzone: 0.15,
                max_gain: Some(5.0),
                gamma: 1.7,
                anti_deadzone: 0.2,
            },
        ];
        let bins = Bins {
            count: hulls.len(),
            z_lo: -1.0,
            z_hi: 1.0,
            blend: 0.0,
        };
        let twist = TwistMap::new(Twist::Keep, 1.0, 1.0, None, 0.0);
        for curve in curves {
            // 100 cells a column: one full block of rows and part of another.
            for m in [7, 100] {
                let map =
                    MapModel::new(hulls.clone(), curve, twist, bins, Lookup::Nearest, m, false);
                for b in 0..hulls.len() {
                    for ix in 0..m {
                        for iy in 0..m {
                            let c = [cell_centre(ix, m), cell_centre(iy, m)];
                            let at = ((b * m + ix) * m + iy) * 2;
                            let v = map.tables.value(at);
                            let phi = map.phi(b, c);
                            assert_eq!(v.map(f64::to_bits), phi.map(f64::to_bits), "{c:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn bins_and_blend_weights_on_a_worked_example() {
        // Range [-1, 1] in 4 bins of width 0.5; inner edges at -0.5, 0, 0.5.
        let hard = Bins {
            count: 4,
            z_lo: -1.0,
            z_hi: 1.0,
            blend: 0.0,
        };
        assert_eq!(hard.index(-1.0), 0);
        assert_eq!(hard.index(-0.5), 1);
        assert_eq!(hard.index(0.99), 3);
        assert_eq!(hard.index(1.0), 3);
        assert_eq!(hard.index(7.0), 3);
        assert_eq!(hard.weights(0.01), (2, 2, 0.0));
        let soft = Bins { blend: 1.0, ..hard };
        // Bin centres -0.25 and 0.25 around the edge at 0: linear interpolation between them.
        let (lo, hi, lam) = soft.weights(0.1);
        assert_eq!((lo, hi), (1, 2));
        assert!((lam - 0.7).abs() < 1e-12);
        // Outer halves of the end bins are not blended.
        assert_eq!(soft.weights(-0.9), (0, 0, 0.0));
        let edges = hard.edges();
        assert_eq!(edges, vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
    }
}
