//! Host data in the shader's layout and back: the scenario packed once (the current source,
//! the spline table, the obstacles, all relative to S in f32), each generation's control
//! points converted into the upload buffer, and the shader's flags read back as
//! [`Evaluation`]s.

use bytemuck::Zeroable;
use rayon::prelude::*;

use super::budget::LoopCounts;
use super::layout::{self, PathResult};
use crate::evaluation::context::Context;
use crate::evaluation::{Evaluation, Failure, within_limits};
use crate::model::endurance::Endurance;
use crate::model::field::CurrentSource;
use crate::model::field::expansion::Tiles;
use crate::model::field::grid::Grid;
use crate::model::field::vortex::{MIN_TILED, Soa};

/// The shader's tiles cut each series where its tail bound is below this fraction of the
/// field's speed bound: a sixth of an f32 unit in the last place of the largest current,
/// so that the cut is lost in the sum's own rounding.
const F32_TRUNCATION: f64 = 1e-8;

/// Everything the shader reads of a scenario, in its layout.
#[derive(Clone)]
pub struct Packed {
    pub params: layout::Params,
    pub vortices: Vec<layout::Vortex>,
    pub obstacles: Vec<layout::Obstacle>,
    /// The spline table's first basis index per sample and its weights.
    pub first: Vec<u32>,
    pub weights: Vec<f32>,
    /// The gridded current, as the shader's `grid` binding lays it out: x nodes and y nodes
    /// (cells relative to S; on a curvilinear grid, every node's x then every node's y),
    /// frame times (s), `(u, v)` per frame, row and node, a land flag (0 or 1) per cell, and
    /// on a curvilinear grid its buckets: their counts along x and y, each bucket's first
    /// quadrilateral (`buckets + 1` of them) and the quadrilaterals, all `u32` bits; a z-level
    /// grid's first level is that grid, its depths and further levels follow
    /// (`pack_levels`); the vortex tiles follow (`pack_tiles`). One zero when there is no
    /// grid (bindings may not be empty).
    pub grid: Vec<f32>,
    /// What a lookup's and a vortex sum's loops may cost, for [`super::budget`].
    pub loops: LoopCounts,
    /// The segment windows of `evaluate_walk` and of `evaluate` ([`super::budget`]), in
    /// the order the `windows` buffer holds them.
    pub walk_windows: Vec<[u32; 2]>,
    pub tile_windows: Vec<[u32; 2]>,
    /// The member the shader's CPU port ([`super::evaluate_wgsl`]) evaluates, as the
    /// shader's per-invocation `member`: 0 after packing. The device never reads it.
    pub member: u32,
}

/// The `grid` binding's contents, the counts `Params` gives the shader, and a curvilinear
/// grid's bucket side (0 on a rectilinear one).
fn pack_grid(source: &CurrentSource, s: [f64; 2]) -> (Vec<f32>, [u32; 4], f32) {
    let Some(g) = &source.grid else {
        return (vec![0.0], [0, 0, 0, layout::GRID_NONE], 0.0);
    };
    let mut out = Vec::with_capacity(g.nx() + g.ny() + g.frames() + 2 * g.u.len() + g.land.len());
    let bits = |x: u32| f32::from_bits(x);
    match &g.curvilinear {
        None => {
            out.extend(g.xs.iter().map(|&x| (x - s[0]) as f32));
            out.extend(g.ys.iter().map(|&y| (y - s[1]) as f32));
        }
        Some(c) => {
            out.extend(c.x.iter().map(|&x| (x - s[0]) as f32));
            out.extend(c.y.iter().map(|&y| (y - s[1]) as f32));
        }
    }
    out.extend(g.times_s.iter().map(|&t| t as f32));
    push_frames(g, &mut out);
    let mut bucket = 0.0;
    if let Some(c) = &g.curvilinear {
        out.push(bits(c.buckets[0] as u32));
        out.push(bits(c.buckets[1] as u32));
        out.extend(c.start.iter().map(|&k| bits(k)));
        out.extend(c.quads.iter().map(|&k| bits(k)));
        bucket = c.bucket_size as f32;
    }
    let mode = if g.is_steady() {
        layout::GRID_STEADY
    } else {
        layout::GRID_UNSTEADY
    };
    (
        out,
        [g.nx() as u32, g.ny() as u32, g.frames() as u32, mode],
        bucket,
    )
}

