//! The vortex field of MODEL.md §2 laid out for speed.
//!
//! Two ways to the same sum, both equal to the literal formula
//! ([`CurrentSource::velocity_direct`]) to rounding: the tiles of local expansions
//! ([`expansion`](super::expansion)), which cost a point about 20 series terms plus its 3
//! or so near vortices, and the direct sum over every vortex, kept for points outside the
//! tiles and for fields of few vortices, where it is as cheap.

use super::expansion::{RUN, TileStats, Tiles};
use super::{CurrentField, CurrentSource, R2_EPS};

/// Beyond `r^2 = EXP_CUTOFF zeta^2` the factor `1 - exp(-r^2 / zeta^2)` rounds to exactly 1
/// in f64 (`exp(-37.43) = 2^-54`), so only near vortices need the exponential.
pub const EXP_CUTOFF: f64 = 38.0;

/// Below this many vortices the direct sum is as fast as the tiles and the tiles are not
/// built (measured: `asdplan bench` on fields of 4 to 50 vortices).
pub const MIN_TILED: usize = 12;

/// Points are processed in blocks of this many, so that the per-block arrays stay in L1 and
/// one bounding box per block decides which vortices are near enough to need `exp`.
const BLOCK: usize = 64;

/// The vortices as structure of arrays, constants folded.
#[derive(Debug, Clone, Default)]
pub struct Soa {
    pub cx: Vec<f64>,
    pub cy: Vec<f64>,
    /// `eta / (2 pi)`.
    pub a: Vec<f64>,
    /// `1 / zeta^2`.
    pub inv_z2: Vec<f64>,
    /// `EXP_CUTOFF zeta^2`.
    pub cut2: Vec<f64>,
}

/// Background plus vortices, evaluated through tiles where there are enough vortices.
#[derive(Debug, Clone)]
pub struct VortexField {
    background: [f64; 2],
    pub(super) speed_bound: f64,
    soa: Soa,
    tiles: Option<Tiles>,
}

impl Soa {
    /// `current`'s vortices, each needing its exponential within `exp_cutoff` squared
    /// radii of it ([`EXP_CUTOFF`] in f64).
    pub fn new(current: &CurrentSource, exp_cutoff: f64) -> Soa {
        let vs = &current.vortices;
        Soa {
            cx: vs.iter().map(|k| k.center[0]).collect(),
            cy: vs.iter().map(|k| k.center[1]).collect(),
            a: vs
                .iter()
                .map(|k| k.strength / (2.0 * std::f64::consts::PI))
                .collect(),
            inv_z2: vs.iter().map(|k| 1.0 / (k.radius * k.radius)).collect(),
            cut2: vs
                .iter()
                .map(|k| exp_cutoff * k.radius * k.radius)
                .collect(),
        }
    }
}

impl VortexField {
    pub fn new(current: &CurrentSource) -> VortexField {
        let vs = &current.vortices;
        let soa = Soa::new(current, EXP_CUTOFF);
        let speed_bound = current.speed_bound_mps();
        let tiles = if vs.len() >= MIN_TILED {
            Tiles::new(&soa, speed_bound)
        } else {
            None
        };
        VortexField {
            background: current.background_mps,
            speed_bound,
            soa,
            tiles,
        }
    }

    /// The same field summed directly at every point, without tiles: the reference the
    /// tiles are tested and benchmarked against.
    pub fn direct(current: &CurrentSource) -> VortexField {
        VortexField {
            tiles: None,
            ..VortexField::new(current)
        }
    }

    /// What the tiles hold, or `None` where the field is summed directly.
    pub fn tile_stats(&self) -> Option<TileStats> {
        self.tiles.as_ref().map(Tiles::stats)
    }

