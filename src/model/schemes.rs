//! Control-point placement schemes (MODEL.md §7): how a gene vector
//! `[s_1, theta_1, ..., s_m, theta_m]` (s in metres from S, theta in radians from north,
//! clockwise) is bounded and turned into Cartesian control points. A 3-D scenario adds a
//! depth gene to every point, `[s_1, theta_1, z_1, ...]` (MODEL.md §19): the schemes' rules
//! for `s` and `theta` stay (ASD's annuli become shells spanning the depth range).

use rand::{Rng, RngExt};
use rayon::prelude::*;

use crate::model::scenario::Scenario;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Free space: every `s_j` anywhere in `[0, l]`.
    Fs,
    /// Concentric circles: `s_j = j l / (m + 1)` fixed; only the angles are searched.
    Cc,
    /// Annular space decomposition with `per_annulus` control points per annulus.
    Asd { per_annulus: usize },
    /// FS with room to go round: `s_j in [0, OPEN_REACH l]` (a route around an obstacle
    /// near D may need control points beyond D's distance). Beyond MODEL.md: the `auto`
    /// preset's scheme, with bearing bounds it takes from the graph baseline's route.
    Open,
}

pub use crate::model::reach::OPEN_REACH;

impl Scheme {
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::Fs => "fs",
            Scheme::Cc => "cc",
            Scheme::Asd { .. } => "asd",
            Scheme::Open => "open",
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SchemeError {
    #[error(
        "ASD needs the control points ({m}) to divide evenly into annuli of {q} \
         (m % q == 0); choose another --per-annulus"
    )]
    NotDivisible { m: usize, q: usize },
    #[error("--per-annulus must be at least 1")]
    ZeroPerAnnulus,
}

/// A scheme applied to a scenario: per-gene bounds and the gene -> point map.
#[derive(Debug, Clone)]
pub struct Encoding {
    pub scheme: Scheme,
    pub m: usize,
    /// Genes per control point, as many as its coordinates: 2, one more with depth, one
    /// more (last) where speed is a gene.
    pub dims: usize,
    start: [f64; 2],
    cell_size_m: f64,
    /// Lower and upper bound of every gene.
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Encoding {
    pub fn new(scenario: &Scenario, scheme: Scheme) -> Result<Encoding, SchemeError> {
        let m = scenario.path.control_points;
        let l = scenario.straight_distance_m();
        let [t0, t1] = scenario.path.theta_deg.map(f64::to_radians);
        let dims = scenario.dims();
        let (mut lo, mut hi) = (Vec::with_capacity(dims * m), Vec::with_capacity(dims * m));
        for j in 1..=m {
            let (s_lo, s_hi) = match scheme {
                Scheme::Fs => (0.0, l),
                Scheme::Open => (0.0, OPEN_REACH * l),
                Scheme::Cc => {
                    let r = j as f64 * l / (m + 1) as f64;
                    (r, r)
                }
                Scheme::Asd { per_annulus: q } => {
                    if q == 0 {
                        return Err(SchemeError::ZeroPerAnnulus);
                    }
                    if !m.is_multiple_of(q) {
                        return Err(SchemeError::NotDivisible { m, q });
                    }
                    let omega = (m / q) as f64;
                    let a = j.div_ceil(q) as f64;
                    ((a - 1.0) * l / omega, a * l / omega)
                }
            };
            lo.extend([s_lo, t0]);
            hi.extend([s_hi, t1]);
            if let Some(d) = &scenario.depth {
                lo.push(d.bounds_m[0]);
                hi.push(d.bounds_m[1]);
            }
            if let Some([v_lo, v_hi]) = scenario.endurance.speed_range_mps {
                lo.push(v_lo);
                hi.push(v_hi);
            }
        }
        Ok(Encoding {
            scheme,
            m,
            dims,
            start: scenario.start,
            cell_size_m: scenario.domain.cell_size_m,
            lo,
            hi,
        })
    }

    pub fn genes(&self) -> usize {
        self.dims * self.m
    }

    /// Whether gene `d` is searched at all (CC fixes the radii).
    pub fn is_free(&self, d: usize) -> bool {
        self.hi[d] > self.lo[d]
    }

    /// The free genes scaled to `[0, 1]` by their bounds, where the local searches work.
    pub fn unit_box(&self) -> UnitBox {
        let free: Vec<usize> = (0..self.genes()).filter(|&d| self.is_free(d)).collect();
        UnitBox {
            lo: free.iter().map(|&d| self.lo[d]).collect(),
            width: free.iter().map(|&d| self.hi[d] - self.lo[d]).collect(),
            free,
        }
    }

    /// Uniform draw of one gene within its bounds.
    pub fn draw_gene<R: Rng + ?Sized>(&self, d: usize, rng: &mut R) -> f64 {
        if self.is_free(d) {
            self.lo[d] + rng.random::<f64>() * (self.hi[d] - self.lo[d])
        } else {
            self.lo[d]
        }
    }

    /// Fills `genes` (a multiple of [`Encoding::genes`] long) uniformly within the bounds.
    pub fn random_genes<R: Rng + ?Sized>(&self, rng: &mut R, genes: &mut [f64]) {
        let n = self.genes();
        for (i, g) in genes.iter_mut().enumerate() {
            *g = self.draw_gene(i % n, rng);
        }
    }

    /// Cartesian control points (cells) of one or more gene vectors.
    pub fn to_points(&self, genes: &[f64], points: &mut [f64]) {
        assert_eq!(genes.len(), points.len());
        // A sin and a cos per control point: at a million paths, 12 million of each, so
        // shared over the threads (each point on its own: the result is the same).
        // The depth gene and the speed gene, where there are, are the point's depth and
        // speed as they are.
        let d = self.dims;
        genes
            .par_chunks_exact(d)
            .zip(points.par_chunks_exact_mut(d))
            .with_min_len(4096)
            .for_each(|(g, p)| {
                let s = g[0] / self.cell_size_m;
                p[0] = self.start[0] + s * g[1].sin();
                p[1] = self.start[1] + s * g[1].cos();
                p[2..].copy_from_slice(&g[2..]);
            });
    }
}

/// An encoding's free genes scaled to `[0, 1]` by their bounds (fixed genes, CC's radii,
/// left out): the local searches (L-BFGS, CMA-ES) work there, so that one step length
/// means the same share of every gene's range, whether a distance in metres or a bearing.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitBox {
    free: Vec<usize>,
    lo: Vec<f64>,
    width: Vec<f64>,
}

