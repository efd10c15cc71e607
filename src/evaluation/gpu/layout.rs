//! Rust twins of the structs in `shaders/evaluate.wgsl`. Keep in sync with the shader:
//! the asserts pin every size and offset to the WGSL layout rules.

use std::mem::{offset_of, size_of};

use bytemuck::{Pod, Zeroable};

/// Failure bits of [`PathResult::flags`], as in the shader.
pub const INFEASIBLE: u32 = 1;
pub const OUT_OF_DOMAIN: u32 = 2;
pub const COLLISION: u32 = 4;
/// A segment midpoint over land (MODEL.md §15).
pub const LAND: u32 = 8;
/// A 3-D segment steeper than the vehicle's pitch limit (MODEL.md §19).
pub const TOO_STEEP: u32 = 16;

/// `Params::grid_mode`: no grid, a steady one, one that varies in time.
pub const GRID_NONE: u32 = 0;
pub const GRID_STEADY: u32 = 1;
pub const GRID_UNSTEADY: u32 = 2;

/// Invocations per workgroup (`WG` in the shader).
pub const WORKGROUP_SIZE: u32 = 256;

/// Paths per workgroup of `evaluate_walk` (`WALK_WG`), one invocation each.
pub const WALK_WORKGROUP_SIZE: u32 = 64;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Params {
    pub n_points: u32,
    pub n_segments: u32,
    pub m: u32,
    pub degree: u32,
    pub n_vortices: u32,
    pub n_obstacles: u32,
    pub debug: u32,
    /// 1 when the grid is curvilinear (MODEL.md §17): its nodes and buckets are in `grid`.
    pub grid_curvi: u32,
    pub speed2: f32,
    pub cell_size_m: f32,
    /// A curvilinear grid's bucket side, cells.
    pub grid_bucket: f32,
    /// 1 where speed is a gene (MODEL.md §21): each control point carries its speed (m/s)
    /// after its position, and `spline_first`/`spline_weights` hold the speed spline's rows
    /// (one per segment, at its midpoint parameter) after the path points'.
    pub speeds: u32,
    pub goal: [f32; 2],
    pub domain_lo: [f32; 2],
    pub domain_hi: [f32; 2],
    pub background: [f32; 2],
    pub grid_nx: u32,
    pub grid_ny: u32,
    pub grid_frames: u32,
    pub grid_mode: u32,
    /// The path's dimensions: 2, or 3 in a 3-D scenario (MODEL.md §19). A control point has
    /// `dims + speeds` coordinates.
    pub dims: u32,
    /// `1 / H`, per metre, of the analytic current's decay `exp(-z / H)`; 0 for none.
    pub inv_decay: f32,
    /// `tan(max_pitch)^2`, what `too_steep` compares with.
    pub tan2_pitch: f32,
    /// The sea floor (the domain's bottom), metres.
    pub depth_m: f32,
    /// The depths of S and D, metres.
    pub start_z: f32,
    pub goal_z: f32,
    /// A z-level grid in 3-D: its level count (0 otherwise), and the offset in `grid` of its
    /// depths (metres), the levels after the first following them.
    pub grid_levels: u32,
    pub levels_base: u32,
    /// The vortex tiles (`pack::pack_tiles`): their counts along x and y (0 where the
    /// vortices are summed directly), where in `grid` their table begins, and `1 / side`.
    pub tiles_nx: u32,
    pub tiles_ny: u32,
    pub tiles_base: u32,
    pub tile_inv_size: f32,
    /// Tile `(0, 0)`'s lower-left corner, cells relative to S.
    pub tile_origin: [f32; 2],
    /// `1 / h`, `h` a tile's half diagonal (cells): the series' variable is `(z - z0) / h`.
    pub tile_inv_h: f32,
    /// The ensemble's members in the `grid` binding (MODEL.md §20), 1 for a plain grid: an
    /// invocation evaluates path `id / members` in member `id % members`.
    pub members: u32,
    /// Where in `grid` member 1's `(u, v)` frames begin (member 0's are where a plain grid
    /// has them); each further member's frames and land follow, one level block apart (in
    /// 3-D, one block per level of each member).
    pub members_base: u32,
    pub _pad4: [u32; 3],
}

const _: () = assert!(size_of::<Params>() == 176);
const _: () = assert!(offset_of!(Params, members) == 156);
const _: () = assert!(offset_of!(Params, members_base) == 160);
const _: () = assert!(offset_of!(Params, tiles_nx) == 128);
const _: () = assert!(offset_of!(Params, tile_origin) == 144);
const _: () = assert!(offset_of!(Params, dims) == 96);
const _: () = assert!(offset_of!(Params, start_z) == 112);
const _: () = assert!(offset_of!(Params, grid_nx) == 80);
const _: () = assert!(offset_of!(Params, speed2) == 32);
const _: () = assert!(offset_of!(Params, speeds) == 44);
const _: () = assert!(offset_of!(Params, goal) == 48);
const _: () = assert!(offset_of!(Params, domain_lo) == 56);
const _: () = assert!(offset_of!(Params, domain_hi) == 64);
const _: () = assert!(offset_of!(Params, background) == 72);

/// One `vec4<f32>`: the vortex sum loads 16 bytes per term and nothing else.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Vortex {
    pub cx: f32,
    pub cy: f32,
    /// `eta / (2 pi)`.
    pub a: f32,
    /// `1 / zeta^2`.
    pub inv_z2: f32,
}

const _: () = assert!(size_of::<Vortex>() == 16);
const _: () = assert!(offset_of!(Vortex, inv_z2) == 12);

/// Beyond `r^2 / zeta^2 = EXP_CUTOFF_F32` the factor `1 - exp(-r^2 / zeta^2)` rounds to
/// exactly 1 in f32 (`exp(-18) < 2^-25`), so the shader skips the `exp` there (the f64
/// evaluator's cutoff, `field::EXP_CUTOFF`, is wider for the same reason in f64).
pub const EXP_CUTOFF_F32: f32 = 18.0;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Obstacle {
    pub cx: f32,
    pub cy: f32,
    pub vx: f32,
    pub vy: f32,
    pub r0: f32,
    pub growth: f32,
    /// The depths (metres) between which a 3-D obstacle stands; one without a depth range
    /// spans `[-f32::MAX, f32::MAX]`. Unread in 2-D.
    pub z_top: f32,
    pub z_bottom: f32,
}

const _: () = assert!(size_of::<Obstacle>() == 32);
const _: () = assert!(offset_of!(Obstacle, r0) == 16);

/// The segments `[begin, end)` one dispatch walks (`Window` in the shader; see
/// `gpu::budget`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Window {
    pub begin: u32,
    pub end: u32,
    pub _pad: [u32; 2],
}

const _: () = assert!(size_of::<Window>() == 16);

/// Bytes between windows in their buffer: dynamic uniform offsets are multiples of the
/// device's `min_uniform_buffer_offset_alignment`, at most 256.
pub const WINDOW_STRIDE: u64 = 256;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PathResult {
    pub travel_time_s: f32,
    pub flags: u32,
    /// Where speed is a gene, `sum_i t_i V_i^3` (m^3/s^2): the path's energy is then
    /// `P_h T + k` times it (MODEL.md §21). 0 otherwise.
    pub work: f32,
}

const _: () = assert!(size_of::<PathResult>() == 12);