/// A z-level grid's depths and its levels after the first (whose frames and land
/// [`pack_grid`] wrote where a 2-D grid has them), each its `(u, v)` frames then its land,
/// appended to `out`.
fn pack_levels(l: &crate::model::field::levels::Levels, out: &mut Vec<f32>) {
    out.extend(l.depths_m.iter().map(|&d| d as f32));
    for g in &l.grids[1..] {
        push_frames(g, out);
    }
}

/// A grid's `(u, v)` per frame, row and node, then its land flags (0 or 1) per cell: one
/// level's or one member's block (the shader's `level_uv`).
fn push_frames(g: &Grid, out: &mut Vec<f32>) {
    for (u, v) in g.u.iter().zip(&g.v) {
        out.push(*u as f32);
        out.push(*v as f32);
    }
    out.extend(g.land.iter().map(|&x| if x { 1.0f32 } else { 0.0 }));
}

/// Packs the current `source` and the context `ctx` (the same one a CPU fallback evaluates).
/// Positions are relative to S, so f32 keeps ~1e-7 relative precision on what matters.
pub fn pack(source: &CurrentSource, ctx: &Context) -> Packed {
    let s = ctx.start;
    let rel = |p: [f64; 2]| [(p[0] - s[0]) as f32, (p[1] - s[1]) as f32];
    let (mut grid, [grid_nx, grid_ny, grid_frames, grid_mode], grid_bucket) = pack_grid(source, s);
    let grid_curvi = u32::from(
        source
            .grid
            .as_ref()
            .is_some_and(|g| g.curvilinear.is_some()),
    );
    let mut params = layout::Params {
        n_points: ctx.table.samples() as u32,
        n_segments: (ctx.table.samples() - 1) as u32,
        m: ctx.m as u32,
        degree: ctx.table.degree as u32,
        n_vortices: source.vortices.len() as u32,
        n_obstacles: ctx.discs.len() as u32,
        debug: 0,
        grid_curvi,
        speed2: (ctx.speed_mps * ctx.speed_mps) as f32,
        cell_size_m: ctx.domain.cell_size_m as f32,
        grid_bucket,
        speeds: u32::from(ctx.speeds.is_some()),
        goal: rel(ctx.goal),
        domain_lo: rel([0.0, 0.0]),
        domain_hi: rel([ctx.domain.width, ctx.domain.height]),
        background: source.background_mps.map(|x| x as f32),
        grid_nx,
        grid_ny,
        grid_frames,
        grid_mode,
        dims: 2 + u32::from(ctx.depth.is_some()),
        inv_decay: ctx
            .depth
            .and_then(|d| d.decay_m)
            .map_or(0.0, |h| (1.0 / h) as f32),
        tan2_pitch: ctx.depth.map_or(0.0, |d| d.tan_pitch().powi(2) as f32),
        depth_m: ctx.depth.map_or(0.0, |d| d.depth_m as f32),
        start_z: ctx.depth.map_or(0.0, |d| d.start_m as f32),
        goal_z: ctx.depth.map_or(0.0, |d| d.goal_m as f32),
        grid_levels: 0,
        levels_base: 0,
        tiles_nx: 0,
        tiles_ny: 0,
        tiles_base: 0,
        tile_inv_size: 0.0,
        tile_origin: [0.0; 2],
        tile_inv_h: 0.0,
        members: 1,
        members_base: 0,
        _pad4: [0; 3],
    };
    if let Some(l) = &ctx.levels {
        (params.grid_levels, params.levels_base) = (l.grids.len() as u32, grid.len() as u32);
        pack_levels(l, &mut grid);
    }
    let (vortices, obstacles) = (pack_vortices(source, s), pack_obstacles(ctx));
    let max_bucket = source
        .grid
        .as_ref()
        .and_then(|g| g.curvilinear.as_ref())
        .map_or(0, |c| {
            c.start
                .windows(2)
                .map(|w| w[1].saturating_sub(w[0]))
                .max()
                .unwrap_or(0)
        });
    let tile_terms = pack_tiles(source, s, &mut grid, &mut params);
    let loops = LoopCounts {
        max_bucket,
        vortex_terms: params.n_vortices.max(tile_terms),
    };
    Packed {
        walk_windows: super::budget::walk_windows(&params, loops),
        tile_windows: super::budget::tile_windows(&params, loops),
        params,
        vortices,
        obstacles,
        first: ctx
            .table
            .first
            .iter()
            .chain(speed_rows(ctx).0)
            .copied()
            .collect(),
        weights: (ctx.table.weights.iter().chain(speed_rows(ctx).1))
            .map(|&w| w as f32)
            .collect(),
        grid,
        loops,
        member: 0,
    }
}

