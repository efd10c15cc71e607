//! Tiles of local expansions: the vortex sum of MODEL.md §2 at the cost of a few terms.
//!
//! A Lamb vortex's far field is a point vortex's, `eta / (2 pi r^2)` times `(-dy, dx)`: in
//! complex form `w = u - i v = -i a / (z - z_k)` with `a = eta / (2 pi)`, an analytic
//! function away from `z_k`. So over a small square tile the sum of every vortex far from it
//! is one power series about the tile's centre `z0`,
//!
//! ```text
//! w(z) = sum_n c_n (z - z0)^n,   c_n = i sum_k a_k / (z_k - z0)^(n + 1),
//! ```
//!
//! whose tail after `P` terms is bounded by `sum_k |a_k| / |d_k| rho_k^P / (1 - rho_k)` with
//! `d_k = z_k - z0` and `rho_k = h / |d_k|` (`h` the tile's half diagonal). Each tile keeps
//! the fewest terms that put that bound below [`TRUNCATION`] of the field's speed bound,
//! about one unit in the last place of a typical current, and lists the vortices it cannot
//! expand: those whose exponential still matters somewhere in the tile (within
//! `sqrt(EXP_CUTOFF) zeta` of it) and those too close for the series to converge fast
//! (`|d_k| < 2 h`). A point then costs its tile's `P` (~20) complex multiply-adds plus the
//! literal formula of its few near vortices, instead of every vortex: on the paper's 50
//! vortices about 3 near ones a point.
//!
//! The points of a path arrive in order, so consecutive points share a tile: a run of them
//! is evaluated with the tile's coefficients broadcast, in loops the compiler vectorises.

use super::R2_EPS;
use super::vortex::Soa;

/// A tile's series stops where its tail bound is below this fraction of the field's speed
/// bound (a few 1e-15 m/s on the paper's field: below the rounding of the sum itself).
pub const TRUNCATION: f64 = 1e-16;

/// The most terms a tile keeps; never reached, as `rho_k <= 1/2` makes `2^-60` of the tail.
const MAX_TERMS: usize = 60;

/// More tiles than this and the tiles grow: the coefficients should stay in the L2 cache.
const MAX_TILES: usize = 4096;

/// Points evaluated together in one run (the stack buffers' length).
pub const RUN: usize = 64;

/// A vortex listed in a tile for the literal formula, its constants copied so that a run
/// reads them in order.
#[derive(Debug, Clone, Copy)]
struct Near {
    cx: f64,
    cy: f64,
    /// `eta / (2 pi)`.
    a: f64,
    /// `1 / zeta^2`.
    inv_z2: f64,
}

/// The tiles over the vortices' bounding box (a margin of one tile each side); points
/// outside it take the direct sum.
#[derive(Debug, Clone)]
pub struct Tiles {
    x0: f64,
    y0: f64,
    size: f64,
    inv_size: f64,
    nx: usize,
    ny: usize,
    /// Per tile, its coefficients' range in `re`/`im`.
    terms: Vec<(u32, u32)>,
    re: Vec<f64>,
    im: Vec<f64>,
    /// Per tile, its near vortices' range in `near` (and in `near_index`).
    near_at: Vec<(u32, u32)>,
    near: Vec<Near>,
    /// Each near entry's vortex, as its index in the [`Soa`].
    near_index: Vec<u32>,
    /// Per tile, its centre and its extent `[x0, x1, y0, y1]`, so that a run needs no
    /// division to find them.
    place: Vec<((f64, f64), [f64; 4])>,
}

/// Counts of what the tiles hold, for `asdplan bench` and the docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileStats {
    pub tiles: usize,
    pub size_cells: f64,
    /// Mean series terms over the tiles.
    pub mean_terms: f64,
    /// Mean near vortices over the tiles (the literal formula's terms per point).
    pub mean_near: f64,
}

impl Tiles {
    /// The tiles for `v`, sized by the vortices' median radius (two of them a side), each
    /// series cut at [`TRUNCATION`] of `speed_bound`, or `None` without vortices.
    pub fn new(v: &Soa, speed_bound: f64) -> Option<Tiles> {
        Tiles::with_tolerance(v, TRUNCATION * speed_bound)
    }