impl UnitBox {
    /// How many genes are free.
    pub fn len(&self) -> usize {
        self.free.len()
    }

    pub fn is_empty(&self) -> bool {
        self.free.is_empty()
    }

    /// The free genes of `genes` (one gene vector), each in `[0, 1]`.
    pub fn to_unit<'a>(&'a self, genes: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        self.free
            .iter()
            .zip(&self.lo)
            .zip(&self.width)
            .map(|((&d, lo), w)| ((genes[d] - lo) / w).clamp(0.0, 1.0))
    }

    /// Writes the free genes of `genes` from `unit` (each clamped into `[0, 1]`); the fixed
    /// ones are left as they are.
    pub fn set_genes(&self, unit: impl IntoIterator<Item = f64>, genes: &mut [f64]) {
        for (((&d, lo), w), u) in self.free.iter().zip(&self.lo).zip(&self.width).zip(unit) {
            genes[d] = lo + u.clamp(0.0, 1.0) * w;
        }
    }
}

impl Encoding {
    /// The genes of `points` (`m` control points, cells): each point's distance from S (m)
    /// and bearing (rad), the bearing taken within a turn of the angle bounds' centre, then
    /// clamped into the bounds. The inverse of [`Encoding::to_points`] for points within
    /// the bounds; for others, the nearest genes the scheme allows.
    pub fn to_genes(&self, points: &[f64]) -> Vec<f64> {
        let d = self.dims;
        let mut genes = Vec::with_capacity(points.len());
        for (j, p) in points.chunks_exact(d).enumerate() {
            let (dx, dy) = (p[0] - self.start[0], p[1] - self.start[1]);
            let s = dx.hypot(dy) * self.cell_size_m;
            let (lo, hi) = (self.lo[d * j + 1], self.hi[d * j + 1]);
            let mid = 0.5 * (lo + hi);
            let tau = std::f64::consts::TAU;
            let mut theta = dx.atan2(dy);
            theta += ((mid - theta) / tau).round() * tau;
            genes.push(s.clamp(self.lo[d * j], self.hi[d * j]));
            genes.push(theta.clamp(lo, hi));
            for (k, &x) in p.iter().enumerate().skip(2) {
                genes.push(x.clamp(self.lo[d * j + k], self.hi[d * j + k]));
            }
        }
        genes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::open_scenario;

    #[test]
    fn the_unit_box_scales_free_genes_and_leaves_fixed_ones() {
        let sc = open_scenario(4);
        let e = Encoding::new(&sc, Scheme::Cc).unwrap();
        let b = e.unit_box();
        // CC fixes the four radii: the four bearings are free.
        assert_eq!(b.len(), 4);
        let mid: Vec<f64> = (0..8).map(|d| 0.5 * (e.lo[d] + e.hi[d])).collect();
        assert!(b.to_unit(&mid).all(|u| (u - 0.5).abs() < 1e-12));
        // Written back, clamped into the box; the radii untouched.
        let mut g = mid.clone();
        b.set_genes([0.0, 1.0, -3.0, 7.0], &mut g);
        let free: Vec<usize> = (0..8).filter(|&d| e.is_free(d)).collect();
        assert_eq!(free, [1, 3, 5, 7]);
        for (k, &d) in free.iter().enumerate() {
            let want = if k % 2 == 0 { e.lo[d] } else { e.hi[d] };
            assert_eq!(g[d], want, "gene {d}");
        }
        for d in [0, 2, 4, 6] {
            assert_eq!(g[d], mid[d]);
        }
        let u: Vec<f64> = b.to_unit(&g).collect();
        assert_eq!(u, [0.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn genes_of_points_invert_to_points_within_the_bounds() {
        let sc = open_scenario(4);
        let e = Encoding::new(&sc, Scheme::Fs).unwrap();
        let genes = [1000.0, 0.1, 20000.0, 0.7, 35000.0, 1.2, 50000.0, 0.9];
        let mut pts = vec![0.0; 8];
        e.to_points(&genes, &mut pts);
        let back = e.to_genes(&pts);
        for (a, b) in back.iter().zip(&genes) {
            assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{back:?}");
        }
        // A point behind S is clamped into the bounds.
        let g = e.to_genes(&[0.0, 0.0, 2.0, 2.0, 3.0, 3.0, 1.0, -5.0]);
        assert!(g.iter().zip(&e.lo).all(|(x, lo)| x >= lo));
        assert!(g.iter().zip(&e.hi).all(|(x, hi)| x <= hi));
    }

    #[test]
    fn asd_bounds_are_the_annuli() {
        let sc = open_scenario(12);
        let l = sc.straight_distance_m();
        let e = Encoding::new(&sc, Scheme::Asd { per_annulus: 2 }).unwrap();
        // omega = 6 annuli; control points 3 and 4 (1-based) share annulus 2: [l/6, 2l/6].
        for j in [3usize, 4] {
            assert!((e.lo[2 * (j - 1)] - l / 6.0).abs() < 1e-9);
            assert!((e.hi[2 * (j - 1)] - l / 3.0).abs() < 1e-9);
        }
        assert!(matches!(
            Encoding::new(&sc, Scheme::Asd { per_annulus: 5 }),
            Err(SchemeError::NotDivisible { m: 12, q: 5 })
        ));
    }

    #[test]
    fn cc_radii_are_fixed_and_fs_spans_l() {
        let sc = open_scenario(3);
        let l = sc.straight_distance_m();
        let cc = Encoding::new(&sc, Scheme::Cc).unwrap();
        assert_eq!(cc.lo[2], cc.hi[2]);
        assert!((cc.lo[2] - l / 2.0).abs() < 1e-9);
        assert!(!cc.is_free(0) && cc.is_free(1));
        let fs = Encoding::new(&sc, Scheme::Fs).unwrap();
        assert_eq!((fs.lo[4], fs.hi[4]), (0.0, l));
    }

    #[test]
    fn bearing_is_from_north_clockwise() {
        let sc = open_scenario(1);
        let e = Encoding::new(&sc, Scheme::Fs).unwrap();
        let mut p = [0.0; 2];
        // 2000 m due east (90 deg) of the start (1, 1): (3, 1).
        e.to_points(&[2000.0, std::f64::consts::FRAC_PI_2], &mut p);
        assert!((p[0] - 3.0).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
        e.to_points(&[2000.0, 0.0], &mut p);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 3.0).abs() < 1e-12);
    }
}
