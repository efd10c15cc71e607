//! `shaders/evaluate.wgsl` on the CPU, function for function, in f32 as the shader computes:
//! the executable spec of what the GPU does (vello's CPU shaders are the model). It reads
//! the same packed data (`gpu::pack`), walks a path's segments in tiles of [`WG`] and scans
//! each tile with the same Hillis–Steele steps in the same order, so it differs from the
//! device only where the device's `exp`, `sqrt` or fused multiply-adds round differently.
//! The f64 stages of the parent module are the model's reference; this port is what the
//! shader is compared with stage by stage, with or without a GPU.
#![allow(clippy::needless_range_loop)] // Keeps the loops comparable with the shader's.

use crate::evaluation::gpu::layout::{
    COLLISION, EXP_CUTOFF_F32, GRID_UNSTEADY, INFEASIBLE, LAND, OUT_OF_DOMAIN, PathResult,
    TOO_STEEP, WORKGROUP_SIZE,
};
use crate::evaluation::gpu::pack::Packed;

/// Invocations per workgroup (`WG`).
pub const WG: usize = WORKGROUP_SIZE as usize;
const R2_EPS: f32 = 1e-12;
const MIN_GROUND_SPEED: f32 = 1e-9;

type Vec2 = [f32; 2];

/// `stride`: coordinates per control point, the depth in 3-D and the speed where it is a gene
/// after `x, y`.
fn stride(p: &Packed) -> u32 {
    p.params.dims + p.params.speeds
}

/// `polygon_point`: point `j` of `[S, p_1..p_m, D]`, relative to S; `cps` holds one path's
/// control points, [`stride`] coordinates each, as the shader's buffer does.
fn polygon_point(p: &Packed, cps: &[f32], j: u32) -> Vec2 {
    if j == 0 {
        return [0.0, 0.0];
    }
    if j == p.params.m + 1 {
        return p.params.goal;
    }
    let k = ((j - 1) * stride(p)) as usize;
    [cps[k], cps[k + 1]]
}

/// `polygon_depth`: the depth of polygon point `j` (3-D only).
fn polygon_depth(p: &Packed, cps: &[f32], j: u32) -> f32 {
    if j == 0 {
        return p.params.start_z;
    }
    if j == p.params.m + 1 {
        return p.params.goal_z;
    }
    cps[((j - 1) * stride(p) + 2) as usize]
}

/// `polygon_speed`: point `j` of the speed polygon `[v_1, v_1, .., v_m, v_m]`, m/s.
fn polygon_speed(p: &Packed, cps: &[f32], j: u32) -> f32 {
    let q = j.clamp(1, p.params.m);
    cps[((q - 1) * stride(p) + p.params.dims) as usize]
}

/// `segment_speed`: segment `seg`'s through-water speed, the speed spline's row after the
/// path points' (MODEL.md §21).
pub fn segment_speed(p: &Packed, cps: &[f32], seg: u32) -> f32 {
    let w = p.params.degree + 1;
    let row = p.params.n_points + seg;
    let first = p.first[row as usize];
    let mut v = 0.0f32;
    for j in 0..w {
        v += p.weights[(row * w + j) as usize] * polygon_speed(p, cps, first + j);
    }
    v
}

/// `spline_depth`: stage 1 in depth, the depth of path point `K_i` (0 in 2-D).
pub fn spline_depth(p: &Packed, cps: &[f32], i: u32) -> f32 {
    if p.params.dims != 3 {
        return 0.0;
    }
    if i == 0 {
        return p.params.start_z;
    }
    if i == p.params.n_points - 1 {
        return p.params.goal_z;
    }
    let w = p.params.degree + 1;
    let first = p.first[i as usize];
    let mut z = 0.0f32;
    for j in 0..w {
        z += p.weights[(i * w + j) as usize] * polygon_depth(p, cps, first + j);
    }
    z
}

/// `spline_point`: stage 1, path point `K_i` from the basis weights.
pub fn spline_point(p: &Packed, cps: &[f32], i: u32) -> Vec2 {
    if i == 0 {
        return [0.0, 0.0];
    }
    if i == p.params.n_points - 1 {
        return p.params.goal;
    }
    let w = p.params.degree + 1;
    let first = p.first[i as usize];
    let mut q = [0.0f32; 2];
    for j in 0..w {
        let wt = p.weights[(i * w + j) as usize];
        let c = polygon_point(p, cps, first + j);
        q[0] += wt * c[0];
        q[1] += wt * c[1];
    }
    q
}