    /// [`Tiles::new`] with each series cut where its tail bound is below `tol` (m/s): the
    /// shader's f32 tiles stop near its own rounding.
    pub fn with_tolerance(v: &Soa, tol: f64) -> Option<Tiles> {
        let n = v.cx.len();
        if n == 0 {
            return None;
        }
        let fold = |xs: &[f64]| {
            xs.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                })
        };
        let ((xa, xb), (ya, yb)) = (fold(&v.cx), fold(&v.cy));
        let mut radii: Vec<f64> = v.inv_z2.iter().map(|q| 1.0 / q.sqrt()).collect();
        radii.sort_by(f64::total_cmp);
        let mut size = 2.0 * radii[n / 2];
        let count = |size: f64| {
            let nx = ((xb - xa) / size).ceil() as usize + 2;
            let ny = ((yb - ya) / size).ceil() as usize + 2;
            (nx, ny)
        };
        while count(size).0 * count(size).1 > MAX_TILES {
            size *= 1.25;
        }
        let (nx, ny) = count(size);
        let mut t = Tiles {
            x0: xa - size,
            y0: ya - size,
            size,
            inv_size: 1.0 / size,
            nx,
            ny,
            terms: Vec::with_capacity(nx * ny),
            re: Vec::new(),
            im: Vec::new(),
            near_at: Vec::with_capacity(nx * ny),
            near: Vec::new(),
            near_index: Vec::new(),
            place: Vec::with_capacity(nx * ny),
        };
        for iy in 0..ny {
            for ix in 0..nx {
                t.push_tile(v, ix, iy, tol);
            }
        }
        Some(t)
    }

    /// The centre of tile `(ix, iy)`.
    fn centre(&self, ix: usize, iy: usize) -> (f64, f64) {
        (
            self.x0 + (ix as f64 + 0.5) * self.size,
            self.y0 + (iy as f64 + 0.5) * self.size,
        )
    }

    /// Every tile corner and a point on each tile's lower edge: where a point's tile
    /// changes, for tests.
    #[cfg(test)]
    pub(super) fn boundaries(&self) -> Vec<[f64; 2]> {
        let mut ps = Vec::new();
        for iy in 0..=self.ny {
            for ix in 0..=self.nx {
                let x = self.x0 + ix as f64 * self.size;
                let y = self.y0 + iy as f64 * self.size;
                ps.extend([[x, y], [x + 0.37 * self.size, y]]);
            }
        }
        ps
    }

    /// Splits the vortices into near and expanded for one tile and stores its series.
    fn push_tile(&mut self, v: &Soa, ix: usize, iy: usize, tol: f64) {
        let (ox, oy) = self.centre(ix, iy);
        let (x0, y0) = (
            self.x0 + ix as f64 * self.size,
            self.y0 + iy as f64 * self.size,
        );
        let extent = [x0, x0 + self.size, y0, y0 + self.size];
        self.place.push(((ox, oy), extent));
        let half = 0.5 * self.size;
        let h = half * std::f64::consts::SQRT_2;
        let start = self.near.len() as u32;
        // Far vortices as (a, q = 1 / d) with d = z_k - z0.
        let mut far: Vec<(f64, f64, f64)> = Vec::new();
        for k in 0..v.cx.len() {
            let (dx, dy) = (v.cx[k] - ox, v.cy[k] - oy);
            let bx = (dx.abs() - half).max(0.0);
            let by = (dy.abs() - half).max(0.0);
            let d2 = dx * dx + dy * dy;
            if bx * bx + by * by < v.cut2[k] || d2 < 4.0 * h * h {
                self.near.push(Near {
                    cx: v.cx[k],
                    cy: v.cy[k],
                    a: v.a[k],
                    inv_z2: v.inv_z2[k],
                });
                self.near_index.push(k as u32);
            } else {
                far.push((v.a[k], dx / d2, -dy / d2));
            }
        }
        self.near_at.push((start, self.near.len() as u32 - start));
        let p = terms_needed(&far, h, tol);
        let at = self.re.len() as u32;
        let (mut cre, mut cim) = (vec![0.0; p], vec![0.0; p]);
        for &(a, qr, qi) in &far {
            // q^(n+1), n = 0..p, times i a.
            let (mut pr, mut pi) = (qr, qi);
            for n in 0..p {
                cre[n] -= a * pi;
                cim[n] += a * pr;
                (pr, pi) = (pr * qr - pi * qi, pr * qi + pi * qr);
            }
        }
        self.re.extend_from_slice(&cre);
        self.im.extend_from_slice(&cim);
        self.terms.push((at, p as u32));
    }

    /// The tile holding `(x, y)`, or `None` outside the tiles (or for NaN).
    #[inline]
    pub fn index(&self, x: f64, y: f64) -> Option<usize> {
        let fx = (x - self.x0) * self.inv_size;
        let fy = (y - self.y0) * self.inv_size;
        if fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64 {
            Some(fy as usize * self.nx + fx as usize)
        } else {
            None
        }
    }

    /// Tile `t`'s extent `[x0, x1, y0, y1]`: the points of a run in it (as computed, a point
    /// on an edge may fall either side of it; the series and the near list hold there too).
    #[inline]
    pub fn bounds(&self, t: usize) -> [f64; 4] {
        self.place[t].1
    }

    /// What the tiles hold, on average.
    pub fn stats(&self) -> TileStats {
        let n = self.terms.len().max(1) as f64;
        TileStats {
            tiles: self.terms.len(),
            size_cells: self.size,
            mean_terms: self.terms.iter().map(|t| t.1 as f64).sum::<f64>() / n,
            mean_near: self.near_at.iter().map(|t| t.1 as f64).sum::<f64>() / n,
        }
    }

    /// The tiles' placement: the lower-left corner of tile `(0, 0)`, the side, and the
    /// counts along x and y (tile `(ix, iy)` is number `iy nx + ix`).
    pub fn placement(&self) -> ([f64; 2], f64, [usize; 2]) {
        ([self.x0, self.y0], self.size, [self.nx, self.ny])
    }

    /// Tile `t` as the shader reads it: its centre, its series `(re, im)` in powers of
    /// `z - z0` (lowest first), and its near vortices' indices in the [`Soa`].
    pub fn tile(&self, t: usize) -> ((f64, f64), &[f64], &[f64], &[u32]) {
        let (at, p) = self.terms[t];
        let (s, k) = self.near_at[t];
        let r = at as usize..(at + p) as usize;
        (
            self.place[t].0,
            &self.re[r.clone()],
            &self.im[r],
            &self.near_index[s as usize..(s + k) as usize],
        )
    }

    /// The field (without background) added to `(u, v)` at up to [`RUN`] points, all in
    /// tile `t`, through the widest vector unit the processor has (chosen by
    /// [`crate::simd`]): both builds compute the same operations in the
    /// same order, so the result is bit for bit the same on every x86-64 processor.
    #[inline(always)]
    pub fn run(&self, t: usize, xs: &[f64], ys: &[f64], u: &mut [f64], v: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::has_avx2() {
            // SAFETY: the processor has AVX2, as just checked.
            unsafe { self.run_avx2(t, xs, ys, u, v) };
            return;
        }
        self.run_lanes::<4>(t, xs, ys, u, v);
    }

    /// [`Tiles::run`] compiled for AVX2: eight points at once in two 256-bit registers
    /// (without FMA, which would change the rounding).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run_avx2(
        &self,
        t: usize,
        xs: &[f64],
        ys: &[f64],
        u: &mut [f64],
        v: &mut [f64],
    ) {
        self.run_lanes::<8>(t, xs, ys, u, v);
    }

    /// The points go through in groups of `L` (the last padded with the last point), so
    /// that both loops of [`lanes`] are straight-line code over small arrays that the
    /// compiler keeps in vector registers: `L = 4` is two SSE2 registers a value, `L = 8`
    /// two AVX ones, enough independent chains of multiply-adds to hide their latency.
    #[inline(always)]
    pub(super) fn run_lanes<const L: usize>(
        &self,
        t: usize,
        xs: &[f64],
        ys: &[f64],
        u: &mut [f64],
        v: &mut [f64],
    ) {
        let n = xs.len().min(RUN);
        let o = self.place[t].0;
        let (at, p) = self.terms[t];
        let (re, im) = (
            &self.re[at as usize..(at + p) as usize],
            &self.im[at as usize..(at + p) as usize],
        );
        let (s, k) = self.near_at[t];
        let near = &self.near[s as usize..(s + k) as usize];
        let mut i = 0;
        while i < n {
            let mut x = [xs[n - 1]; L];
            let mut y = [ys[n - 1]; L];
            let m = (n - i).min(L);
            x[..m].copy_from_slice(&xs[i..i + m]);
            y[..m].copy_from_slice(&ys[i..i + m]);
            let (wu, wv) = lanes(re, im, near, o, x, y);
            for l in 0..m {
                u[i + l] += wu[l];
                v[i + l] += wv[l];
            }
            i += m;
        }
    }
}