    /// The direct sum at up to [`BLOCK`] points, background included.
    fn block(&self, xs: &[f64], ys: &[f64], u: &mut [f64], v: &mut [f64]) {
        let n = xs.len();
        let (ys, u, v) = (&ys[..n], &mut u[..n], &mut v[..n]);
        let s = &self.soa;
        u.fill(self.background[0]);
        v.fill(self.background[1]);
        // Far-field term of every vortex at every point: no branches but a select.
        for k in 0..s.cx.len() {
            let (cx, cy, a) = (s.cx[k], s.cy[k], s.a[k]);
            for i in 0..n {
                let dx = xs[i] - cx;
                let dy = ys[i] - cy;
                let r2 = dx * dx + dy * dy;
                let f = if r2 < R2_EPS { 0.0 } else { a / r2 };
                u[i] -= f * dy;
                v[i] += f * dx;
            }
        }
        // Near-field correction `-(a / r^2) exp(-r^2 / zeta^2)` where it is not negligible.
        let (mut x0, mut x1, mut y0, mut y1) = (xs[0], xs[0], ys[0], ys[0]);
        for i in 1..n {
            x0 = x0.min(xs[i]);
            x1 = x1.max(xs[i]);
            y0 = y0.min(ys[i]);
            y1 = y1.max(ys[i]);
        }
        for k in 0..s.cx.len() {
            let (cx, cy, cut2) = (s.cx[k], s.cy[k], s.cut2[k]);
            let bx = (x0 - cx).max(cx - x1).max(0.0);
            let by = (y0 - cy).max(cy - y1).max(0.0);
            if bx * bx + by * by >= cut2 {
                continue;
            }
            let (a, inv_z2) = (s.a[k], s.inv_z2[k]);
            for i in 0..n {
                let dx = xs[i] - cx;
                let dy = ys[i] - cy;
                let r2 = dx * dx + dy * dy;
                if r2 < cut2 && r2 >= R2_EPS {
                    let g = a / r2 * (-r2 * inv_z2).exp();
                    u[i] += g * dy;
                    v[i] -= g * dx;
                }
            }
        }
    }

    /// The points in runs that share a tile (tested against the tile's bounds, cheaper than
    /// locating each point); points outside the tiles summed directly.
    fn tiled(&self, tiles: &Tiles, xs: &[f64], ys: &[f64], u: &mut [f64], v: &mut [f64]) {
        let n = xs.len();
        let mut i = 0;
        while i < n {
            let mut j = i + 1;
            let (x, y) = (&xs[i..], &ys[i..]);
            match tiles.index(x[0], y[0]) {
                Some(t) => {
                    let [x0, x1, y0, y1] = tiles.bounds(t);
                    let inside = |k: usize| x[k] >= x0 && x[k] < x1 && y[k] >= y0 && y[k] < y1;
                    while j < n && j - i < RUN && inside(j - i) {
                        j += 1;
                    }
                    let (uu, vv) = (&mut u[i..j], &mut v[i..j]);
                    uu.fill(self.background[0]);
                    vv.fill(self.background[1]);
                    tiles.run(t, &x[..j - i], &y[..j - i], uu, vv);
                }
                None => {
                    while j < n && j - i < BLOCK && tiles.index(xs[j], ys[j]).is_none() {
                        j += 1;
                    }
                    let m = j - i;
                    self.block(&x[..m], &y[..m], &mut u[i..j], &mut v[i..j]);
                }
            }
            i = j;
        }
    }
}

impl CurrentField for VortexField {
    fn is_steady(&self) -> bool {
        true
    }

    fn speed_bound_mps(&self) -> f64 {
        self.speed_bound
    }

