//! Where a point is on a curvilinear grid (MODEL.md §17): nodes placed one by one in the
//! domain's frame, a point interpolated in the quadrilateral of four neighbouring nodes that
//! holds it by the inverse bilinear map of that quadrilateral.
//!
//! A lookup must stay O(1) for the evaluator's hot loop, so the domain is covered by square
//! buckets, each listing the quadrilaterals whose bounding box meets it; a point tests only
//! its bucket's few. The WGSL twin is `curvi_locate` in `shaders/evaluate.wgsl`, which reads
//! the same buckets.

/// The bilinear coordinates `(fx, fy)` in `[0, 1]^2` of `p` in the quadrilateral
/// `p00, p10, p01, p11` (corners at `(i, j)`, `(i+1, j)`, `(i, j+1)`, `(i+1, j+1)`), where
/// `p` lies in it (within `1e-9` of its edges); `None` outside.
///
/// The bilinear map `p(fx, fy) = p00 + e fx + f fy + g fx fy` (e, f the edges from p00, g
/// the twist) is inverted by eliminating `fx`: a quadratic in `fy`.
pub fn inverse_bilinear(
    p00: [f64; 2],
    p10: [f64; 2],
    p01: [f64; 2],
    p11: [f64; 2],
    p: [f64; 2],
) -> Option<(f64, f64)> {
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let e = [p10[0] - p00[0], p10[1] - p00[1]];
    let f = [p01[0] - p00[0], p01[1] - p00[1]];
    let g = [
        p00[0] - p10[0] + p11[0] - p01[0],
        p00[1] - p10[1] + p11[1] - p01[1],
    ];
    let h = [p[0] - p00[0], p[1] - p00[1]];
    let k2 = cross(g, f);
    let k1 = cross(e, f) + cross(h, g);
    let k0 = cross(h, e);
    let scale = cross(e, f).abs().max(1e-300);
    const TOL: f64 = 1e-9;
    let inside = |x: f64| (-TOL..=1.0 + TOL).contains(&x);
    let fx_of = |fy: f64| {
        let dx = e[0] + g[0] * fy;
        let dy = e[1] + g[1] * fy;
        if dx.abs() >= dy.abs() {
            (h[0] - f[0] * fy) / dx
        } else {
            (h[1] - f[1] * fy) / dy
        }
    };
    let accept = |fy: f64| {
        let fx = fx_of(fy);
        (fx.is_finite() && inside(fx) && inside(fy))
            .then(|| (fx.clamp(0.0, 1.0), fy.clamp(0.0, 1.0)))
    };
    if k2.abs() <= 1e-12 * scale {
        // A parallelogram-like cell: the quadratic is linear.
        return accept(-k0 / k1);
    }
    let disc = k1 * k1 - 4.0 * k0 * k2;
    if disc < 0.0 {
        return None;
    }
    // The two roots without cancellation (k2 is small on a near-parallelogram, where
    // (-k1 + w) / 2 k2 would lose most of its digits); the one in [0, 1] is the point's.
    let q = -0.5 * (k1 + k1.signum() * disc.sqrt());
    let (r1, r2) = (k0 / q, q / k2);
    accept(r1).or_else(|| accept(r2))
}

/// A curvilinear grid's node positions and the bucket index over the domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Curvilinear {
    pub nx: usize,
    pub ny: usize,
    /// Node positions in cells, `[j][i]`.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Bucket side, cells; the buckets tile `[0, width] x [0, height]` from (0, 0).
    pub bucket_size: f64,
    /// Buckets along x and y.
    pub buckets: [usize; 2],
    /// Bucket `b`'s quadrilaterals are `quads[start[b]..start[b + 1]]`, each `j * (nx - 1) + i`,
    /// in increasing order (so a point on a shared edge belongs to the first).
    pub start: Vec<u32>,
    pub quads: Vec<u32>,
    /// Where node (0, 0) is in the file, `[i, j]`: a window of the file's nodes.
    pub offset: [usize; 2],
}

/// At most this many buckets: a few per quadrilateral of a NorKyst-sized window.
const MAX_BUCKETS: usize = 1 << 20;

