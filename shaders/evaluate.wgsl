// Population evaluator: MODEL.md §3-6 in f32, one workgroup per candidate path.
//
// Mapping of work to threads, and why:
// - One workgroup (WG = 256 invocations) per path. The arrival times are a prefix sum over
//   the path's segments, and a workgroup can scan in shared memory with barriers, which a
//   thread-per-path mapping cannot; it also spreads a population of 200 over 200 x 256
//   invocations, enough to keep a large GPU busy, while 1,000,000 paths are simply more
//   workgroups (a 2-D grid, since one dimension holds at most 65,535).
// - The path's N + 1 segments are walked in tiles of WG: each invocation takes one
//   segment, computes its two end points from the spline table, the current at its
//   midpoint (the vortex sum, the bulk of the work), and its time; the tile is scanned,
//   the running carry added, and each invocation then tests its segment's end point
//   against the domain and every obstacle at that point's own arrival time. Workgroup
//   memory stays at one tile whatever N is.
// - Positions are relative to the start S (cells), so f32 keeps ~1e-7 relative precision
//   on the small numbers that matter.
//
// - A gridded current (MODEL.md §15) is one more storage buffer, `grid`: node x and y (cells
//   relative to S), frame times (s), the frames' (u, v), and a land flag per grid cell.
//   A steady grid (grid_mode 1) is sampled in `current_at` like the vortices. A time-varying
//   one (grid_mode 2) needs segment i's arrival tau_{i-1} before its current (and one
//   predictor step from there to the time it passes the midpoint), so the times
//   cannot be computed in parallel: each invocation still computes its segment's points,
//   the vortex sum and the land test (the bulk of the work) in parallel, then invocation 0
//   walks the tile's segments in order (`walk_tile`), sampling the grid at the running
//   time, and writes the tile's cumulative times where the scan would have. That leaves 255
//   of 256 invocations idle during the walk, so the evaluator runs such grids through the
//   second entry point, `evaluate_walk`: one invocation per path, its segments in order.
//
// - 3-D paths (MODEL.md §19, params.dims == 3): the control points carry a depth (metres,
//   positive down) as a third coordinate; each invocation also computes its segment's end
//   depths (`spline_depth`), scales the analytic current at the midpoint by exp(-z / H),
//   times the segment along its 3-D direction (`segment_time` with its depths), flags the pitch limit
//   (`too_steep`), and tests the end point against the floor and each obstacle's depth
//   range. A z-level grid (params.grid_levels levels) is sampled at the midpoint's depth
//   (`levels_sample`: the two bracketing levels, linear between them; land where either has
//   a land corner, or below the deepest), in `time_segment`, which also flags its land.
//   A 2-D scenario has depth 0 everywhere, a floor at 0 and obstacles spanning every
//   depth, so the depth tests in `check_point` always pass there.
//
// - Speed genes (MODEL.md §21, SPEEDS): a control point's speed follows its position; each
//   segment's through-water speed is the speed spline at its midpoint parameter
//   (`segment_speed`, from the rows after the path points' in the spline table), §4 runs at
//   it, and the walk sums t_i V_i^3 into the result's `work` for the host's energy. Only
//   `evaluate_walk` runs them (the tile scan would need a second reduction).
//
// - Segment windows: a generation may run as several dispatches over consecutive ranges of
//   segments (`window`, a dynamic offset into one uniform buffer), each path's running
//   (travel time, flags) carried between them in `results`. lavapipe (Mesa's llvmpipe) ends
//   every loop of an invocation for good once the invocation has run 65,535 loop iterations
//   in all (LP_MAX_TGSI_LOOP_ITERATIONS, shared by every loop of a shader), which a
//   per-path walk of 1,153 segments with a few bisections each passes silently, so the host
//   sizes the windows to stay far below it (`gpu::budget`). The arithmetic does not depend
//   on the windows: one window or many give the same bits.
//
// Its CPU port is `src/evaluation/gpu/evaluate_wgsl.rs`: every function here has a twin of
// the same name there (`polygon_point`, `spline_point`, `spline_depth`, `current_at`,
// `vortex_sum`, `tile_at`, `tile_header`, `horner`, `tile_sum`, `segment_time`, `decay`,
// `polygon_speed`, `segment_speed`, `looked_up`, `time_segment`, `check_point`, the tile
// scan as `scan_tile`, `evaluate`, `evaluate_walk`), in f32, loops in the same shape; change both together (`current_at4`
// and `tile_sum4` are `current_at` four times, the same arithmetic). The f64 reference
// stages of `src/evaluation/cpu/` map onto these: `sample_path` = `spline_point`,
// `segment_currents` = `current_at`, `segment_times` and `piece_time` = `segment_time`,
// `walk` = `time_segment` in order, `arrival_times` = the tile scan plus carry,
// `check_path` = `check_point`. Keep the structs
// in sync with `src/evaluation/gpu/layout.rs`.

// Pipeline-overridable constants: each pipeline is specialised to its scenario's kind
// (`Kind` in src/evaluation/gpu/pipeline.rs, which sets them from the same `Params` the
// shader reads), so that the branches a kind never takes are compiled out. lavapipe pays for
// every branch compiled in, taken or not (the paper's 50-vortex field ran 4x slower with
// the 3-D and time-varying branches present). The values always equal their `params`
// twins: `dims`, `grid_mode`, `grid_curvi`, `grid_levels > 0`, `tiles_nx > 0`,
// `n_obstacles > 0`, `debug`, `speeds`.
override DIMS: u32 = 2u;
override GRID_MODE: u32 = 0u;
override CURVI: bool = false;
override LEVELS: bool = false;
override TILED: bool = false;
override OBSTACLES: bool = true;
override DEBUG: bool = false;
// Speed is a gene (params.speeds, MODEL.md §21); only `evaluate_walk` runs such paths.
override SPEEDS: bool = false;

const WG: u32 = 256u;
// Invocations per workgroup of `evaluate_walk`, one path each.
const WALK_WG: u32 = 64u;

const INFEASIBLE: u32 = 1u;     // current_too_strong
const OUT_OF_DOMAIN: u32 = 2u;
const COLLISION: u32 = 4u;
const LAND: u32 = 8u;
const TOO_STEEP: u32 = 16u;    // a 3-D segment steeper than the pitch limit (MODEL.md §19)

