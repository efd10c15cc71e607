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
// Its CPU port is `src/cpu/shader.rs`: every function here has a twin of the same name there
// (`polygon_point`, `spline_point`, `current_at`, `segment_time`, `check_point`, the tile
// scan as `scan_tile`, `evaluate`), in f32, loops in the same shape; change both together.
// The f64 reference stages of `src/cpu/mod.rs` map onto these: `sample_path` =
// `spline_point`, `segment_currents` = `current_at`, `segment_times` = `segment_time`,
// `arrival_times` = the tile scan plus carry, `check_path` = `check_point`. Keep the structs
// in sync with `src/gpu/layout.rs`.

const WG: u32 = 256u;

const INFEASIBLE: u32 = 1u;     // current_too_strong
const OUT_OF_DOMAIN: u32 = 2u;
const COLLISION: u32 = 4u;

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
    _pad0: u32,
    speed2: f32,
    cell_size_m: f32,
    _pad1: f32,
    _pad2: f32,
    goal: vec2<f32>,
    domain_lo: vec2<f32>,
    domain_hi: vec2<f32>,
    background: vec2<f32>,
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
    _pad0: f32,
    _pad1: f32,
}

struct PathResult {
    travel_time_s: f32,
    flags: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> vortices: array<Vortex>;
@group(0) @binding(2) var<storage, read> obstacles: array<Obstacle>;
@group(0) @binding(3) var<storage, read> spline_first: array<u32>;
@group(0) @binding(4) var<storage, read> spline_weights: array<f32>;
// The m free control points of each path of this dispatch, relative to S, cells.
@group(0) @binding(5) var<storage, read> control_points: array<vec2<f32>>;
// One per path of this dispatch; its length is the dispatch's path count.
@group(0) @binding(6) var<storage, read_write> results: array<PathResult>;
// Only written when params.debug != 0: (x, y, tau, 0) per path point.
@group(0) @binding(7) var<storage, read_write> trace: array<vec4<f32>>;

var<workgroup> scan: array<f32, WG>;
var<workgroup> flags: atomic<u32>;
var<workgroup> carry: f32;

// Sets failure bits of this path. Most points set none, and skipping the atomic then keeps
// the invocations of a subgroup from queueing on one workgroup-memory word.
fn flag(bits: u32) {
    if (bits != 0u) {
        atomicOr(&flags, bits);
    }
}

// Point j of the control polygon [S, p_1..p_m, D], relative to S.
fn polygon_point(path: u32, j: u32) -> vec2<f32> {
    if (j == 0u) {
        return vec2<f32>(0.0, 0.0);
    }
    if (j == params.m + 1u) {
        return params.goal;
    }
    return control_points[path * params.m + j - 1u];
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
    var p = vec2<f32>(0.0, 0.0);
    for (var j = 0u; j < w; j++) {
        p += spline_weights[i * w + j] * polygon_point(path, first + j);
    }
    return p;
}

fn current_at(p: vec2<f32>) -> vec2<f32> {
    var c = params.background;
    for (var k = 0u; k < params.n_vortices; k++) {
        let v = vortices[k];
        let dx = p.x - v.cx;
        let dy = p.y - v.cy;
        let r2 = dx * dx + dy * dy;
        if (r2 >= R2_EPS) {
            var f = v.a / r2;
            let x = r2 * v.inv_z2;
            if (x < EXP_CUTOFF) {
                f *= 1.0 - exp(-x);
            }
            c += vec2<f32>(-f * dy, f * dx);
        }
    }
    return c;
}

// Stage 2: time of the segment a -> b (MODEL.md §4), or -1 when it is infeasible.
fn segment_time(a: vec2<f32>, b: vec2<f32>) -> f32 {
    let d = b - a;
    let len = length(d);
    if (len <= 0.0) {
        return 0.0;
    }
    let u = d / len;
    let c = current_at(0.5 * (a + b));
    let c_par = dot(c, u);
    let c_perp = c.x * u.y - c.y * u.x;
    let disc = params.speed2 - c_perp * c_perp;
    if (disc < 0.0) {
        return -1.0;
    }
    let g = c_par + sqrt(disc);
    if (g <= MIN_GROUND_SPEED) {
        return -1.0;
    }
    return len * params.cell_size_m / g;
}

// Stage 3: the failure flags of path point p reached at time tau.
fn check_point(p: vec2<f32>, tau: f32) -> u32 {
    if (any(p < params.domain_lo) || any(p > params.domain_hi)) {
        return OUT_OF_DOMAIN;
    }
    for (var k = 0u; k < params.n_obstacles; k++) {
        let o = obstacles[k];
        let c = vec2<f32>(o.cx + o.vx * tau, o.cy + o.vy * tau);
        let r = o.r0 + o.growth * tau;
        let q = p - c;
        if (dot(q, q) <= r * r) {
            return COLLISION;
        }
    }
    return 0u;
}

@compute @workgroup_size(WG)
fn evaluate(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let path = wid.x + wid.y * nwg.x;
    // Uniform over the workgroup, so the barriers below stay in uniform control flow.
    if (path >= arrayLength(&results)) {
        return;
    }
    if (lid == 0u) {
        atomicStore(&flags, 0u);
        carry = 0.0;
    }
    workgroupBarrier();

    let nseg = params.n_segments;
    for (var base = 0u; base < nseg; base += WG) {
        let seg = base + lid;
        var t = 0.0;
        var b = vec2<f32>(0.0, 0.0);
        if (seg < nseg) {
            let a = spline_point(path, seg);
            b = spline_point(path, seg + 1u);
            t = segment_time(a, b);
            if (t < 0.0) {
                flag(INFEASIBLE);
                t = 0.0;
            }
            if (seg == 0u) {
                flag(check_point(a, 0.0));
                if (params.debug != 0u) {
                    trace[path * params.n_points] = vec4<f32>(a, 0.0, 0.0);
                }
            }
        }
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
        let tau = carry + scan[lid];
        if (seg < nseg) {
            flag(check_point(b, tau));
            if (params.debug != 0u) {
                trace[path * params.n_points + seg + 1u] = vec4<f32>(b, tau, 0.0);
            }
        }
        workgroupBarrier();
        if (lid == WG - 1u) {
            carry = tau;
        }
        workgroupBarrier();
    }

    if (lid == 0u) {
        results[path] = PathResult(carry, atomicLoad(&flags));
    }
}