/// `grid_locate`: the cell of the increasing axis at `off` (n nodes) holding `x`, and the
/// fraction across it.
fn grid_locate(p: &Packed, off: u32, n: u32, x: f32) -> (u32, f32) {
    let g = &p.grid;
    let (mut lo, mut hi) = (0u32, n);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if g[(off + mid) as usize] <= x {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    let i = lo.clamp(1, n - 1) - 1;
    let a = g[(off + i) as usize];
    (i, (x - a) / (g[(off + i + 1) as usize] - a))
}

/// How far outside a quadrilateral (in fractions of it) a point still counts as inside, in
/// f32: a point on a shared edge must land in one of the two.
const CURVI_TOL: f32 = 1e-4;

/// `inverse_bilinear`: the bilinear coordinates of `q` in the quadrilateral `c00, c10, c01,
/// c11`, where it lies in it (the quadratic's roots in the cancellation-free form, which
/// also covers the parallelogram, `k2 = 0`, without a branch).
fn inverse_bilinear(c00: Vec2, c10: Vec2, c01: Vec2, c11: Vec2, q: Vec2) -> Option<(f32, f32)> {
    let cross = |a: Vec2, b: Vec2| a[0] * b[1] - a[1] * b[0];
    let e = [c10[0] - c00[0], c10[1] - c00[1]];
    let f = [c01[0] - c00[0], c01[1] - c00[1]];
    let g = [
        c00[0] - c10[0] + c11[0] - c01[0],
        c00[1] - c10[1] + c11[1] - c01[1],
    ];
    let h = [q[0] - c00[0], q[1] - c00[1]];
    let k2 = cross(g, f);
    let k1 = cross(e, f) + cross(h, g);
    let k0 = cross(h, e);
    let disc = k1 * k1 - 4.0 * k0 * k2;
    if disc < 0.0 {
        return None;
    }
    let sq = -0.5 * (k1 + if k1 >= 0.0 { disc.sqrt() } else { -disc.sqrt() });
    let inside = |x: f32| (-CURVI_TOL..=1.0 + CURVI_TOL).contains(&x);
    for r in 0..2 {
        let fy = if r == 0 { k0 / sq } else { sq / k2 };
        let dx = e[0] + g[0] * fy;
        let dy = e[1] + g[1] * fy;
        let fx = if dx.abs() >= dy.abs() {
            (h[0] - f[0] * fy) / dx
        } else {
            (h[1] - f[1] * fy) / dy
        };
        if inside(fx) && inside(fy) {
            return Some((fx.clamp(0.0, 1.0), fy.clamp(0.0, 1.0)));
        }
    }
    None
}

/// `curvi_locate`: a curvilinear grid's quadrilateral holding `q` (relative to S, clamped to
/// the domain), through the point's bucket, lowest index first: `(i, fx, j, fy)`.
fn curvi_locate(p: &Packed, q: Vec2) -> Option<(u32, f32, u32, f32)> {
    let g = &p.grid;
    let (nx, ny, nt) = (p.params.grid_nx, p.params.grid_ny, p.params.grid_frames);
    let idx = (2 * nx * ny + nt + 2 * nt * nx * ny + (nx - 1) * (ny - 1)) as usize;
    let (bx, by) = (g[idx].to_bits(), g[idx + 1].to_bits());
    let lo = p.params.domain_lo;
    let size = p.params.grid_bucket;
    let xb = (((q[0] - lo[0]) / size).floor().max(0.0) as u32).min(bx - 1);
    let yb = (((q[1] - lo[1]) / size).floor().max(0.0) as u32).min(by - 1);
    let b = idx + 2 + (yb * bx + xb) as usize;
    let quads = idx + 2 + (bx * by + 1) as usize;
    let node = |n: u32| [g[n as usize], g[(nx * ny + n) as usize]];
    for k in g[b].to_bits()..g[b + 1].to_bits() {
        let cell = g[quads + k as usize].to_bits();
        let (i, j) = (cell % (nx - 1), cell / (nx - 1));
        let n = j * nx + i;
        if let Some((fx, fy)) =
            inverse_bilinear(node(n), node(n + 1), node(n + nx), node(n + nx + 1), q)
        {
            return Some((i, fx, j, fy));
        }
    }
    None
}

/// A grid cell and the fractions across it: `(i, fx, j, fy)`.
type GridCell = (u32, f32, u32, f32);

/// `grid_cell`: the cell holding `q` (relative to S, clamped to the domain); `None` where no
/// cell holds it (on a curvilinear grid).
fn grid_cell(p: &Packed, q: Vec2) -> Option<GridCell> {
    let (lo, hi) = (p.params.domain_lo, p.params.domain_hi);
    let q = [q[0].clamp(lo[0], hi[0]), q[1].clamp(lo[1], hi[1])];
    if p.params.grid_curvi == 1 {
        return curvi_locate(p, q);
    }
    let (nx, ny) = (p.params.grid_nx, p.params.grid_ny);
    let (ix, fx) = grid_locate(p, 0, nx, q[0]);
    let (iy, fy) = grid_locate(p, nx, ny, q[1]);
    Some((ix, fx, iy, fy))
}

/// `grid_geo`: where the frame times begin, after the nodes.
fn grid_geo(p: &Packed) -> u32 {
    let (nx, ny) = (p.params.grid_nx, p.params.grid_ny);
    if p.params.grid_curvi == 1 {
        2 * nx * ny
    } else {
        nx + ny
    }
}

/// `level_uv`: where depth level `k`'s `(u, v)` frames begin (its land right after them);
/// an ensemble's member `p.member > 0` (the shader's per-invocation `member`) has its own.
fn level_uv(p: &Packed, k: u32) -> u32 {
    let (nx, ny, nt) = (p.params.grid_nx, p.params.grid_ny, p.params.grid_frames);
    let block = 2 * nt * nx * ny + (nx - 1) * (ny - 1);
    if p.member != 0 {
        let levels = p.params.grid_levels.max(1);
        return p.params.members_base + ((p.member - 1) * levels + k) * block;
    }
    if k == 0 {
        return grid_geo(p) + nt;
    }
    p.params.levels_base + p.params.grid_levels + (k - 1) * block
}

/// `grid_values`: level `level`'s current in `cell` at `t`, and whether the cell has a land
/// corner.
fn grid_values(p: &Packed, cell: GridCell, t: f32, level: u32) -> (Vec2, bool) {
    let g = &p.grid;
    let (nx, ny, nt) = (p.params.grid_nx, p.params.grid_ny, p.params.grid_frames);
    let (ix, fx, iy, fy) = cell;
    let uv0 = level_uv(p, level);
    let land = uv0 + 2 * nt * nx * ny;
    if g[(land + iy * (nx - 1) + ix) as usize] != 0.0 {
        return ([0.0, 0.0], true);
    }
    let t0 = grid_geo(p);
    let (mut k0, mut k1, mut w) = (0, 0, 0.0f32);
    if nt > 1 && t > g[t0 as usize] {
        if t >= g[(t0 + nt - 1) as usize] {
            (k0, k1) = (nt - 1, nt - 1);
        } else {
            let (i, f) = grid_locate(p, t0, nt, t);
            (k0, k1, w) = (i, i + 1, f);
        }
    }
    let n00 = iy * nx + ix;
    let mut v = [0.0f32; 2];
    for s in 0..2u32 {
        let k = if s == 1 { k1 } else { k0 };
        let ws = if s == 1 { w } else { 1.0 - w };
        if ws == 0.0 && s == 1 {
            break;
        }
        let b = (uv0 + 2 * (k * nx * ny + n00)) as usize;
        let r = b + 2 * nx as usize;
        for c in 0..2 {
            let lo = (1.0 - fx) * g[b + c] + fx * g[b + 2 + c];
            let up = (1.0 - fx) * g[r + c] + fx * g[r + 2 + c];
            v[c] += ws * ((1.0 - fy) * lo + fy * up);
        }
    }
    (v, false)
}

/// `grid_sample`: the grid's current at `q` (relative to S) at `t`, and whether it is land
/// (or, on a curvilinear grid, in no cell).
pub fn grid_sample(p: &Packed, q: Vec2, t: f32) -> (Vec2, bool) {
    match grid_cell(p, q) {
        Some(cell) => grid_values(p, cell, t, 0),
        None => ([0.0, 0.0], true),
    }
}

/// `level_bracket`: the z-level grid's levels about `z` and the second's weight; `None`
/// below the deepest.
fn level_bracket(p: &Packed, z: f32) -> Option<(u32, u32, f32)> {
    let (n, d) = (p.params.grid_levels, p.params.levels_base as usize);
    let depth = |k: u32| p.grid[d + k as usize];
    if z <= depth(0) {
        return Some((0, 0, 0.0));
    }
    let mut k = 0;
    while k < n && depth(k) <= z {
        k += 1;
    }
    if k == n {
        return (z == depth(n - 1)).then_some((n - 1, n - 1, 0.0));
    }
    let lo = depth(k - 1);
    Some((k - 1, k, (z - lo) / (depth(k) - lo)))
}

/// `levels_sample`: a z-level grid's current at `q`, depth `z`, time `t`, and whether there
/// is none (land at a bracketing level, or below the deepest).
pub fn levels_sample(p: &Packed, q: Vec2, z: f32, t: f32) -> (Vec2, bool) {
    let Some((a, b, w)) = level_bracket(p, z) else {
        return ([0.0, 0.0], true);
    };
    let Some(cell) = grid_cell(p, q) else {
        return ([0.0, 0.0], true);
    };
    let ga = grid_values(p, cell, t, a);
    if ga.1 || a == b {
        return ga;
    }
    let gb = grid_values(p, cell, t, b);
    if gb.1 {
        return gb;
    }
    let (x, y) = (ga.0, gb.0);
    (
        [(1.0 - w) * x[0] + w * y[0], (1.0 - w) * x[1] + w * y[1]],
        false,
    )
}

/// `over_land`: whether the segment's midpoint is over land (a z-level grid's land is
/// `time_segment`'s to flag).
fn over_land(p: &Packed, a: Vec2, b: Vec2) -> bool {
    p.params.grid_mode != 0 && p.params.grid_levels == 0 && grid_sample(p, mid(a, b), 0.0).1
}

fn mid(a: Vec2, b: Vec2) -> Vec2 {
    [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
}

/// `current_at`: the vortex sum at a point (relative to S), plus a steady grid.
pub fn current_at(p: &Packed, q: Vec2) -> Vec2 {
    let mut c = vortex_sum(p, q, p.params.background);
    if p.params.grid_mode == 1 && p.params.grid_levels == 0 {
        let (g, _) = grid_sample(p, q, 0.0);
        c[0] += g[0];
        c[1] += g[1];
    }
    c
}

/// `vortex_term`: vortex `k`'s current at `q` (MODEL.md §2).
fn vortex_term(p: &Packed, k: usize, q: Vec2) -> Vec2 {
    let v = p.vortices[k];
    let dx = q[0] - v.cx;
    let dy = q[1] - v.cy;
    let r2 = dx * dx + dy * dy;
    if r2 < R2_EPS {
        return [0.0, 0.0];
    }
    let mut f = v.a / r2;
    let x = r2 * v.inv_z2;
    if x < EXP_CUTOFF_F32 {
        f *= 1.0 - (-x).exp();
    }
    [-f * dy, f * dx]
}

/// `tile_at`: the vortex tile holding `q`, or `None` outside the tiles (or untiled).
pub fn tile_at(p: &Packed, q: Vec2) -> Option<u32> {
    let pr = &p.params;
    if pr.tiles_nx == 0 {
        return None;
    }
    let fx = (q[0] - pr.tile_origin[0]) * pr.tile_inv_size;
    let fy = (q[1] - pr.tile_origin[1]) * pr.tile_inv_size;
    (fx >= 0.0 && fy >= 0.0 && fx < pr.tiles_nx as f32 && fy < pr.tiles_ny as f32)
        .then(|| fy as u32 * pr.tiles_nx + fx as u32)
}

/// `tile_header`: tile `t`'s centre, where its data begin, its term and near counts.
fn tile_header(p: &Packed, t: u32) -> (Vec2, usize, usize, usize) {
    let g = &p.grid;
    let h = (p.params.tiles_base + 4 * t) as usize;
    let counts = g[h + 3].to_bits();
    (
        [g[h], g[h + 1]],
        (p.params.tiles_base + g[h + 2].to_bits()) as usize,
        (counts & 0xffff) as usize,
        (counts >> 16) as usize,
    )
}

/// `horner`: one step of Horner's scheme in complex numbers, `w z + c`.
fn horner(w: Vec2, z: Vec2, c: Vec2) -> Vec2 {
    [
        w[0] * z[0] - w[1] * z[1] + c[0],
        w[0] * z[1] + w[1] * z[0] + c[1],
    ]
}

/// `tile_sum`: `c0` plus the vortices at `q` through tile `t`: its series in `(q - z0) / h` by
/// Horner's scheme, then its near vortices' literal terms.
fn tile_sum(p: &Packed, t: u32, q: Vec2, c0: Vec2) -> Vec2 {
    let g = &p.grid;
    let (centre, at, n_terms, n_near) = tile_header(p, t);
    let z = [
        (q[0] - centre[0]) * p.params.tile_inv_h,
        (q[1] - centre[1]) * p.params.tile_inv_h,
    ];
    let mut w = [0.0f32, 0.0];
    for n in (1..=n_terms).rev() {
        w = horner(w, z, [g[at + 2 * n - 2], g[at + 2 * n - 1]]);
    }
    let mut c = [c0[0] + w[0], c0[1] - w[1]];
    let near = at + 2 * n_terms;
    for j in 0..n_near {
        let d = vortex_term(p, g[near + j].to_bits() as usize, q);
        c[0] += d[0];
        c[1] += d[1];
    }
    c
}

/// `vortex_sum`: `c0` plus the vortices' part of the current at `q`, through `q`'s tile
/// where there is one, else every vortex's literal term.
pub fn vortex_sum(p: &Packed, q: Vec2, c0: Vec2) -> Vec2 {
    if let Some(t) = tile_at(p, q) {
        return tile_sum(p, t, q, c0);
    }
    let mut c = c0;
    for k in 0..p.params.n_vortices as usize {
        let d = vortex_term(p, k, q);
        c[0] += d[0];
        c[1] += d[1];
    }
    c
}

/// `segment_time`: stage 2, the time of `a -> b` (cells; in 3-D from depth `za` to `zb`, m)
/// in the horizontal current `c` at its midpoint at speed `sqrt(speed2)` (MODEL.md §4; §19's
/// 3-D direction; §21's segment speed), or -1 when infeasible; each dimension its own
/// formula, as in the shader.
#[allow(clippy::too_many_arguments)] // The shader's signature.
pub fn segment_time(p: &Packed, a: Vec2, b: Vec2, za: f32, zb: f32, c: Vec2, speed2: f32) -> f32 {
    if p.params.dims == 3 {
        let cell = p.params.cell_size_m;
        let h = [(b[0] - a[0]) * cell, (b[1] - a[1]) * cell];
        let dz = zb - za;
        let len = (h[0] * h[0] + h[1] * h[1] + dz * dz).sqrt();
        if len <= 0.0 {
            return 0.0;
        }
        let c_par = (c[0] * h[0] + c[1] * h[1]) / len;
        let disc = speed2 - (c[0] * c[0] + c[1] * c[1] - c_par * c_par).max(0.0);
        if disc < 0.0 {
            return -1.0;
        }
        let g = c_par + disc.sqrt();
        if g <= MIN_GROUND_SPEED {
            return -1.0;
        }
        return len / g;
    }
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
    if len <= 0.0 {
        return 0.0;
    }
    let u = [d[0] / len, d[1] / len];
    let c_par = c[0] * u[0] + c[1] * u[1];
    let c_perp = c[0] * u[1] - c[1] * u[0];
    let disc = speed2 - c_perp * c_perp;
    if disc < 0.0 {
        return -1.0;
    }
    let g = c_par + disc.sqrt();
    if g <= MIN_GROUND_SPEED {
        return -1.0;
    }
    len * p.params.cell_size_m / g
}

/// `decay`: `exp(x)` for `x <= 0` within about 2 ulp, by Cody and Waite's reduction and a
/// degree-7 Taylor polynomial, as the shader computes it (WGSL's `exp` may be off by
/// `3 + 2|x|` ulp).
pub fn decay(x: f32) -> f32 {
    if x < -87.0 {
        return 0.0;
    }
    let n = (x * std::f32::consts::LOG2_E).round_ties_even();
    let r = (x - n * 0.693_145_75) - n * 1.428_606_8e-6;
    let mut q = 1.0f32 / 5040.0;
    for c in [
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        q = q * r + c;
    }
    q * 2f32.powi(n as i32)
}

/// `too_steep`: `|dz| > h tan(max_pitch)`, squared.
fn too_steep(p: &Packed, a: Vec2, b: Vec2, za: f32, zb: f32) -> bool {
    let cell = p.params.cell_size_m;
    let h = [(b[0] - a[0]) * cell, (b[1] - a[1]) * cell];
    let dz = zb - za;
    dz * dz > (h[0] * h[0] + h[1] * h[1]) * p.params.tan2_pitch
}

/// `looked_up`: a segment's grid part where the segment is timed, a z-level grid's at the
/// midpoint's depth in 3-D, else a time-varying 2-D grid's; and whether it is land.
fn looked_up(p: &Packed, m: Vec2, zm: f32, t: f32) -> (Vec2, bool) {
    if p.params.dims == 3 {
        return levels_sample(p, m, zm, t);
    }
    grid_sample(p, m, t)
}

/// `time_segment`: stage 2 for one segment entered at `t_start`, in either dimension: its
/// time (0 where infeasible) and flags. `c` is the midpoint's `current_at`; in 3-D scaled by
/// the decay and the pitch limit flagged. Where a grid's part is looked up per segment
/// (`looked_up`) it is added after one predictor step on a time-varying grid, and its
/// land flagged.
#[allow(clippy::too_many_arguments)] // The shader's signature.
pub fn time_segment(
    p: &Packed,
    a: Vec2,
    b: Vec2,
    za: f32,
    zb: f32,
    c: Vec2,
    t_start: f32,
    speed2: f32,
) -> (f32, u32) {
    let mut fl = 0;
    let (mut cz, mut zm) = (c, 0.0);
    let three_d = p.params.dims == 3;
    if three_d {
        if too_steep(p, a, b, za, zb) {
            fl = TOO_STEEP;
        }
        zm = 0.5 * (za + zb);
        if p.params.inv_decay != 0.0 {
            let f = decay(-zm * p.params.inv_decay);
            cz = [c[0] * f, c[1] * f];
        }
    }
    let looks = if three_d {
        p.params.grid_levels != 0
    } else {
        p.params.grid_mode == GRID_UNSTEADY
    };
    if !looks {
        let t = segment_time(p, a, b, za, zb, cz, speed2);
        if t < 0.0 {
            return (0.0, fl | INFEASIBLE);
        }
        return (t, fl);
    }
    let m = mid(a, b);
    let (g0, land) = looked_up(p, m, zm, t_start);
    if land {
        return (0.0, fl | LAND | INFEASIBLE);
    }
    let plus = |g: Vec2| [cz[0] + g[0], cz[1] + g[1]];
    let t0 = segment_time(p, a, b, za, zb, plus(g0), speed2);
    let mut t = t0;
    if p.params.grid_mode == GRID_UNSTEADY && t0 >= 0.0 {
        let (g, _) = looked_up(p, m, zm, t_start + 0.5 * t0);
        t = segment_time(p, a, b, za, zb, plus(g), speed2);
    }
    if t0 < 0.0 || t < 0.0 {
        return (0.0, fl | INFEASIBLE);
    }
    (t, fl)
}

/// `check_point`: stage 3, the failure flags of point `q` at depth `z` reached at `tau` (in
/// 2-D every depth, the floor and every obstacle's range pass the depth tests).
pub fn check_point(p: &Packed, q: Vec2, z: f32, tau: f32) -> u32 {
    let (lo, hi) = (p.params.domain_lo, p.params.domain_hi);
    if q[0] < lo[0] || q[1] < lo[1] || q[0] > hi[0] || q[1] > hi[1] {
        return OUT_OF_DOMAIN;
    }
    if z < 0.0 || z > p.params.depth_m {
        return OUT_OF_DOMAIN;
    }
    for k in 0..p.params.n_obstacles as usize {
        let o = p.obstacles[k];
        if z < o.z_top || z > o.z_bottom {
            continue;
        }
        let c = [o.cx + o.vx * tau, o.cy + o.vy * tau];
        let r = o.r0 + o.growth * tau;
        let d = [q[0] - c[0], q[1] - c[1]];
        if d[0] * d[0] + d[1] * d[1] <= r * r {
            return COLLISION;
        }
    }
    0
}

/// `scan`: the inclusive Hillis–Steele scan of one tile, step by step as the workgroup
/// does it (every invocation reads, then all write).
pub fn scan_tile(scan: &mut [f32; WG]) {
    let mut off = 1;
    while off < WG {
        let prev = *scan;
        for lid in 0..WG {
            if lid >= off {
                scan[lid] = prev[lid] + prev[lid - off];
            }
        }
        off <<= 1;
    }
}

/// A tile's segment as `walk_tile` reads it from workgroup memory: its ends, the analytic
/// current at its midpoint, and its end depths (3-D).
type Segment = (Vec2, Vec2, Vec2, [f32; 2]);

/// `walk_tile`: a time-varying grid's tile of `n` segments walked in order from `carry`,
/// each timed by one predictor step, the cumulative times written into `scan`.
fn walk_tile(p: &Packed, seg: &[Segment], carry: f32, scan: &mut [f32; WG]) -> u32 {
    let mut flags = 0;
    let mut acc = 0.0f32;
    for (j, &(a, b, c, [za, zb])) in seg.iter().enumerate() {
        let (t, fl) = time_segment(p, a, b, za, zb, c, carry + acc, p.params.speed2);
        flags |= fl;
        acc += t;
        scan[j] = acc;
    }
    for x in scan.iter_mut().skip(seg.len()) {
        *x = acc;
    }
    flags
}

/// `evaluate` for one path (control points relative to S, `dims` coordinates each): its
/// result and, as the shader's debug mode writes, `(x, y, tau, z)` of every path point.
pub fn evaluate(p: &Packed, cps: &[f32]) -> (PathResult, Vec<[f32; 4]>) {
    let nseg = p.params.n_segments as usize;
    let mut trace = vec![[0.0f32; 4]; nseg + 1];
    let mut flags = 0u32;
    let mut carry = 0.0f32;
    let mut base = 0;
    while base < nseg {
        let mut scan = [0.0f32; WG];
        let mut ends = [[0.0f32; 2]; WG];
        let mut end_z = [0.0f32; WG];
        let mut segs = Vec::with_capacity(WG);
        for lid in 0..WG {
            let seg = base + lid;
            if seg < nseg {
                let a = spline_point(p, cps, seg as u32);
                let b = spline_point(p, cps, seg as u32 + 1);
                let za = spline_depth(p, cps, seg as u32);
                let zb = spline_depth(p, cps, seg as u32 + 1);
                if over_land(p, a, b) {
                    flags |= LAND;
                }
                let c = current_at(p, mid(a, b));
                if p.params.grid_mode == GRID_UNSTEADY {
                    segs.push((a, b, c, [za, zb]));
                } else {
                    let (t, fl) = time_segment(p, a, b, za, zb, c, 0.0, p.params.speed2);
                    flags |= fl;
                    scan[lid] = t;
                }
                if seg == 0 {
                    flags |= check_point(p, a, za, 0.0);
                    trace[0] = [a[0], a[1], 0.0, za];
                }
                ends[lid] = b;
                end_z[lid] = zb;
            }
        }
        if p.params.grid_mode == 2 {
            flags |= walk_tile(p, &segs, carry, &mut scan);
        } else {
            scan_tile(&mut scan);
        }
        for lid in 0..WG {
            let seg = base + lid;
            let tau = carry + scan[lid];
            if seg < nseg {
                flags |= check_point(p, ends[lid], end_z[lid], tau);
                trace[seg + 1] = [ends[lid][0], ends[lid][1], tau, end_z[lid]];
            }
        }
        carry += scan[WG - 1];
        base += WG;
    }
    (
        PathResult {
            travel_time_s: carry,
            flags,
            work: 0.0,
        },
        trace,
    )
}

/// `evaluate_walk` for one path: the path in order, one invocation's work, with the trace
/// the shader's debug mode writes. The shader takes the segments in blocks of four and sums
/// the vortices at their midpoints in one pass (`current_at4`, for lavapipe's sake), each
/// point's sum in [`current_at`]'s order; the port walks them one at a time, the same
/// arithmetic. Its segment windows (`gpu::budget`) change nothing either, so the port walks
/// the path whole.
pub fn evaluate_walk(p: &Packed, cps: &[f32]) -> (PathResult, Vec<[f32; 4]>) {
    let nseg = p.params.n_segments;
    let mut trace = Vec::with_capacity(nseg as usize + 1);
    let mut fl = 0u32;
    let mut tau = 0.0f32;
    let mut work = 0.0f32;
    let mut a = spline_point(p, cps, 0);
    let mut za = spline_depth(p, cps, 0);
    fl |= check_point(p, a, za, 0.0);
    trace.push([a[0], a[1], 0.0, za]);
    for seg in 0..nseg {
        let b = spline_point(p, cps, seg + 1);
        let zb = spline_depth(p, cps, seg + 1);
        let c = current_at(p, mid(a, b));
        // A time-varying 2-D grid's land is `time_segment`'s to flag (land does not depend
        // on time: its first lookup is also `over_land`'s).
        if (p.params.dims == 3 || p.params.grid_mode != GRID_UNSTEADY) && over_land(p, a, b) {
            fl |= LAND;
        }
        let (v, speed2) = if p.params.speeds != 0 {
            let v = segment_speed(p, cps, seg);
            (v, v * v)
        } else {
            (0.0, p.params.speed2)
        };
        let (t, f) = time_segment(p, a, b, za, zb, c, tau, speed2);
        fl |= f;
        tau += t;
        work += t * v * v * v;
        fl |= check_point(p, b, zb, tau);
        trace.push([b[0], b[1], tau, zb]);
        a = b;
        za = zb;
    }
    (
        PathResult {
            travel_time_s: tau,
            flags: fl,
            work,
        },
        trace,
    )
}

/// The entry point a hardware GPU runs for this scenario: `evaluate_walk` on a time-varying
/// grid, `evaluate` otherwise (a software adapter walks every field per path:
/// [`evaluate_kernel`] with `GpuEvaluator::per_path`).
pub fn evaluate_dispatched(p: &Packed, cps: &[f32]) -> (PathResult, Vec<[f32; 4]>) {
    let per_path = p.params.grid_mode == crate::evaluation::gpu::layout::GRID_UNSTEADY;
    evaluate_kernel(p, cps, per_path)
}

/// `evaluate_walk` when `per_path`, else `evaluate`.
pub fn evaluate_kernel(p: &Packed, cps: &[f32], per_path: bool) -> (PathResult, Vec<[f32; 4]>) {
    if per_path {
        evaluate_walk(p, cps)
    } else {
        evaluate(p, cps)
    }
}

/// Control points (cells, absolute, `stride` coordinates each) relative to S in f32, as the
/// shader reads them (a depth and a speed as they are).
pub fn relative(start: [f64; 2], cps: &[f64], stride: usize) -> Vec<f32> {
    cps.chunks_exact(stride)
        .flat_map(|c| {
            let xy = [(c[0] - start[0]) as f32, (c[1] - start[1]) as f32];
            xy.into_iter().chain(c[2..].iter().map(|&x| x as f32))
        })
        .collect()
}

/// The port's evaluation of `m` control points (cells, absolute), as a hardware GPU
/// would return it.
pub fn evaluate_cells(p: &Packed, start: [f64; 2], cps: &[f64]) -> crate::evaluation::Evaluation {
    let rel = relative(start, cps, stride(p) as usize);
    crate::evaluation::gpu::pack::to_evaluation(&evaluate_dispatched(p, &rel).0)
}

/// The port's evaluation through the kernel `per_path` names (`GpuEvaluator::per_path`), as
/// the evaluator of `ctx` (the context `p` was packed from) finishes it: the energy and the
/// limits of MODEL.md §21 included.
pub fn evaluate_cells_with(
    p: &Packed,
    ctx: &crate::evaluation::context::Context,
    cps: &[f64],
    per_path: bool,
) -> crate::evaluation::Evaluation {
    let rel = relative(ctx.start, cps, stride(p) as usize);
    let r = evaluate_kernel(p, &rel, per_path).0;
    crate::evaluation::gpu::pack::finish(&r, &ctx.endurance, ctx.speed_mps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::context::Context;
    use crate::evaluation::cpu::trace;
    use crate::evaluation::gpu::pack::pack;
    use crate::testkit::{bundled, straight_control_points};

    #[test]
    fn decay_is_exp_within_two_ulp() {
        let mut worst = 0.0f64;
        for k in 0..=20_000 {
            let x = (-87.0 * k as f64 / 20_000.0) as f32;
            // Against f64's exp of the same argument, in units of the result's last place.
            let want = f64::from(x).exp();
            let got = f64::from(decay(x));
            worst = worst.max((got - want).abs() / (f64::from(f32::EPSILON) * want));
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        assert_eq!(decay(0.0), 1.0);
        assert_eq!(decay(-100.0), 0.0);
    }

    #[test]
    fn the_tile_scan_is_a_prefix_sum() {
        let mut s = [0.0f32; WG];
        for (i, x) in s.iter_mut().enumerate() {
            *x = (i % 7) as f32;
        }
        let want: Vec<f32> = s
            .iter()
            .scan(0.0, |acc, &x| {
                *acc += x;
                Some(*acc)
            })
            .collect();
        scan_tile(&mut s);
        assert_eq!(s.to_vec(), want);
    }

    #[test]
    fn the_port_agrees_with_the_f64_reference_stage_by_stage() {
        // paper-moving: obstacles that move and grow, so every arrival time matters.
        let s = bundled("paper-moving");
        let ctx = Context::new(&s);
        let p = pack(&s.current, &ctx);
        let mut cps = straight_control_points(&s);
        for (j, c) in cps.chunks_mut(2).enumerate() {
            c[0] += 3.0 * (j as f64 * 0.7).sin();
        }
        let reference = trace(&ctx, &cps);
        let (r, tr) = evaluate(&p, &relative(s.start, &cps, 2));
        let times = reference.times_s.as_ref().unwrap();
        assert_eq!(tr.len(), reference.points.len());
        for (k, (q, want)) in tr.iter().zip(&reference.points).enumerate() {
            let got = [q[0] as f64 + s.start[0], q[1] as f64 + s.start[1]];
            assert!(
                (got[0] - want[0]).abs() < 1e-4 && (got[1] - want[1]).abs() < 1e-4,
                "point {k}: {got:?} vs {want:?}"
            );
            let t = q[2] as f64;
            assert!((t - times[k]).abs() <= 1e-4 * times[k].max(1.0), "tau {k}");
        }
        let e = crate::evaluation::gpu::pack::to_evaluation(&r);
        assert_eq!(e.failure, reference.evaluation.failure);
        let (a, b) = (
            e.travel_time_s.unwrap(),
            reference.evaluation.travel_time_s.unwrap(),
        );
        assert!((a - b).abs() <= 1e-4 * b, "{a} vs {b}");
        assert_eq!(evaluate_cells(&p, s.start, &cps), e);
    }

    #[test]
    fn the_tiled_vortex_sum_is_the_literal_sum_to_f32_rounding() {
        // paper-open: 50 vortices, tiled; every point of a fine lattice over the domain and
        // beyond it (outside the tiles: the direct sum), against MODEL.md §2 in f64.
        let s = bundled("paper-open");
        let p = pack(&s.current, &Context::new(&s));
        assert!(p.params.tiles_nx > 0, "50 vortices are tiled");
        let bound = s.current.speed_bound_mps();
        let (mut worst, mut tiled) = (0.0f64, 0);
        for i in 0..=240 {
            for j in 0..=240 {
                let q = [i as f64 * 0.5 - 10.0, j as f64 * 0.5 - 10.0];
                let want = s.current.velocity_direct(q);
                let rel = [(q[0] - s.start[0]) as f32, (q[1] - s.start[1]) as f32];
                tiled += usize::from(tile_at(&p, rel).is_some());
                let got = current_at(&p, rel);
                let err = (got[0] as f64 - want[0]).hypot(got[1] as f64 - want[1]);
                worst = worst.max(err);
            }
        }
        assert!(tiled > 40_000, "{tiled} points in tiles");
        // A few f32 units in the last place of the field's largest speed.
        assert!(
            worst <= 1e-6 * bound,
            "worst {worst:e} m/s of a bound {bound}"
        );
    }

    #[test]
    fn the_port_walks_a_time_varying_grid_as_the_reference_does() {
        // cmems: geographic, four frames, land; projected: a steady vortex plus a grid of
        // four frames and a moving obstacle; curvilinear and croco: the curvilinear lookup
        // (buckets, inverse bilinear in f32); lcc-east: components turned by the mapping.
        for name in [
            "cmems",
            "projected",
            "hycom",
            "curvilinear",
            "croco",
            "lcc-east",
        ] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("tests/data/grids/{name}.toml"));
            let s = crate::Scenario::load(&path).unwrap();
            assert!(!s.current.is_steady());
            let ctx = Context::new(&s);
            let p = pack(&s.current, &ctx);
            assert_eq!(
                p.params.grid_mode,
                crate::evaluation::gpu::layout::GRID_UNSTEADY
            );
            let mut cps = straight_control_points(&s);
            for (j, c) in cps.chunks_mut(2).enumerate() {
                c[1] += 1.5 * (j as f64 * 0.9).sin();
            }
            let reference = trace(&ctx, &cps);
            let e = evaluate_cells(&p, s.start, &cps);
            assert_eq!(e.failure, reference.evaluation.failure, "{name}");
            // The tiled walk (a workgroup per path) times the same path as the per-path one
            // to f32 rounding: the sums differ only in grouping.
            let rel = relative(s.start, &cps, 2);
            let (tiled, walked) = (evaluate(&p, &rel).0, evaluate_walk(&p, &rel).0);
            assert_eq!(tiled.flags, walked.flags, "{name}");
            let d = (tiled.travel_time_s - walked.travel_time_s).abs();
            assert!(
                d <= 1e-5 * walked.travel_time_s,
                "{name}: {tiled:?} vs {walked:?}"
            );
            let (a, b) = (
                e.travel_time_s.unwrap(),
                reference.evaluation.travel_time_s.unwrap(),
            );
            assert!((a - b).abs() <= 1e-5 * b, "{name}: {a} vs {b}");
        }
    }

    #[test]
    fn a_member_of_the_joint_packing_is_that_member_packed_alone() {
        // MODEL.md §20: member k's frames at `members_base`, picked by the invocation's
        // member, give the very bits of member k's own packing, in both kernels.
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ensemble/jet.toml");
        let s = crate::Scenario::load(&path).unwrap();
        let each = crate::evaluation::ensemble::member_scenarios(&s).unwrap();
        let sources: Vec<_> = each.iter().map(|m| &m.current).collect();
        let joint = super::super::pack::pack_ensemble(&sources, &Context::new(&each[0])).unwrap();
        assert_eq!(joint.params.members, 5);
        let mut cps = straight_control_points(&s);
        for (j, c) in cps.chunks_mut(2).enumerate() {
            c[1] += 2.0 * (j as f64 * 0.7).sin();
        }
        let rel = relative(s.start, &cps, 2);
        let mut times = Vec::new();
        for (k, m) in each.iter().enumerate() {
            let alone = pack(&m.current, &Context::new(m));
            let mine = Packed {
                member: k as u32,
                ..joint.clone()
            };
            for kernel in [evaluate, evaluate_walk] {
                let (a, b) = (kernel(&mine, &rel).0, kernel(&alone, &rel).0);
                assert_eq!(a.flags, b.flags, "member {k}");
                assert_eq!(
                    a.travel_time_s.to_bits(),
                    b.travel_time_s.to_bits(),
                    "member {k}"
                );
            }
            times.push(evaluate_walk(&mine, &rel).0.travel_time_s);
        }
        // The members differ, so the test can tell them apart.
        assert!(times.windows(2).all(|w| w[0] != w[1]), "{times:?}");
    }

    /// The port's 3-D stages against the f64 reference (MODEL.md §19): `paths` (cells,
    /// `[x, y, z]` per point) agree on every point, depth and arrival time and on the
    /// reason, or are near a limit; returns how many were excused.
    fn agrees_in_3d(s: &crate::Scenario, cps: &[f64], what: &str) -> usize {
        let ctx = Context::new(s);
        let p = pack(&s.current, &ctx);
        assert_eq!(p.params.dims, 3);
        let m3 = 3 * s.path.control_points;
        let mut excused = 0;
        for (i, path) in cps.chunks_exact(m3).enumerate() {
            let reference = trace(&ctx, path);
            let (r, tr) = evaluate(&p, &relative(s.start, path, 3));
            let e = crate::evaluation::gpu::pack::to_evaluation(&r);
            let same_reason = e.failure == reference.evaluation.failure;
            let same_time = match (e.travel_time_s, reference.evaluation.travel_time_s) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-4 * b,
                (None, None) => true,
                _ => false,
            };
            if !(same_reason && same_time) {
                let mg = crate::evaluation::cpu::margins(&ctx, path);
                assert!(
                    mg.near_a_limit(),
                    "{what} path {i}: {e:?} vs {reference:?} {mg:?}"
                );
                excused += 1;
                continue;
            }
            let depths = reference.depths_m.as_ref().unwrap();
            for (k, (q, want)) in tr.iter().zip(&reference.points).enumerate() {
                let got = [q[0] as f64 + s.start[0], q[1] as f64 + s.start[1]];
                assert!(
                    (got[0] - want[0]).abs() < 1e-4 && (got[1] - want[1]).abs() < 1e-4,
                    "{what} path {i} point {k}: {got:?} vs {want:?}"
                );
                assert!(
                    (q[3] as f64 - depths[k]).abs() < 1e-3,
                    "{what} path {i} depth {k}"
                );
            }
            if let Some(times) = &reference.times_s {
                for (k, (q, t)) in tr.iter().zip(times).enumerate() {
                    assert!(
                        (q[2] as f64 - t).abs() <= 1e-4 * t.max(1.0),
                        "{what} path {i} tau {k}"
                    );
                }
            }
        }
        excused
    }

    #[test]
    fn the_port_agrees_with_the_f64_reference_in_3d() {
        // The independent Python reading's 40 paths meet every reason of a 3-D analytic
        // scenario (feasible, collision, too_steep, out_of_domain, current_too_strong).
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/depth");
        let s = crate::Scenario::load(&dir.join("reference.toml")).unwrap();
        let text = std::fs::read_to_string(dir.join("reference.paths.json")).unwrap();
        let cps = crate::evaluation::wire::parse_paths(&text, &dir, 5, 3).unwrap();
        let excused = agrees_in_3d(&s, &cps, "reference");
        assert!(excused <= 1, "{excused} of 40 excused");
        // deep-route: random populations of every scheme (depth genes, the decay, the shallow
        // and deep obstacles).
        let s = bundled("deep-route");
        for (k, scheme) in [
            crate::model::schemes::Scheme::Fs,
            crate::model::schemes::Scheme::Cc,
            crate::model::schemes::Scheme::Asd { per_annulus: 1 },
        ]
        .into_iter()
        .enumerate()
        {
            use rand::SeedableRng;
            let enc = crate::model::schemes::Encoding::new(&s, scheme).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3 + k as u64);
            let mut genes = vec![0.0; 64 * enc.genes()];
            enc.random_genes(&mut rng, &mut genes);
            let mut pts = vec![0.0; 64 * 3 * s.path.control_points];
            enc.to_points(&genes, &mut pts);
            let excused = agrees_in_3d(&s, &pts, &format!("deep-route {scheme:?}"));
            assert!(excused <= 2, "{scheme:?}: {excused} of 64 excused");
        }
    }

    /// A random population of `n` paths of `scheme` on `s` (depth genes in 3-D).
    fn population(
        s: &crate::Scenario,
        scheme: crate::model::schemes::Scheme,
        n: usize,
        seed: u64,
    ) -> Vec<f64> {
        use rand::SeedableRng;
        let enc = crate::model::schemes::Encoding::new(s, scheme).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut genes = vec![0.0; n * enc.genes()];
        enc.random_genes(&mut rng, &mut genes);
        let mut pts = vec![0.0; n * s.dims() * s.path.control_points];
        enc.to_points(&genes, &mut pts);
        pts
    }

    #[test]
    fn the_port_reads_z_level_grids_as_the_reference_does() {
        // zlevel: steady, the floor rising eastwards; zlevel-tide: nine frames, a vortex
        // that decays with depth and an obstacle between two depths; curvilinear-zlevel:
        // the curvilinear lookup (buckets, inverse bilinear) on every level. Every reason
        // of §19 with a grid (land among them) is met.
        use crate::model::schemes::Scheme;
        let mut reasons = std::collections::BTreeSet::new();
        for name in ["zlevel", "zlevel-tide", "curvilinear-zlevel", "croco-s"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("tests/data/grids/{name}.toml"));
            let s = crate::Scenario::load(&path).unwrap();
            let p = pack(&s.current, &Context::new(&s));
            let levels = s.current.levels.as_ref().map_or(0, |l| l.grids.len());
            assert_eq!(p.params.grid_levels as usize, levels, "{name}");
            assert!(levels >= 3, "{name}");
            for (k, scheme) in [Scheme::Fs, Scheme::Asd { per_annulus: 1 }]
                .into_iter()
                .enumerate()
            {
                let cps = population(&s, scheme, 64, 11 + k as u64);
                let excused = agrees_in_3d(&s, &cps, &format!("{name} {scheme:?}"));
                assert!(excused <= 2, "{name} {scheme:?}: {excused} of 64 excused");
                let ctx = Context::new(&s);
                for path in cps.chunks(3 * s.path.control_points) {
                    let e = trace(&ctx, path).evaluation;
                    reasons.insert(e.failure.map_or("feasible", |f| f.as_str()));
                    // The tiled walk times a time-varying grid's path as the per-path one
                    // does, to f32 rounding.
                    if !s.current.is_steady() {
                        let rel = relative(s.start, path, 3);
                        let (tiled, walked) = (evaluate(&p, &rel).0, evaluate_walk(&p, &rel).0);
                        assert_eq!(tiled.flags, walked.flags, "{name}");
                        let d = (tiled.travel_time_s - walked.travel_time_s).abs();
                        assert!(
                            d <= 1e-5 * walked.travel_time_s.max(1.0),
                            "{name}: {tiled:?} vs {walked:?}"
                        );
                    }
                }
            }
        }
        for want in ["feasible", "land", "collision"] {
            assert!(reasons.contains(want), "{want} not met: {reasons:?}");
        }
    }
}