const R2_EPS: f32 = 1e-12;
const MIN_GROUND_SPEED: f32 = 1e-9;
// Beyond r^2 / zeta^2 = 18, 1 - exp(-r^2 / zeta^2) rounds to exactly 1 in f32 (EXP_CUTOFF_F32).
const EXP_CUTOFF: f32 = 18.0;

struct Params {
    n_points: u32,
    n_segments: u32,
    m: u32,
    degree: u32,
    n_vortices: u32,
    n_obstacles: u32,
    debug: u32,
    // 1: the grid is curvilinear (MODEL.md §17), its nodes and buckets in `grid`.
    grid_curvi: u32,
    speed2: f32,
    cell_size_m: f32,
    // A curvilinear grid's bucket side, cells.
    grid_bucket: f32,
    // 1 where speed is a gene (MODEL.md §21): a control point's speed (m/s) follows its
    // position, and the speed spline's rows (one per segment) follow the path points' in
    // spline_first and spline_weights.
    speeds: u32,
    goal: vec2<f32>,
    domain_lo: vec2<f32>,
    domain_hi: vec2<f32>,
    background: vec2<f32>,
    // Nodes along x and y, frames; grid_mode 0 none, 1 steady, 2 time-varying.
    grid_nx: u32,
    grid_ny: u32,
    grid_frames: u32,
    grid_mode: u32,
    // 2, or 3 in a 3-D scenario (MODEL.md §19): control points are then (x, y, z), z in
    // metres, positive down.
    dims: u32,
    // 1 / H (per metre) of the analytic current's decay exp(-z / H); 0 for none.
    inv_decay: f32,
    // tan(max_pitch)^2.
    tan2_pitch: f32,
    // The sea floor, metres (0 in 2-D, where every depth is 0).
    depth_m: f32,
    start_z: f32,
    goal_z: f32,
    // A z-level grid in 3-D: its level count (0 otherwise) and where in `grid` its depths
    // (metres) begin, the levels after the first following them.
    grid_levels: u32,
    levels_base: u32,
    // The vortex tiles (src/evaluation/gpu/pack.rs, `pack_tiles`): counts along x and y (0:
    // the vortices are summed directly), where in `grid` their table begins, 1 / side.
    tiles_nx: u32,
    tiles_ny: u32,
    tiles_base: u32,
    tile_inv_size: f32,
    // Tile (0, 0)'s lower-left corner, cells relative to S.
    tile_origin: vec2<f32>,
    // 1 / h, h a tile's half diagonal: the series' variable is (z - z0) / h.
    tile_inv_h: f32,
    // An ensemble's members in `grid` (MODEL.md §20), 1 for a plain grid: an invocation
    // evaluates path id / members in member id % members.
    members: u32,
    // Where in `grid` member 1's (u, v) frames begin, each further member's a level block on.
    members_base: u32,
    _pad4: u32,
    _pad5: u32,
    _pad6: u32,
}

struct Vortex {
    cx: f32,
    cy: f32,
    a: f32,        // eta / (2 pi)
    inv_z2: f32,   // 1 / zeta^2
}

struct Obstacle {
    cx: f32,
    cy: f32,
    vx: f32,       // cells / s
    vy: f32,
    r0: f32,       // cells
    growth: f32,   // cells / s
    // Depths (m) between which it stands; [-f32::MAX, f32::MAX] without a range (and in 2-D,
    // where every point's depth is 0).
    z_top: f32,
    z_bottom: f32,
}

struct PathResult {
    travel_time_s: f32,
    flags: u32,
    // Where speed is a gene, sum_i t_i V_i^3 (m^3/s^2), which the host turns into energy
    // (MODEL.md §21); 0 otherwise.
    work: f32,
}