/// Packs an ensemble's members (MODEL.md §20) for one dispatch: `members[0]`'s packing as
/// [`pack`] makes it (`ctx` is its context), then each further member's `(u, v)` frames and
/// land, as a z-level grid's further levels are laid out, at `params.members_base`: in 3-D
/// each member's every level in turn. The members share the grid, the time axis and the
/// depths (checked where they are read).
pub fn pack_ensemble(members: &[&CurrentSource], ctx: &Context) -> Option<Packed> {
    let (first, rest) = members.split_first()?;
    let mut p = pack(first, ctx);
    p.params.members = members.len() as u32;
    p.params.members_base = p.grid.len() as u32;
    for s in rest {
        match (&ctx.levels, &s.levels) {
            (Some(_), Some(l)) => l.grids.iter().for_each(|g| push_frames(g, &mut p.grid)),
            (None, _) => push_frames(s.grid.as_ref()?, &mut p.grid),
            (Some(_), None) => return None,
        }
    }
    Some(p)
}

/// The speed spline's rows (MODEL.md §21: one per segment, at its midpoint parameter), which
/// follow the path points' in the shader's `spline_first` and `spline_weights`; none where
/// speed is not a gene. Both tables have the path's degree, so their rows are as wide.
fn speed_rows(ctx: &Context) -> (&[u32], &[f64]) {
    ctx.speeds
        .as_ref()
        .map_or((&[], &[]), |t| (&t.first[..], &t.weights[..]))
}

/// The vortices relative to S, constants folded; one zero vortex where there are none
/// (storage bindings may not be empty; `params.n_vortices` keeps the shader off it).
fn pack_vortices(source: &CurrentSource, s: [f64; 2]) -> Vec<layout::Vortex> {
    let mut vortices: Vec<layout::Vortex> = source
        .vortices
        .iter()
        .map(|v| {
            let z2 = v.radius * v.radius;
            layout::Vortex {
                cx: (v.center[0] - s[0]) as f32,
                cy: (v.center[1] - s[1]) as f32,
                a: (v.strength / (2.0 * std::f64::consts::PI)) as f32,
                inv_z2: (1.0 / z2) as f32,
            }
        })
        .collect();
    if vortices.is_empty() {
        vortices.push(layout::Vortex::zeroed());
    }
    vortices
}