/// One group of `L` points: the series about `o` plus the near vortices' literal terms,
/// `(u, v)`. Written as loops over lanes for the compiler to vectorise.
#[inline(always)]
fn lanes<const L: usize>(
    re: &[f64],
    im: &[f64],
    near: &[Near],
    o: (f64, f64),
    x: [f64; L],
    y: [f64; L],
) -> ([f64; L], [f64; L]) {
    let zr: [f64; L] = std::array::from_fn(|l| x[l] - o.0);
    let zi: [f64; L] = std::array::from_fn(|l| y[l] - o.1);
    // Horner's scheme, highest term first.
    let (mut wr, mut wi) = ([0.0; L], [0.0; L]);
    for (&cr, &ci) in re.iter().zip(im).rev() {
        for l in 0..L {
            (wr[l], wi[l]) = (
                wr[l] * zr[l] - wi[l] * zi[l] + cr,
                wr[l] * zi[l] + wi[l] * zr[l] + ci,
            );
        }
    }
    let (mut u, mut v) = (wr, wi.map(|w| -w));
    for q in near {
        for l in 0..L {
            let dx = x[l] - q.cx;
            let dy = y[l] - q.cy;
            let r2 = dx * dx + dy * dy;
            let e = exp_neg(-r2 * q.inv_z2);
            let f = q.a / r2 * (1.0 - e);
            let f = if r2 < R2_EPS { 0.0 } else { f };
            u[l] -= f * dy;
            v[l] += f * dx;
        }
    }
    (u, v)
}