// The segments [begin, end) this dispatch walks; a path's state comes from `results` when
// begin > 0.
struct Window {
    begin: u32,
    end: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> vortices: array<Vortex>;
@group(0) @binding(2) var<storage, read> obstacles: array<Obstacle>;
@group(0) @binding(3) var<storage, read> spline_first: array<u32>;
@group(0) @binding(4) var<storage, read> spline_weights: array<f32>;
// The m free control points of each path of this dispatch, relative to S, cells, `stride()`
// coordinates each (a 3-D point's depth in metres and a speed gene in m/s, as they are).
@group(0) @binding(5) var<storage, read> control_points: array<f32>;
// One per path and member of this dispatch, a path's members side by side; its length is
// the dispatch's path count times params.members.
@group(0) @binding(6) var<storage, read_write> results: array<PathResult>;
// Only written when DEBUG (params.debug != 0): (x, y, tau, z) per path point.
@group(0) @binding(7) var<storage, read_write> trace: array<vec4<f32>>;
// [x nodes | y nodes | frame times | (u, v) per frame, row, node | land per cell (0 or 1)];
// curvilinear: every node's x, then every node's y, ..., land, then the buckets (u32 bits):
// counts along x and y, each bucket's first quadrilateral, the quadrilaterals. A z-level
// grid in 3-D: its first level is that grid; at params.levels_base follow the levels'
// depths (m), then each further level's (u, v) frames and land flags.
@group(0) @binding(8) var<storage, read> grid: array<f32>;
@group(0) @binding(9) var<uniform> window: Window;

var<workgroup> scan: array<f32, WG>;
// Time-varying grid only: each invocation's segment ends and its vortex-part current.
var<workgroup> seg_a: array<vec2<f32>, WG>;
var<workgroup> seg_b: array<vec2<f32>, WG>;
var<workgroup> seg_c: array<vec2<f32>, WG>;
// And, in 3-D, its end depths.
var<workgroup> seg_z: array<vec2<f32>, WG>;
var<workgroup> flags: atomic<u32>;
// The ensemble member this invocation evaluates (MODEL.md §20), 0 for a plain grid: it picks
// whose (u, v) frames and land `level_uv` gives.
var<private> member: u32;
var<workgroup> carry: f32;

// Sets failure bits of this path. Most points set none, and skipping the atomic then keeps
// the invocations of a subgroup from queueing on one workgroup-memory word.
fn flag(bits: u32) {
    if (bits != 0u) {
        atomicOr(&flags, bits);
    }
}

// Coordinates per control point: x, y, the depth in 3-D, the speed where it is a gene.
fn stride() -> u32 {
    return DIMS + select(0u, 1u, SPEEDS);
}

// Point j of the control polygon [S, p_1..p_m, D], relative to S.
fn polygon_point(path: u32, j: u32) -> vec2<f32> {
    if (j == 0u) {
        return vec2<f32>(0.0, 0.0);
    }
    if (j == params.m + 1u) {
        return params.goal;
    }
    let k = (path * params.m + j - 1u) * stride();
    return vec2<f32>(control_points[k], control_points[k + 1u]);
}

// The depth of point j of the control polygon (3-D only).
fn polygon_depth(path: u32, j: u32) -> f32 {
    if (j == 0u) {
        return params.start_z;
    }
    if (j == params.m + 1u) {
        return params.goal_z;
    }
    return control_points[(path * params.m + j - 1u) * stride() + 2u];
}

// Point j of the speed polygon [v_1, v_1, ..., v_m, v_m] (MODEL.md §21), m/s. Branches, as
// in polygon_depth, rather than clamp(j, 1, m): with the clamp, lavapipe (Mesa 22.3) spent
// 7 ms and leaked 1 MB in every dispatch.
fn polygon_speed(path: u32, j: u32) -> f32 {
    if (j == 0u) {
        return control_points[path * params.m * stride() + DIMS];
    }
    if (j == params.m + 1u) {
        return control_points[((path + 1u) * params.m - 1u) * stride() + DIMS];
    }
    return control_points[(path * params.m + j - 1u) * stride() + DIMS];
}

// Segment seg's through-water speed: the speed spline at its midpoint parameter, from the
// rows after the path points' (MODEL.md §21; the f64 reference's `SplineTable::values`).
fn segment_speed(path: u32, seg: u32) -> f32 {
    let w = params.degree + 1u;
    let row = params.n_points + seg;
    let first = spline_first[row];
    let k = row * w;
    var v = 0.0;
    v += spline_weights[k] * polygon_speed(path, first);
    v += spline_weights[k + 1u] * polygon_speed(path, first + 1u);
    if (w > 2u) {
        v += spline_weights[k + 2u] * polygon_speed(path, first + 2u);
    }
    if (w > 3u) {
        v += spline_weights[k + 3u] * polygon_speed(path, first + 3u);
    }
    if (w > 4u) {
        v += spline_weights[k + 4u] * polygon_speed(path, first + 4u);
    }
    if (w > 5u) {
        v += spline_weights[k + 5u] * polygon_speed(path, first + 5u);
    }
    return v;
}

// Stage 1: path point K_i from the precomputed basis weights.
fn spline_point(path: u32, i: u32) -> vec2<f32> {
    if (i == 0u) {
        return vec2<f32>(0.0, 0.0);
    }
    if (i == params.n_points - 1u) {
        return params.goal;
    }
    let w = params.degree + 1u;
    let first = spline_first[i];
    let k = i * w;
    // The degree's (at most 6) terms written out: lavapipe pays for every loop it enters.
    var p = vec2<f32>(0.0, 0.0);
    p += spline_weights[k] * polygon_point(path, first);
    p += spline_weights[k + 1u] * polygon_point(path, first + 1u);
    if (w > 2u) {
        p += spline_weights[k + 2u] * polygon_point(path, first + 2u);
    }
    if (w > 3u) {
        p += spline_weights[k + 3u] * polygon_point(path, first + 3u);
    }
    if (w > 4u) {
        p += spline_weights[k + 4u] * polygon_point(path, first + 4u);
    }
    if (w > 5u) {
        p += spline_weights[k + 5u] * polygon_point(path, first + 5u);
    }
    return p;
}

// Stage 1 in depth: the depth of path point K_i (0 in 2-D).
fn spline_depth(path: u32, i: u32) -> f32 {
    if (DIMS != 3u) {
        return 0.0;
    }
    if (i == 0u) {
        return params.start_z;
    }
    if (i == params.n_points - 1u) {
        return params.goal_z;
    }
    let w = params.degree + 1u;
    let first = spline_first[i];
    let k = i * w;
    var z = 0.0;
    z += spline_weights[k] * polygon_depth(path, first);
    z += spline_weights[k + 1u] * polygon_depth(path, first + 1u);
    if (w > 2u) {
        z += spline_weights[k + 2u] * polygon_depth(path, first + 2u);
    }
    if (w > 3u) {
        z += spline_weights[k + 3u] * polygon_depth(path, first + 3u);
    }
    if (w > 4u) {
        z += spline_weights[k + 4u] * polygon_depth(path, first + 4u);
    }
    if (w > 5u) {
        z += spline_weights[k + 5u] * polygon_depth(path, first + 5u);
    }
    return z;
}

// The cell of an increasing axis (at grid offset `off`, n nodes) holding x: the one to the
// right of a node x lies on, the last one on the last node; and the fraction across it.
struct Cell {
    i: u32,
    f: f32,
}

fn grid_locate(off: u32, n: u32, x: f32) -> Cell {
    // Nodes <= x, by bisection (partition_point).
    var lo = 0u;
    var hi = n;
    while (lo < hi) {
        let mid = (lo + hi) / 2u;
        if (grid[off + mid] <= x) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    let i = clamp(lo, 1u, n - 1u) - 1u;
    let a = grid[off + i];
    return Cell(i, (x - a) / (grid[off + i + 1u] - a));
}

// How far outside a quadrilateral (in fractions of it) a point still counts as inside: in
// f32 a point on a shared edge must land in one of the two.
const CURVI_TOL: f32 = 1e-4;

// A point's quadrilateral on a curvilinear grid and its bilinear coordinates; found = false
// where none holds it.
struct Quad {
    i: u32,
    fx: f32,
    j: u32,
    fy: f32,
    found: bool,
}

fn cross2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.y - a.y * b.x;
}

// The inverse bilinear map of the quadrilateral c00 c10 c01 c11 at q: a quadratic in fy,
// its roots in the cancellation-free form (which covers the parallelogram, k2 = 0, too).
fn inverse_bilinear(c00: vec2<f32>, c10: vec2<f32>, c01: vec2<f32>, c11: vec2<f32>, q: vec2<f32>) -> vec3<f32> {
    let e = c10 - c00;
    let f = c01 - c00;
    let g = c00 - c10 + c11 - c01;
    let h = q - c00;
    let k2 = cross2(g, f);
    let k1 = cross2(e, f) + cross2(h, g);
    let k0 = cross2(h, e);
    let disc = k1 * k1 - 4.0 * k0 * k2;
    if (disc < 0.0) {
        return vec3<f32>(0.0, 0.0, 0.0);
    }
    let sq = -0.5 * (k1 + select(-sqrt(disc), sqrt(disc), k1 >= 0.0));
    for (var r = 0u; r < 2u; r++) {
        let fy = select(sq / k2, k0 / sq, r == 0u);
        let d = e + g * fy;
        var fx: f32;
        if (abs(d.x) >= abs(d.y)) {
            fx = (h.x - f.x * fy) / d.x;
        } else {
            fx = (h.y - f.y * fy) / d.y;
        }
        if (fx >= -CURVI_TOL && fx <= 1.0 + CURVI_TOL && fy >= -CURVI_TOL && fy <= 1.0 + CURVI_TOL) {
            return vec3<f32>(clamp(fx, 0.0, 1.0), clamp(fy, 0.0, 1.0), 1.0);
        }
    }
    return vec3<f32>(0.0, 0.0, 0.0);
}

fn grid_node(n: u32) -> vec2<f32> {
    return vec2<f32>(grid[n], grid[params.grid_nx * params.grid_ny + n]);
}

// The curvilinear grid's quadrilateral holding q (relative to S, clamped to the domain),
// through q's bucket, lowest index first.
fn curvi_locate(q: vec2<f32>) -> Quad {
    let nx = params.grid_nx;
    let ny = params.grid_ny;
    let nt = params.grid_frames;
    let idx = 2u * nx * ny + nt + 2u * nt * nx * ny + (nx - 1u) * (ny - 1u);
    let bx = bitcast<u32>(grid[idx]);
    let by = bitcast<u32>(grid[idx + 1u]);
    let size = params.grid_bucket;
    let xb = min(u32(max(floor((q.x - params.domain_lo.x) / size), 0.0)), bx - 1u);
    let yb = min(u32(max(floor((q.y - params.domain_lo.y) / size), 0.0)), by - 1u);
    let b = idx + 2u + yb * bx + xb;
    let quads = idx + 2u + bx * by + 1u;
    for (var k = bitcast<u32>(grid[b]); k < bitcast<u32>(grid[b + 1u]); k++) {
        let cell = bitcast<u32>(grid[quads + k]);
        let i = cell % (nx - 1u);
        let j = cell / (nx - 1u);
        let n = j * nx + i;
        let r = inverse_bilinear(grid_node(n), grid_node(n + 1u), grid_node(n + nx), grid_node(n + nx + 1u), q);
        if (r.z != 0.0) {
            return Quad(i, r.x, j, r.y, true);
        }
    }
    return Quad(0u, 0.0, 0u, 0.0, false);
}

// The grid cell holding p (relative to S, clamped to the domain) and the fractions across
// it; found = false where none holds it (on a curvilinear grid).
fn grid_cell(p: vec2<f32>) -> Quad {
    let q = clamp(p, params.domain_lo, params.domain_hi);
    if (CURVI) {
        return curvi_locate(q);
    }
    let cx = grid_locate(0u, params.grid_nx, q.x);
    let cy = grid_locate(params.grid_nx, params.grid_ny, q.y);
    return Quad(cx.i, cx.f, cy.i, cy.f, true);
}

// Offset in `grid` of the nodes' geometry's end: the frame times start there.
fn grid_geo() -> u32 {
    let nx = params.grid_nx;
    let ny = params.grid_ny;
    return select(nx + ny, 2u * nx * ny, CURVI);
}

// Offset in `grid` of depth level k's (u, v) frames, its land flags right after them: level
// 0 where a 2-D grid has them, the others after the depths at `levels_base`.
// An ensemble's member m > 0 has its frames and land at `members_base`, a block per
// member after the first (in 3-D, a block per level of each member).
fn level_uv(k: u32) -> u32 {
    let nx = params.grid_nx;
    let ny = params.grid_ny;
    let nt = params.grid_frames;
    let block = 2u * nt * nx * ny + (nx - 1u) * (ny - 1u);
    if (member != 0u) {
        let levels = max(params.grid_levels, 1u);
        return params.members_base + ((member - 1u) * levels + k) * block;
    }
    if (k == 0u) {
        return grid_geo() + nt;
    }
    return params.levels_base + params.grid_levels + (k - 1u) * block;
}

// Level `level`'s current in cell c at time t, bilinear in space, linear in time; z = 1
// where the cell has a land corner, where the current is undefined.
fn grid_values(c: Quad, t: f32, level: u32) -> vec3<f32> {
    let nx = params.grid_nx;
    let ny = params.grid_ny;
    let nt = params.grid_frames;
    let uv0 = level_uv(level);
    let land = uv0 + 2u * nt * nx * ny;
    if (grid[land + c.j * (nx - 1u) + c.i] != 0.0) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    // Frames bracketing t; the nearest holds outside.
    let t0 = grid_geo();
    var k0 = 0u;
    var k1 = 0u;
    var w = 0.0;
    if (nt > 1u && t > grid[t0]) {
        if (t >= grid[t0 + nt - 1u]) {
            k0 = nt - 1u;
            k1 = nt - 1u;
        } else {
            let f = grid_locate(t0, nt, t);
            k0 = f.i;
            k1 = f.i + 1u;
            w = f.f;
        }
    }
    let n00 = c.j * nx + c.i;
    var v = vec2<f32>(0.0, 0.0);
    for (var s = 0u; s < 2u; s++) {
        let k = select(k0, k1, s == 1u);
        let ws = select(1.0 - w, w, s == 1u);
        if (ws == 0.0 && s == 1u) {
            break;
        }
        let b = uv0 + 2u * (k * nx * ny + n00);
        let r = b + 2u * nx;
        let v00 = vec2<f32>(grid[b], grid[b + 1u]);
        let v10 = vec2<f32>(grid[b + 2u], grid[b + 3u]);
        let v01 = vec2<f32>(grid[r], grid[r + 1u]);
        let v11 = vec2<f32>(grid[r + 2u], grid[r + 3u]);
        let lo = (1.0 - c.fx) * v00 + c.fx * v10;
        let up = (1.0 - c.fx) * v01 + c.fx * v11;
        v += ws * ((1.0 - c.fy) * lo + c.fy * up);
    }
    return vec3<f32>(v, 0.0);
}

// The grid's current at p (relative to S) at time t, points clamped to the domain; z = 1
// over land (and, on a curvilinear grid, in no cell).
fn grid_sample(p: vec2<f32>, t: f32) -> vec3<f32> {
    let c = grid_cell(p);
    if (!c.found) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return grid_values(c, t, 0u);
}

// The z-level grid's two levels about depth z and the second's weight: (0, 0, 0) above the
// first level, found = false below the last (MODEL.md §19).
struct Bracket {
    a: u32,
    b: u32,
    w: f32,
    found: bool,
}

fn level_bracket(z: f32) -> Bracket {
    let n = params.grid_levels;
    let d = params.levels_base;
    if (z <= grid[d]) {
        return Bracket(0u, 0u, 0.0, true);
    }
    // Levels at or above z (partition_point; a model has tens of levels).
    var k = 0u;
    while (k < n && grid[d + k] <= z) {
        k++;
    }
    if (k == n) {
        return Bracket(n - 1u, n - 1u, 0.0, z == grid[d + n - 1u]);
    }
    let lo = grid[d + k - 1u];
    return Bracket(k - 1u, k, (z - lo) / (grid[d + k] - lo), true);
}

// A z-level grid's current at p, depth z, time t: linear in depth between the bracketing
// levels; z = 1 where either has a land corner or below the deepest level: the sea floor.
fn levels_sample(p: vec2<f32>, z: f32, t: f32) -> vec3<f32> {
    let br = level_bracket(z);
    if (!br.found) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    let c = grid_cell(p);
    if (!c.found) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    let ga = grid_values(c, t, br.a);
    if (ga.z != 0.0 || br.a == br.b) {
        return ga;
    }
    let gb = grid_values(c, t, br.b);
    if (gb.z != 0.0) {
        return gb;
    }
    return vec3<f32>((1.0 - br.w) * ga.xy + br.w * gb.xy, 0.0);
}

// Vortex v's current at p (MODEL.md §2).
fn vortex_term(v: Vortex, p: vec2<f32>) -> vec2<f32> {
    let dx = p.x - v.cx;
    let dy = p.y - v.cy;
    let r2 = dx * dx + dy * dy;
    if (r2 < R2_EPS) {
        return vec2<f32>(0.0, 0.0);
    }
    var f = v.a / r2;
    let x = r2 * v.inv_z2;
    if (x < EXP_CUTOFF) {
        f *= 1.0 - exp(-x);
    }
    return vec2<f32>(-f * dy, f * dx);
}

// The part of the current a steady grid adds at p (none without one, or with z-levels).
fn steady_grid_at(p: vec2<f32>) -> vec2<f32> {
    if (GRID_MODE == 1u && !LEVELS) {
        return grid_sample(p, 0.0).xy;
    }
    return vec2<f32>(0.0, 0.0);
}

// The vortex tile holding p, or NO_TILE outside the tiles (or for a field summed directly).
const NO_TILE: u32 = 0xffffffffu;

fn tile_at(p: vec2<f32>) -> u32 {
    if (!TILED) {
        return NO_TILE;
    }
    let f = (p - params.tile_origin) * params.tile_inv_size;
    if (f.x >= 0.0 && f.y >= 0.0 && f.x < f32(params.tiles_nx) && f.y < f32(params.tiles_ny)) {
        return u32(f.y) * params.tiles_nx + u32(f.x);
    }
    return NO_TILE;
}

// Tile t's header, four words at tiles_base + 4 t: its centre z0, where its data begin
// (relative to tiles_base), its term count | its near count << 16. Its data: the terms'
// (re, im), lowest first, then its near vortices' indices.
struct TileHeader {
    centre: vec2<f32>,
    at: u32,
    n_terms: u32,
    n_near: u32,
}

fn tile_header(t: u32) -> TileHeader {
    let h = params.tiles_base + 4u * t;
    let counts = bitcast<u32>(grid[h + 3u]);
    return TileHeader(
        vec2<f32>(grid[h], grid[h + 1u]),
        params.tiles_base + bitcast<u32>(grid[h + 2u]),
        counts & 0xffffu,
        counts >> 16u,
    );
}

// One step of Horner's scheme in complex numbers: w z + c.
fn horner(w: vec2<f32>, z: vec2<f32>, c: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(w.x * z.x - w.y * z.y + c.x, w.x * z.y + w.y * z.x + c.y);
}

// c0 plus the vortices at p through tile t (src/model/field/expansion.rs): the sum of every
// vortex far from the tile as one power series in (p - z0) / h, by Horner's scheme, then the
// literal terms of the few near ones.
fn tile_sum(t: u32, p: vec2<f32>, c0: vec2<f32>) -> vec2<f32> {
    let hd = tile_header(t);
    let z = (p - hd.centre) * params.tile_inv_h;
    let at = hd.at;
    var w = vec2<f32>(0.0, 0.0);
    for (var n = hd.n_terms; n > 0u; n--) {
        w = horner(w, z, vec2<f32>(grid[at + 2u * n - 2u], grid[at + 2u * n - 1u]));
    }
    var c = vec2<f32>(c0.x + w.x, c0.y - w.y);
    let near = at + 2u * hd.n_terms;
    for (var j = 0u; j < hd.n_near; j++) {
        c += vortex_term(vortices[bitcast<u32>(grid[near + j])], p);
    }
    return c;
}

// `current_at` at four points of one tile t: `tile_sum`'s loops once for the four, each
// point's arithmetic as `tile_sum`'s (so the same bits), a quarter of the loop entries.
fn tile_sum4(t: u32, p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>, p3: vec2<f32>) -> Four {
    let hd = tile_header(t);
    let z0 = (p0 - hd.centre) * params.tile_inv_h;
    let z1 = (p1 - hd.centre) * params.tile_inv_h;
    let z2 = (p2 - hd.centre) * params.tile_inv_h;
    let z3 = (p3 - hd.centre) * params.tile_inv_h;
    let at = hd.at;
    var w0 = vec2<f32>(0.0, 0.0);
    var w1 = vec2<f32>(0.0, 0.0);
    var w2 = vec2<f32>(0.0, 0.0);
    var w3 = vec2<f32>(0.0, 0.0);
    for (var n = hd.n_terms; n > 0u; n--) {
        let c = vec2<f32>(grid[at + 2u * n - 2u], grid[at + 2u * n - 1u]);
        w0 = horner(w0, z0, c);
        w1 = horner(w1, z1, c);
        w2 = horner(w2, z2, c);
        w3 = horner(w3, z3, c);
    }
    let b = params.background;
    var c0 = vec2<f32>(b.x + w0.x, b.y - w0.y);
    var c1 = vec2<f32>(b.x + w1.x, b.y - w1.y);
    var c2 = vec2<f32>(b.x + w2.x, b.y - w2.y);
    var c3 = vec2<f32>(b.x + w3.x, b.y - w3.y);
    let near = at + 2u * hd.n_terms;
    for (var j = 0u; j < hd.n_near; j++) {
        let v = vortices[bitcast<u32>(grid[near + j])];
        c0 += vortex_term(v, p0);
        c1 += vortex_term(v, p1);
        c2 += vortex_term(v, p2);
        c3 += vortex_term(v, p3);
    }
    return Four(
        c0 + steady_grid_at(p0),
        c1 + steady_grid_at(p1),
        c2 + steady_grid_at(p2),
        c3 + steady_grid_at(p3),
    );
}

// c0 plus the vortices' part of the current at p: through p's tile where there is one, else
// every vortex's literal term.
fn vortex_sum(p: vec2<f32>, c0: vec2<f32>) -> vec2<f32> {
    let t = tile_at(p);
    if (t != NO_TILE) {
        return tile_sum(t, p, c0);
    }
    var c = c0;
    for (var k = 0u; k < params.n_vortices; k++) {
        c += vortex_term(vortices[k], p);
    }
    return c;
}

// The vortex sum and background at p; with a steady grid, the grid too (a land point gets
// no grid term here: `segment_time`'s caller flags it from `grid_sample`).
fn current_at(p: vec2<f32>) -> vec2<f32> {
    return vortex_sum(p, params.background) + steady_grid_at(p);
}

// `current_at` at the four midpoints of a block of the per-path walk, each point's sum in the
// same order as `current_at`'s (so the same bits), with a quarter of the loop entries: untiled,
// one pass over the vortices; tiled, one pass over the tile's series and near list where the
// four share a tile (`tile_sum4`), else each point through its own.
struct Four {
    c0: vec2<f32>,
    c1: vec2<f32>,
    c2: vec2<f32>,
    c3: vec2<f32>,
}

fn current_at4(p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>, p3: vec2<f32>) -> Four {
    if (TILED) {
        let t = tile_at(p0);
        if (t != NO_TILE && tile_at(p1) == t && tile_at(p2) == t && tile_at(p3) == t) {
            return tile_sum4(t, p0, p1, p2, p3);
        }
        return Four(current_at(p0), current_at(p1), current_at(p2), current_at(p3));
    }
    var c0 = params.background;
    var c1 = params.background;
    var c2 = params.background;
    var c3 = params.background;
    for (var k = 0u; k < params.n_vortices; k++) {
        let v = vortices[k];
        c0 += vortex_term(v, p0);
        c1 += vortex_term(v, p1);
        c2 += vortex_term(v, p2);
        c3 += vortex_term(v, p3);
    }
    return Four(
        c0 + steady_grid_at(p0),
        c1 + steady_grid_at(p1),
        c2 + steady_grid_at(p2),
        c3 + steady_grid_at(p3),
    );
}

// Whether the segment a -> b has its midpoint over land (any time). A z-level grid's land
// depends on the depth: `time_segment` flags it.
fn over_land(a: vec2<f32>, b: vec2<f32>) -> bool {
    return GRID_MODE != 0u && !LEVELS && grid_sample(0.5 * (a + b), 0.0).z != 0.0;
}

// Stage 2: the time of the segment a -> b (cells; in 3-D from depth za to zb, metres) in
// the horizontal current c at its midpoint at through-water speed sqrt(speed2) (MODEL.md §4;
// §19's 3-D direction; §21's segment speed), or -1 when it is infeasible. The plane's formula and the 3-D one round differently (the 2-D path's
// bits are the f64 reference's `piece_time`'s without `dz`, the 3-D one's with it), so
// each dimension keeps its own; DIMS compiles the other out.
fn segment_time(a: vec2<f32>, b: vec2<f32>, za: f32, zb: f32, c: vec2<f32>, speed2: f32) -> f32 {
    if (DIMS == 3u) {
        let h = (b - a) * params.cell_size_m;
        let dz = zb - za;
        let len = sqrt(dot(h, h) + dz * dz);
        if (len <= 0.0) {
            return 0.0;
        }
        let c_par = dot(c, h) / len;
        // |c|^2 - c_par^2 >= 0 exactly; rounding may take a hair off it.
        let disc = speed2 - max(dot(c, c) - c_par * c_par, 0.0);
        if (disc < 0.0) {
            return -1.0;
        }
        let g = c_par + sqrt(disc);
        if (g <= MIN_GROUND_SPEED) {
            return -1.0;
        }
        return len / g;
    }
    let d = b - a;
    let len = length(d);
    if (len <= 0.0) {
        return 0.0;
    }
    let u = d / len;
    let c_par = dot(c, u);
    let c_perp = c.x * u.y - c.y * u.x;
    let disc = speed2 - c_perp * c_perp;
    if (disc < 0.0) {
        return -1.0;
    }
    let g = c_par + sqrt(disc);
    if (g <= MIN_GROUND_SPEED) {
        return -1.0;
    }
    return len * params.cell_size_m / g;
}

// exp(x) for x <= 0 within about 2 ulp, for the current's decay exp(-z / H) (MODEL.md §19).
// WGSL lets `exp` be off by 3 + 2|x| ulp (lavapipe is), and a segment that crawls against
// the current a few mm/s over ground turns the current's relative error into V / g times
// that in its time: 1.6e-4 of a path's time, beyond §12's 1e-4, on the deep route with speed
// genes. Cody and Waite's reduction x = n ln 2 + r (ln 2 in two parts, the first exact in
// n times it), |r| <= ln 2 / 2, then exp(r) by its Taylor polynomial to r^7 (truncation
// below 6e-9).
fn decay(x: f32) -> f32 {
    if (x < -87.0) {
        return 0.0;
    }
    let n = round(x * 1.4426950409);
    let r = (x - n * 0.693145752) - n * 1.4286068e-6;
    var q = 1.0 / 5040.0;
    q = q * r + 1.0 / 720.0;
    q = q * r + 1.0 / 120.0;
    q = q * r + 1.0 / 24.0;
    q = q * r + 1.0 / 6.0;
    q = q * r + 0.5;
    q = q * r + 1.0;
    q = q * r + 1.0;
    return ldexp(q, i32(n));
}

// Whether a 3-D segment climbs or dives more steeply than the vehicle can:
// |dz| > h tan(max_pitch), squared.
fn too_steep(a: vec2<f32>, b: vec2<f32>, za: f32, zb: f32) -> bool {
    let h = (b - a) * params.cell_size_m;
    let dz = zb - za;
    return dz * dz > dot(h, h) * params.tan2_pitch;
}

// A segment's time (0 where infeasible) and failure flags, from `time_segment`.
struct Timed {
    t: f32,
    flags: u32,
}

// A segment's grid part looked up where the segment is timed: a z-level grid's at the
// midpoint's depth in 3-D, else a time-varying 2-D grid's (`current_at` holds a steady
// one's). `.z` is 1 over land.
fn looked_up(m: vec2<f32>, zm: f32, t: f32) -> vec3<f32> {
    if (DIMS == 3u) {
        return levels_sample(m, zm, t);
    }
    return grid_sample(m, t);
}

// Stage 2 for one segment a -> b (depths za to zb in 3-D) entered at t_start at speed
// sqrt(speed2), in either dimension: its time (0 where infeasible) and flags. c is `current_at` of its midpoint; in
// 3-D scaled by the decay and the pitch limit flagged (MODEL.md §19). Where a grid's part
// is looked up per segment (`looked_up`) it is added after one predictor step on a
// time-varying grid (MODEL.md §15), and its land flagged.
fn time_segment(a: vec2<f32>, b: vec2<f32>, za: f32, zb: f32, c: vec2<f32>, t_start: f32, speed2: f32) -> Timed {
    var fl = 0u;
    var cz = c;
    var zm = 0.0;
    if (DIMS == 3u) {
        if (too_steep(a, b, za, zb)) {
            fl = TOO_STEEP;
        }
        zm = 0.5 * (za + zb);
        if (params.inv_decay != 0.0) {
            cz *= decay(-zm * params.inv_decay);
        }
    }
    let looks = select(GRID_MODE == 2u, LEVELS, DIMS == 3u);
    if (!looks) {
        let t = segment_time(a, b, za, zb, cz, speed2);
        if (t < 0.0) {
            return Timed(0.0, fl | INFEASIBLE);
        }
        return Timed(t, fl);
    }
    let m = 0.5 * (a + b);
    let g0 = looked_up(m, zm, t_start);
    if (g0.z != 0.0) {
        return Timed(0.0, fl | LAND | INFEASIBLE);
    }
    let t0 = segment_time(a, b, za, zb, cz + g0.xy, speed2);
    var t = t0;
    if (GRID_MODE == 2u && t0 >= 0.0) {
        let g = looked_up(m, zm, t_start + 0.5 * t0);
        t = segment_time(a, b, za, zb, cz + g.xy, speed2);
    }
    if (t0 < 0.0 || t < 0.0) {
        return Timed(0.0, fl | INFEASIBLE);
    }
    return Timed(t, fl);
}

// Stage 3: the failure flags of path point p at depth z reached at time tau. In 2-D every
// depth is 0, the floor 0 and every obstacle spans all depths, so the depth tests pass.
fn check_point(p: vec2<f32>, z: f32, tau: f32) -> u32 {
    if (any(p < params.domain_lo) || any(p > params.domain_hi) || z < 0.0 || z > params.depth_m) {
        return OUT_OF_DOMAIN;
    }
    if (!OBSTACLES) {
        return 0u;
    }
    for (var k = 0u; k < params.n_obstacles; k++) {
        let o = obstacles[k];
        if (z < o.z_top || z > o.z_bottom) {
            continue;
        }
        let c = vec2<f32>(o.cx + o.vx * tau, o.cy + o.vy * tau);
        let r = o.r0 + o.growth * tau;
        let q = p - c;
        if (dot(q, q) <= r * r) {
            return COLLISION;
        }
    }
    return 0u;
}

// Time-varying grid: the tile's n segments in order, each current sampled when the vehicle
// passes the midpoint (MODEL.md §15); writes the tile's cumulative times into `scan` as the
// scan would. Invocation 0 only.
fn walk_tile(n: u32) {
    var acc = 0.0;
    for (var j = 0u; j < n; j++) {
        let r = time_segment(seg_a[j], seg_b[j], seg_z[j].x, seg_z[j].y, seg_c[j], carry + acc, params.speed2);
        flag(r.flags);
        acc += r.t;
        scan[j] = acc;
    }
    for (var j = n; j < WG; j++) {
        scan[j] = acc;
    }
}

@compute @workgroup_size(WG)
fn evaluate(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // A workgroup per (path, member): uniform over the workgroup, so the barriers below
    // stay in uniform control flow.
    let id = wid.x + wid.y * nwg.x;
    if (id >= arrayLength(&results)) {
        return;
    }
    let path = id / params.members;
    member = id % params.members;
    if (lid == 0u) {
        if (window.begin == 0u) {
            atomicStore(&flags, 0u);
            carry = 0.0;
        } else {
            let r = results[id];
            atomicStore(&flags, r.flags);
            carry = r.travel_time_s;
        }
    }
    workgroupBarrier();

    let nseg = params.n_segments;
    for (var base = window.begin; base < window.end; base += WG) {
        let seg = base + lid;
        var t = 0.0;
        var b = vec2<f32>(0.0, 0.0);
        var zb = 0.0;
        if (seg < nseg) {
            let a = spline_point(path, seg);
            b = spline_point(path, seg + 1u);
            let za = spline_depth(path, seg);
            zb = spline_depth(path, seg + 1u);
            if (over_land(a, b)) {
                flag(LAND);
            }
            let c = current_at(0.5 * (a + b));
            if (GRID_MODE == 2u) {
                seg_a[lid] = a;
                seg_b[lid] = b;
                seg_c[lid] = c;
                seg_z[lid] = vec2<f32>(za, zb);
            } else {
                let r = time_segment(a, b, za, zb, c, 0.0, params.speed2);
                flag(r.flags);
                t = r.t;
            }
            if (seg == 0u) {
                flag(check_point(a, za, 0.0));
                if (DEBUG) {
                    trace[path * params.n_points] = vec4<f32>(a, 0.0, za);
                }
            }
        }
        if (GRID_MODE == 2u) {
            workgroupBarrier();
            if (lid == 0u) {
                walk_tile(min(WG, nseg - base));
            }
            workgroupBarrier();
        } else {
            // Inclusive Hillis-Steele scan of the tile's segment times.
            scan[lid] = t;
            workgroupBarrier();
            for (var off = 1u; off < WG; off <<= 1u) {
                var v = scan[lid];
                if (lid >= off) {
                    v += scan[lid - off];
                }
                workgroupBarrier();
                scan[lid] = v;
                workgroupBarrier();
            }
        }
        let tau = carry + scan[lid];
        if (seg < nseg) {
            flag(check_point(b, zb, tau));
            if (DEBUG) {
                trace[path * params.n_points + seg + 1u] = vec4<f32>(b, tau, zb);
            }
        }
        workgroupBarrier();
        if (lid == WG - 1u) {
            carry = tau;
        }
        workgroupBarrier();
    }

    if (lid == 0u) {
        results[id] = PathResult(carry, atomicLoad(&flags), 0.0);
    }
}

// A per-path walk's state after a segment: its end point and depth, the arrival time there,
// the failure bits and, where speed is a gene, sum t_i V_i^3 so far.
struct Walker {
    a: vec2<f32>,
    za: f32,
    tau: f32,
    fl: u32,
    work: f32,
}

// Segment `seg` of the per-path walk, from `w.a` to `b`, with `c` the `current_at` of its
// midpoint: timed (on a time-varying grid, in the current when the vehicle passes the
// midpoint: one predictor step, MODEL.md §15), at its own speed where speed is a gene, its
// end point checked at its arrival.
fn walk_segment(path: u32, seg: u32, w: Walker, b: vec2<f32>, c: vec2<f32>) -> Walker {
    let a = w.a;
    let za = w.za;
    let zb = spline_depth(path, seg + 1u);
    var fl = w.fl;
    // A time-varying 2-D grid's land is `time_segment`'s to flag (land does not depend on
    // time: its first lookup is also `over_land`'s).
    if ((DIMS == 3u || GRID_MODE != 2u) && over_land(a, b)) {
        fl |= LAND;
    }
    var v = 0.0;
    var speed2 = params.speed2;
    if (SPEEDS) {
        v = segment_speed(path, seg);
        speed2 = v * v;
    }
    let r = time_segment(a, b, za, zb, c, w.tau, speed2);
    fl |= r.flags;
    let t = r.t;
    let work = w.work + t * v * v * v;
    let tau = w.tau + t;
    fl |= check_point(b, zb, tau);
    if (DEBUG) {
        trace[path * params.n_points + seg + 1u] = vec4<f32>(b, tau, zb);
    }
    return Walker(b, zb, tau, fl, work);
}

// One invocation per path (WALK_WG paths per workgroup): the whole path in order, each
// segment's current sampled when the vehicle passes its midpoint on a time-varying grid (one
// predictor step, MODEL.md §15), each end point checked at its own arrival time. No
// workgroup memory and no barriers: paths of a workgroup are independent. The evaluator runs
// it for time-varying grids, and for every field on a software adapter (lavapipe runs a
// workgroup's invocations as SIMD lanes and switches between them at every barrier, which
// the tile scan has 18 of per tile; here 8 paths share the lanes and none waits).
@compute @workgroup_size(WALK_WG)
fn evaluate_walk(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // An invocation per (path, member), a path's members side by side.
    let id = (wid.x + wid.y * nwg.x) * WALK_WG + lid;
    if (id >= arrayLength(&results)) {
        return;
    }
    let path = id / params.members;
    member = id % params.members;
    var fl = 0u;
    var tau = 0.0;
    var work = 0.0;
    // Point `begin` is the last window's last end point, computed the same way.
    let a = spline_point(path, window.begin);
    let za = spline_depth(path, window.begin);
    if (window.begin == 0u) {
        fl = check_point(a, za, 0.0);
        if (DEBUG) {
            trace[path * params.n_points] = vec4<f32>(a, 0.0, za);
        }
    } else {
        let r = results[id];
        tau = r.travel_time_s;
        fl = r.flags;
        work = r.work;
    }
    var w = Walker(a, za, tau, fl, work);
    // Blocks of four segments: their end points, then their currents in one pass over the
    // vortices, then each timed in order (past the window's end, points are clamped to D
    // and their segments skipped).
    let last = params.n_points - 1u;
    for (var seg = window.begin; seg < window.end; seg += 4u) {
        let b0 = spline_point(path, seg + 1u);
        let b1 = spline_point(path, min(seg + 2u, last));
        let b2 = spline_point(path, min(seg + 3u, last));
        let b3 = spline_point(path, min(seg + 4u, last));
        let c = current_at4(0.5 * (w.a + b0), 0.5 * (b0 + b1), 0.5 * (b1 + b2), 0.5 * (b2 + b3));
        w = walk_segment(path, seg, w, b0, c.c0);
        if (seg + 1u < window.end) {
            w = walk_segment(path, seg + 1u, w, b1, c.c1);
        }
        if (seg + 2u < window.end) {
            w = walk_segment(path, seg + 2u, w, b2, c.c2);
        }
        if (seg + 3u < window.end) {
            w = walk_segment(path, seg + 3u, w, b3, c.c3);
        }
    }
    results[id] = PathResult(w.tau, w.fl, w.work);
}