/// The obstacles relative to S (one without a depth range spanning every depth); one zero
/// obstacle where there are none, as for the vortices.
fn pack_obstacles(ctx: &Context) -> Vec<layout::Obstacle> {
    let s = ctx.start;
    let mut obstacles: Vec<layout::Obstacle> = ctx
        .discs
        .iter()
        .map(|o| {
            let [z_top, z_bottom] = o
                .depth_m
                .map_or([-f32::MAX, f32::MAX], |z| z.map(|x| x as f32));
            layout::Obstacle {
                cx: (o.center[0] - s[0]) as f32,
                cy: (o.center[1] - s[1]) as f32,
                vx: o.velocity[0] as f32,
                vy: o.velocity[1] as f32,
                r0: o.radius0 as f32,
                growth: o.growth as f32,
                z_top,
                z_bottom,
            }
        })
        .collect();
    if obstacles.is_empty() {
        obstacles.push(layout::Obstacle::zeroed());
    }
    obstacles
}

/// The vortex tiles of `field::expansion`, cut for f32 ([`F32_TRUNCATION`], near lists for
/// the f32 exponential's cutoff), appended to `grid` where `params.tiles_base` says: per
/// tile four words (its centre relative to S; where its data begin, relative to the base;
/// its term count | its near count << 16), then each tile's data: the series' `(re, im)`
/// in powers of `(z - z0) / h`, lowest first, and its near vortices' indices (`u32` bits).
/// Returns the most terms plus near vortices of a tile (0 without tiles, where
/// `params.tiles_nx` stays 0 and the shader sums directly).
fn pack_tiles(
    source: &CurrentSource,
    s: [f64; 2],
    grid: &mut Vec<f32>,
    params: &mut layout::Params,
) -> u32 {
    if source.vortices.len() < MIN_TILED {
        return 0;
    }
    let soa = Soa::new(source, f64::from(layout::EXP_CUTOFF_F32));
    let tol = F32_TRUNCATION * source.speed_bound_mps();
    let Some(tiles) = Tiles::with_tolerance(&soa, tol) else {
        return 0;
    };
    let (corner, size, [nx, ny]) = tiles.placement();
    let h = 0.5 * size * std::f64::consts::SQRT_2;
    let base = grid.len();
    grid.resize(base + 4 * nx * ny, 0.0);
    let bits = |x: usize| f32::from_bits(x as u32);
    let mut most = 0;
    for t in 0..nx * ny {
        let ((cx, cy), re, im, near) = tiles.tile(t);
        let header = [
            (cx - s[0]) as f32,
            (cy - s[1]) as f32,
            bits(grid.len() - base),
            bits(re.len() | near.len() << 16),
        ];
        grid[base + 4 * t..base + 4 * t + 4].copy_from_slice(&header);
        // c_n h^n: every coefficient of the order of the far vortices' speed, in f32 range.
        let mut hn = 1.0;
        for (r, i) in re.iter().zip(im) {
            grid.extend([(r * hn) as f32, (i * hn) as f32]);
            hn *= h;
        }
        grid.extend(near.iter().map(|&k| bits(k as usize)));
        most = most.max(re.len() + near.len());
    }
    params.tiles_nx = nx as u32;
    params.tiles_ny = ny as u32;
    params.tiles_base = base as u32;
    params.tile_inv_size = (1.0 / size) as f32;
    params.tile_origin = [(corner[0] - s[0]) as f32, (corner[1] - s[1]) as f32];
    params.tile_inv_h = (1.0 / h) as f32;
    most as u32
}

impl Packed {
    /// The `windows` binding's contents: every walk window, then every tile window, one
    /// [`layout::Window`] per [`layout::WINDOW_STRIDE`] bytes (a dynamic offset picks one).
    pub fn window_bytes(&self) -> Vec<u8> {
        let stride = layout::WINDOW_STRIDE as usize;
        let all: Vec<&[u32; 2]> = self.walk_windows.iter().chain(&self.tile_windows).collect();
        let mut out = vec![0u8; all.len() * stride];
        for (k, w) in all.iter().enumerate() {
            let win = layout::Window {
                begin: w[0],
                end: w[1],
                _pad: [0; 2],
            };
            out[k * stride..k * stride + 16].copy_from_slice(bytemuck::bytes_of(&win));
        }
        out
    }
}