impl Curvilinear {
    /// The grid of `nx x ny` nodes at `(x, y)` (cells, `[j][i]`), indexed over the domain
    /// `[0, extent[0]] x [0, extent[1]]`. Fails, naming the quadrilateral by its nodes'
    /// indices plus `offset` (where the window starts in the file), when one folds (is not
    /// convex with the orientation of the others).
    pub fn new(
        nx: usize,
        ny: usize,
        x: Vec<f64>,
        y: Vec<f64>,
        extent: [f64; 2],
        offset: [usize; 2],
    ) -> Result<Curvilinear, String> {
        if nx < 2 || ny < 2 {
            return Err(format!(
                "{nx} x {ny} nodes; a curvilinear grid needs at least 2 x 2"
            ));
        }
        let at = |i: usize, j: usize| [x[j * nx + i], y[j * nx + i]];
        let mut sign = 0.0;
        let mut side_sum = 0.0;
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let c = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                for k in 0..4 {
                    let (a, b, d) = (c[k], c[(k + 1) % 4], c[(k + 2) % 4]);
                    let turn = (b[0] - a[0]) * (d[1] - b[1]) - (b[1] - a[1]) * (d[0] - b[0]);
                    if sign == 0.0 && turn != 0.0 {
                        sign = turn.signum();
                    }
                    if (turn * sign).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                        let (a, b) = (i + offset[0], j + offset[1]);
                        return Err(format!(
                            "the cell between nodes (xi {a}, eta {b}) and (xi {}, eta {}) folds \
                             (it is not convex, or is turned against its neighbours)",
                            a + 1,
                            b + 1
                        ));
                    }
                }
                side_sum += (c[1][0] - c[0][0]).hypot(c[1][1] - c[0][1])
                    + (c[3][0] - c[0][0]).hypot(c[3][1] - c[0][1]);
            }
        }
        let quads = (nx - 1) * (ny - 1);
        let mean_side = side_sum / (2 * quads) as f64;
        let area = extent[0].max(1e-9) * extent[1].max(1e-9);
        let bucket_size = mean_side.max((area / MAX_BUCKETS as f64).sqrt());
        let bx = ((extent[0] / bucket_size).ceil() as usize).max(1);
        let by = ((extent[1] / bucket_size).ceil() as usize).max(1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bx * by];
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let c = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                let lo = [0, 1].map(|d| c.iter().map(|p| p[d]).fold(f64::INFINITY, f64::min));
                let hi = [0, 1].map(|d| c.iter().map(|p| p[d]).fold(f64::NEG_INFINITY, f64::max));
                if hi[0] < 0.0 || hi[1] < 0.0 || lo[0] > extent[0] || lo[1] > extent[1] {
                    continue;
                }
                let b = |v: f64, n: usize| ((v / bucket_size).floor().max(0.0) as usize).min(n - 1);
                for yb in b(lo[1], by)..=b(hi[1], by) {
                    for xb in b(lo[0], bx)..=b(hi[0], bx) {
                        lists[yb * bx + xb].push((j * (nx - 1) + i) as u32);
                    }
                }
            }
        }
        let mut start = Vec::with_capacity(lists.len() + 1);
        let mut flat = Vec::new();
        start.push(0u32);
        for l in lists {
            flat.extend(l);
            start.push(flat.len() as u32);
        }
        Ok(Curvilinear {
            nx,
            ny,
            x,
            y,
            bucket_size,
            buckets: [bx, by],
            start,
            quads: flat,
            offset,
        })
    }

    /// The quadrilateral holding `p` (cells, within the domain) and the point's bilinear
    /// coordinates in it: `(i, fx, j, fy)`; `None` where no quadrilateral holds it.
    #[inline]
    pub fn locate(&self, p: [f64; 2]) -> Option<(usize, f64, usize, f64)> {
        let [bx, by] = self.buckets;
        let xb = ((p[0] / self.bucket_size).floor().max(0.0) as usize).min(bx - 1);
        let yb = ((p[1] / self.bucket_size).floor().max(0.0) as usize).min(by - 1);
        let b = yb * bx + xb;
        let nx = self.nx;
        let at = |n: usize| [self.x[n], self.y[n]];
        for &q in &self.quads[self.start[b] as usize..self.start[b + 1] as usize] {
            let (i, j) = (q as usize % (nx - 1), q as usize / (nx - 1));
            let n = j * nx + i;
            if let Some((fx, fy)) =
                inverse_bilinear(at(n), at(n + 1), at(n + nx), at(n + nx + 1), p)
            {
                return Some((i, fx, j, fy));
            }
        }
        None
    }

    /// A point of the domain no quadrilateral holds, where there is one: checked on a lattice
    /// a fifth of a bucket apart, edges and corners included.
    pub fn uncovered(&self, extent: [f64; 2]) -> Option<[f64; 2]> {
        let step = self.bucket_size / 5.0;
        let n = |e: f64| ((e / step).ceil() as usize).max(1);
        let (nx, ny) = (n(extent[0]), n(extent[1]));
        (0..=ny)
            .flat_map(|b| (0..=nx).map(move |a| (a, b)))
            .map(|(a, b)| {
                [
                    (a as f64 * step).min(extent[0]),
                    (b as f64 * step).min(extent[1]),
                ]
            })
            .find(|&p| self.locate(p).is_none())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_bilinear_inverts_the_bilinear_map() {
        let (p00, p10, p01, p11) = ([0.0, 0.0], [4.0, 1.0], [0.5, 3.0], [5.0, 5.0]);
        for &(fx, fy) in &[
            (0.0, 0.0),
            (0.3, 0.7),
            (1.0, 0.25),
            (0.999, 1.0),
            (0.5, 0.5),
        ] {
            let p = [0, 1].map(|d| {
                (1.0 - fx) * (1.0 - fy) * p00[d]
                    + fx * (1.0 - fy) * p10[d]
                    + (1.0 - fx) * fy * p01[d]
                    + fx * fy * p11[d]
            });
            let (a, b) = inverse_bilinear(p00, p10, p01, p11, p).unwrap();
            assert!(
                (a - fx).abs() < 1e-12 && (b - fy).abs() < 1e-12,
                "{fx} {fy}: {a} {b}"
            );
        }
        assert!(inverse_bilinear(p00, p10, p01, p11, [-0.1, 0.0]).is_none());
        assert!(inverse_bilinear(p00, p10, p01, p11, [5.1, 5.0]).is_none());
        // A rectangle: the linear case.
        let r = inverse_bilinear([1.0, 1.0], [3.0, 1.0], [1.0, 2.0], [3.0, 2.0], [2.5, 1.25]);
        assert_eq!(r, Some((0.75, 0.25)));
    }

    #[test]
    fn a_rotated_grid_is_located_by_its_buckets_and_a_fold_is_refused() {
        // Nodes of a lattice rotated by 30 degrees, spacing 2, covering [0, 10]^2.
        let (nx, ny) = (12, 12);
        let (s, c) = 30f64.to_radians().sin_cos();
        let mut x = Vec::new();
        let mut y = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let (a, b) = (i as f64 * 2.0 - 4.0, j as f64 * 2.0 - 8.0);
                x.push(a * c - b * s);
                y.push(a * s + b * c);
            }
        }
        let g = Curvilinear::new(nx, ny, x.clone(), y.clone(), [10.0, 10.0], [0, 0]).unwrap();
        assert_eq!(g.uncovered([10.0, 10.0]), None);
        for p in [[0.0, 0.0], [3.3, 7.1], [10.0, 10.0], [9.99, 0.01]] {
            let (i, fx, j, fy) = g.locate(p).unwrap();
            // Back in the lattice's own coordinates, the point is node (i + fx, j + fy).
            let a = p[0] * c + p[1] * s;
            let b = -p[0] * s + p[1] * c;
            assert!(((a + 4.0) / 2.0 - (i as f64 + fx)).abs() < 1e-9, "{p:?}");
            assert!(((b + 8.0) / 2.0 - (j as f64 + fy)).abs() < 1e-9, "{p:?}");
        }
        // A domain larger than the grid has points no cell holds.
        assert!(
            Curvilinear::new(nx, ny, x.clone(), y.clone(), [30.0, 10.0], [0, 0])
                .unwrap()
                .uncovered([30.0, 10.0])
                .is_some()
        );
        // Swapping two nodes folds the cells around them.
        let (mut x2, mut y2) = (x, y);
        x2.swap(5 * nx + 5, 5 * nx + 6);
        y2.swap(5 * nx + 5, 5 * nx + 6);
        let e = Curvilinear::new(nx, ny, x2, y2, [10.0, 10.0], [0, 0]).unwrap_err();
        assert!(e.contains("folds"), "{e}");
    }
}