    fn velocities(&self, _t_s: f64, xs: &[f64], ys: &[f64], u: &mut [f64], v: &mut [f64]) {
        // The evaluators size the four slices together: a mismatch is a bug, never input.
        assert!(ys.len() == xs.len() && u.len() == xs.len() && v.len() == xs.len());
        if xs.is_empty() {
            return;
        }
        if let Some(tiles) = &self.tiles {
            self.tiled(tiles, xs, ys, u, v);
            return;
        }
        for (((x, y), u), v) in xs
            .chunks(BLOCK)
            .zip(ys.chunks(BLOCK))
            .zip(u.chunks_mut(BLOCK))
            .zip(v.chunks_mut(BLOCK))
        {
            self.block(x, y, u, v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::field::Vortex;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random field of `n` vortices: clustered and scattered centres, radii 0.5..4,
    /// strengths of both signs, a background.
    fn random_field(rng: &mut ChaCha8Rng, n: usize) -> CurrentSource {
        let mut c = CurrentSource {
            background_mps: [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)],
            ..CurrentSource::default()
        };
        for k in 0..n {
            let spread = if k % 4 == 0 { 5.0 } else { 100.0 };
            c.vortices.push(Vortex {
                center: [
                    40.0 + rng.random_range(-spread..spread),
                    60.0 + rng.random_range(-spread..spread),
                ],
                strength: rng.random_range(-20.0..20.0),
                radius: rng.random_range(0.5..4.0),
            });
        }
        c
    }

    /// Every point the tiles can meet: random ones inside and outside the tiles, runs along
    /// a line (as a path gives them), tile corners and edges, vortex centres.
    fn points(rng: &mut ChaCha8Rng, f: &VortexField, c: &CurrentSource) -> Vec<[f64; 2]> {
        let mut ps: Vec<[f64; 2]> = (0..3000)
            .map(|_| {
                [
                    rng.random_range(-120.0..200.0),
                    rng.random_range(-80.0..220.0),
                ]
            })
            .collect();
        let (x, y) = (rng.random_range(-60.0..40.0), rng.random_range(-60.0..40.0));
        ps.extend((0..2000).map(|i| [x + i as f64 * 0.09, y + i as f64 * 0.1]));
        if let Some(t) = &f.tiles {
            ps.extend(t.boundaries());
        }
        ps.extend(c.vortices.iter().map(|k| k.center));
        ps
    }

    #[test]
    fn tiles_match_the_literal_formula_everywhere() {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        for (trial, n) in [12, 30, 50, 200].into_iter().enumerate() {
            let c = random_field(&mut rng, n);
            let f = VortexField::new(&c);
            let stats = f
                .tile_stats()
                .expect("at least MIN_TILED vortices are tiled");
            assert!(stats.mean_near < n as f64 / 2.0, "{stats:?}");
            let ps = points(&mut rng, &f, &c);
            let (xs, ys): (Vec<f64>, Vec<f64>) = ps.iter().map(|p| (p[0], p[1])).unzip();
            let (mut u, mut v) = (vec![0.0; ps.len()], vec![0.0; ps.len()]);
            f.velocities(0.0, &xs, &ys, &mut u, &mut v);
            let bound = c.speed_bound_mps();
            for (i, p) in ps.iter().enumerate() {
                let want = c.velocity_direct(*p);
                let err = (u[i] - want[0]).hypot(v[i] - want[1]);
                // MODEL.md §12 asks 1e-9 of the reference; the tiles stay within 1e-13 of
                // the field's speed bound, and 1e-12 of the current where it is not tiny.
                let speed = want[0].hypot(want[1]);
                assert!(
                    err <= 1e-13 * bound && err <= 1e-12 * speed.max(1e-3 * bound),
                    "trial {trial}, point {i} {p:?}: {:?} against {want:?}",
                    [u[i], v[i]]
                );
            }
        }
    }

    /// The AVX2 build of the kernel and the SSE2 one give the same bits (no FMA, the same
    /// operations in the same order); on a processor without AVX2 only the latter runs.
    #[test]
    fn every_vector_width_gives_the_same_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let c = random_field(&mut rng, 50);
        let f = VortexField::new(&c);
        let tiles = f.tiles.as_ref().expect("50 vortices are tiled");
        let mut checked = 0;
        for _ in 0..2000 {
            let (x, y) = (
                rng.random_range(-60.0..140.0),
                rng.random_range(-40.0..160.0),
            );
            let Some(t) = tiles.index(x, y) else { continue };
            // A run of 13 points in the tile: one full group and a padded one either way.
            let xs: Vec<f64> = (0..13).map(|i| x + i as f64 * 1e-3).collect();
            let ys: Vec<f64> = (0..13).map(|i| y - i as f64 * 1e-3).collect();
            let mut a = (vec![0.0; 13], vec![0.0; 13]);
            tiles.run_lanes::<4>(t, &xs, &ys, &mut a.0, &mut a.1);
            let mut b = (vec![0.0; 13], vec![0.0; 13]);
            tiles.run_lanes::<8>(t, &xs, &ys, &mut b.0, &mut b.1);
            assert_eq!(a, b, "at ({x}, {y})");
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let mut c = (vec![0.0; 13], vec![0.0; 13]);
                // SAFETY: the processor has AVX2, as just checked.
                unsafe { tiles.run_avx2(t, &xs, &ys, &mut c.0, &mut c.1) };
                assert_eq!(a, c, "at ({x}, {y})");
            }
            checked += 1;
        }
        assert!(checked > 1000, "{checked} points in tiles");
    }

    #[test]
    fn tiled_and_direct_fields_agree_and_few_vortices_are_not_tiled() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let c = random_field(&mut rng, 50);
        let (tiled, direct) = (VortexField::new(&c), VortexField::direct(&c));
        assert!(tiled.tile_stats().is_some() && direct.tile_stats().is_none());
        for k in 0..100 {
            let p = [k as f64 * 1.3 - 20.0, 150.0 - k as f64 * 1.7];
            let (a, b) = (tiled.velocity(0.0, p), direct.velocity(0.0, p));
            assert!((a[0] - b[0]).hypot(a[1] - b[1]) <= 1e-13 * c.speed_bound_mps());
        }
        let few = random_field(&mut rng, MIN_TILED - 1);
        assert!(VortexField::new(&few).tile_stats().is_none());
        // A NaN point goes to the direct sum and gives NaN, never a panic.
        assert!(tiled.velocity(0.0, [f64::NAN, 1.0])[0].is_nan());
    }
}