/// Coordinates per leaf of the parallel conversion: a leaf's f32 copy (24 KiB) stays in L1
/// before it goes to the mapped memory in one copy; a multiple of 2 and 3, so that a leaf
/// holds whole control points in 2-D and 3-D.
const LEAF: usize = 6144;

/// `dst[i] = (cps[i] - start[i % dims]) as f32` for x and y; a 3-D point's depth (metres) as
/// it is. Leaf by leaf over the rayon pool.
pub fn write_relative(dst: wgpu::WriteOnly<'_, [u8]>, cps: &[f64], start: [f64; 2], dims: usize) {
    let (leaves, rest) = dst.into_chunks::<{ LEAF * 4 }>();
    // Sized leaves are `Send`; the slice of them is not, hence the Vec (one per generation).
    let leaves: Vec<wgpu::WriteOnly<'_, [u8; LEAF * 4]>> = leaves.into_iter().collect();
    let (full, tail) = cps.split_at(leaves.len() * LEAF);
    leaves
        .into_par_iter()
        .zip(full.par_chunks(LEAF))
        .for_each(|(d, c)| write_leaf(d.into(), c, start, dims));
    write_leaf(rest, tail, start, dims);
}

fn write_leaf(mut dst: wgpu::WriteOnly<'_, [u8]>, cps: &[f64], start: [f64; 2], dims: usize) {
    let mut leaf = [0f32; LEAF];
    for (q, p) in leaf.chunks_exact_mut(dims).zip(cps.chunks_exact(dims)) {
        q[0] = (p[0] - start[0]) as f32;
        q[1] = (p[1] - start[1]) as f32;
        // A depth (metres) and a speed (m/s) as they are.
        for k in 2..dims {
            q[k] = p[k] as f32;
        }
    }
    dst.copy_from_slice(bytemuck::cast_slice(&leaf[..cps.len()]));
}

/// The shader's result as the evaluator gives it: [`to_evaluation`], with the energy and
/// the limits of MODEL.md §21 applied on the host ([`within_limits`]) for a vehicle at
/// `speed_mps` (where speed is not a gene).
pub fn finish(r: &PathResult, limits: &Endurance, speed_mps: f64) -> Evaluation {
    let raw = to_evaluation(r);
    let energy_wh = raw
        .travel_time_s
        .and_then(|t| energy_wh(limits, t, r, speed_mps));
    within_limits(Evaluation { energy_wh, ..raw }, limits)
}

/// A path's energy, Wh, from the shader's travel time `t` and `r.work` (`sum_i t_i V_i^3`)
/// where speed is a gene, else `t P(v)`; `None` without a power model.
fn energy_wh(limits: &Endurance, t: f64, r: &PathResult, v: f64) -> Option<f64> {
    let p = limits.power?;
    if limits.speed_range_mps.is_none() {
        return limits.energy_wh(t, v);
    }
    Some((p.hotel_w * t + p.k * f64::from(r.work)) / crate::model::endurance::J_PER_WH)
}

/// The shader's flags in MODEL.md §14 order.
pub fn to_evaluation(r: &PathResult) -> Evaluation {
    let t = r.travel_time_s as f64;
    let failure = if r.flags & layout::LAND != 0 {
        Some(Failure::Land)
    } else if r.flags & layout::INFEASIBLE != 0 {
        Some(Failure::CurrentTooStrong)
    } else if r.flags & layout::TOO_STEEP != 0 {
        Some(Failure::TooSteep)
    } else if r.flags & layout::OUT_OF_DOMAIN != 0 {
        Some(Failure::OutOfDomain)
    } else if r.flags & layout::COLLISION != 0 {
        Some(Failure::Collision)
    } else {
        None
    };
    Evaluation {
        cost_s: if failure.is_none() { t } else { f64::INFINITY },
        travel_time_s: (!matches!(
            failure,
            Some(Failure::CurrentTooStrong | Failure::Land | Failure::TooSteep)
        ))
        .then_some(t),
        failure,
        energy_wh: None,
    }
}