/// The fewest series terms whose tail bound over the tile (half diagonal `h`) is `<= tol`.
fn terms_needed(far: &[(f64, f64, f64)], h: f64, tol: f64) -> usize {
    // Per vortex: |a| |q| / (1 - rho) and rho = h |q|; the tail after p terms is the sum of
    // the first times rho^p.
    let parts: Vec<(f64, f64)> = far
        .iter()
        .map(|&(a, qr, qi)| {
            let q = qr.hypot(qi);
            let rho = h * q;
            (a.abs() * q / (1.0 - rho), rho)
        })
        .collect();
    let mut pow: Vec<f64> = vec![1.0; parts.len()];
    for p in 0..MAX_TERMS {
        let tail: f64 = parts.iter().zip(&pow).map(|((c, _), r)| c * r).sum();
        if tail <= tol {
            return p;
        }
        for (r, (_, rho)) in pow.iter_mut().zip(&parts) {
            *r *= rho;
        }
    }
    MAX_TERMS
}

/// `1/k!` for `k = 12..=0` (`EXP_TAYLOR[j] = 1/(12 - j)!`); the leading `1/13!` apart.
const EXP_TAYLOR: [f64; 13] = [
    2.08767569878681e-09,
    2.505210838544172e-08,
    2.755731922398589e-07,
    2.7557319223985893e-06,
    2.48015873015873e-05,
    0.0001984126984126984,
    0.001388888888888889,
    0.008333333333333333,
    0.041666666666666664,
    0.16666666666666666,
    0.5,
    1.0,
    1.0,
];

/// `exp(x)` for `x <= 0`, within two units in the last place, in arithmetic the compiler
/// vectorises (the C library's `exp` is a call per element). Below -700 it gives
/// `exp(-700)`, which every use here multiplies into nothing.
#[inline(always)]
fn exp_neg(x: f64) -> f64 {
    // 1.5 * 2^52: adding it rounds to an integer, which then sits in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // ln 2 split so that n * LN2_HI is exact for |n| < 2^21.
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let x = if x < -700.0 { -700.0 } else { x };
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let n = t - SHIFT;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    // Taylor series to r^13 on |r| <= ln2 / 2: truncation below 4e-18.
    // Estrin's scheme: pairs, then quads, ..., so that the multiply-adds form a tree of
    // depth 4 rather than Horner's chain of 13.
    let c = &EXP_TAYLOR;
    let (r2, lead) = (r * r, 1.0 / 6_227_020_800.0);
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q0 = c[12] + c[11] * r;
    let q1 = c[10] + c[9] * r;
    let q2 = c[8] + c[7] * r;
    let q3 = c[6] + c[5] * r;
    let q4 = c[4] + c[3] * r;
    let q5 = c[2] + c[1] * r;
    let q6 = c[0] + lead * r;
    let s0 = q0 + q1 * r2;
    let s1 = q2 + q3 * r2;
    let s2 = q4 + q5 * r2;
    let p = (s0 + s1 * r4) + (s2 + q6 * r4) * r8;
    // 2^n from n's bits in t's low mantissa: its two's complement plus the bias, shifted
    // into the exponent field (the high bits fall off).
    p * f64::from_bits(t.to_bits().wrapping_add(1023) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_is_within_two_ulp_of_the_library_exp() {
        let mut worst = 0.0f64;
        for i in 0..=700_000 {
            let x = -(i as f64) * 1e-3 - (i % 7) as f64 * 1.3e-5;
            let (got, want) = (exp_neg(x), x.exp());
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(exp_neg(0.0), 1.0);
        assert!(exp_neg(-1e6) > 0.0 && exp_neg(-1e6) < 1e-300);
    }
}
