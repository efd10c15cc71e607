// One Runge-Kutta stage of the level-set equation of MODEL.md §18, in f32: the twin of
// `src/planning/levelset/stencil.rs`, function for function (`weno`, `one_sided`,
// `hamiltonian`, `keep_out`, `stage`), and of `walls.rs` (`view` as `view_of`, `read` as
// `read_node`, `ghost`, `kappa` as `kappa_on`, `at_a_and_b`, `involute`). An invocation per lattice node; the host dispatches, for every
// step, the three stages, each with its own `Stage` record (a dynamic offset into one
// uniform buffer), so a whole chunk of steps is one submission.
//
// Bindings: 0 the stage (uniform, dynamic offset); 1 phi_n, 2 phi_s (read); 3 out (write);
// 4-5 the current at every node at every frame, cells/s, [frame][node]; 6 the signed
// distance to what is always forbidden; 7 obstacles, two vec4 each: (cx, cy, vx, vy) and
// (r0, growth, 0, 0), cells and cells/s.

struct Stage {
    a: f32,
    b: f32,
    dt: f32,
    // The later frame's weight at the stage's rate time (the host brackets it in f64).
    w: f32,
    fa: u32,
    fb: u32,
    nx: u32,
    ny: u32,
    hx: f32,
    hy: f32,
    speed: f32,
    band: f32,
    t_keep: f32,
    n_obstacles: u32,
    // Unused: pads the record to 16 words.
    pad: f32,
    nodes: u32,
}

@group(0) @binding(0) var<uniform> st: Stage;
@group(0) @binding(1) var<storage, read> phi_n: array<f32>;
@group(0) @binding(2) var<storage, read> phi_s: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(4) var<storage, read> cu: array<f32>;
@group(0) @binding(5) var<storage, read> cv: array<f32>;
@group(0) @binding(6) var<storage, read> forbidden: array<f32>;
@group(0) @binding(7) var<storage, read> obstacles: array<vec4<f32>>;

const GHOST: f32 = 3.0;

fn sq(x: f32) -> f32 {
    return x * x;
}

// WENO5 from five differences, upwind first, normalised by their largest magnitude.
fn weno(u1: f32, u2: f32, u3: f32, u4: f32, u5: f32) -> f32 {
    let scale = max(max(max(abs(u1), abs(u2)), max(abs(u3), abs(u4))), abs(u5));
    if (scale == 0.0) {
        return 0.0;
    }
    let inv = 1.0 / scale;
    let v1 = u1 * inv;
    let v2 = u2 * inv;
    let v3 = u3 * inv;
    let v4 = u4 * inv;
    let v5 = u5 * inv;
    let p1 = v1 / 3.0 - 7.0 * v2 / 6.0 + 11.0 * v3 / 6.0;
    let p2 = -v2 / 6.0 + 5.0 * v3 / 6.0 + v4 / 3.0;
    let p3 = v3 / 3.0 + 5.0 * v4 / 6.0 - v5 / 6.0;
    let s1 = 13.0 / 12.0 * sq(v1 - 2.0 * v2 + v3) + 0.25 * sq(v1 - 4.0 * v2 + 3.0 * v3);
    let s2 = 13.0 / 12.0 * sq(v2 - 2.0 * v3 + v4) + 0.25 * sq(v2 - v4);
    let s3 = 13.0 / 12.0 * sq(v3 - 2.0 * v4 + v5) + 0.25 * sq(3.0 * v3 - 4.0 * v4 + v5);
    let eps = 1e-6;
    let q1 = sq(s1 + eps);
    let q2 = sq(s2 + eps);
    let q3 = sq(s3 + eps);
    let a1 = 0.1 * q2 * q3;
    let a2 = 0.6 * q1 * q3;
    let a3 = 0.3 * q1 * q2;
    return scale * (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3);
}

// Backward (x) and forward (y) derivatives from the six differences about a node: WENO5
// near the front, first order elsewhere.
fn one_sided(d: array<f32, 6>, near: bool) -> vec2<f32> {
    if (!near) {
        return vec2<f32>(d[2], d[3]);
    }
    return vec2<f32>(weno(d[0], d[1], d[2], d[3], d[4]), weno(d[5], d[4], d[3], d[2], d[1]));
}

fn hamiltonian(speed: f32, c: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>) -> f32 {
    let gx = sq(max(dx.x, 0.0)) + sq(min(dx.y, 0.0));
    let gy = sq(max(dy.x, 0.0)) + sq(min(dy.y, 0.0));
    var ax = c.x * dx.y;
    if (c.x > 0.0) {
        ax = c.x * dx.x;
    }
    var ay = c.y * dy.y;
    if (c.y > 0.0) {
        ay = c.y * dy.x;
    }
    return speed * sqrt(gx + gy) + ax + ay;
}

fn at(i: i32, j: i32) -> f32 {
    let ic = u32(clamp(i, 0, i32(st.nx) - 1));
    let jc = u32(clamp(j, 0, i32(st.ny) - 1));
    return phi_s[jc * st.nx + ic];
}

// The walls of `walls.rs`: the obstacles that neither move nor grow. Beside one the stencil
// differentiates phi less the edge's involute profile, its nodes within `wall_depth` of the
// edge read as ghosts, and adds the profile's gradient back.
const NEAR_NODES: f32 = 1.5;
const DEPTH_NODES: f32 = 3.5;
const RESOLVED_NODES: f32 = 4.0;

fn is_wall(o: u32) -> bool {
    let m = obstacles[2u * o];
    let g = obstacles[2u * o + 1u];
    return m.z == 0.0 && m.w == 0.0 && g.y == 0.0;
}

fn wall_depth(r: f32) -> f32 {
    return min(DEPTH_NODES * max(st.hx, st.hy), 0.5 * r);
}

// phi_s bilinear at p (cells), clamped to the lattice: `Lattice::interpolate`.
fn interpolate(p: vec2<f32>) -> f32 {
    let sx = clamp(p.x / st.hx + GHOST, 0.0, f32(st.nx - 1u));
    let sy = clamp(p.y / st.hy + GHOST, 0.0, f32(st.ny - 1u));
    let ix = min(u32(floor(sx)), st.nx - 2u);
    let iy = min(u32(floor(sy)), st.ny - 2u);
    let fx = sx - f32(ix);
    let fy = sy - f32(iy);
    let k = iy * st.nx + ix;
    return (1.0 - fy) * ((1.0 - fx) * phi_s[k] + fx * phi_s[k + 1u])
        + fy * ((1.0 - fx) * phi_s[k + st.nx] + fx * phi_s[k + st.nx + 1u]);
}

// The involute's profile and slope n off a circle of radius r: `walls::involute`.
fn involute(r: f32, n: f32) -> vec2<f32> {
    let l = sqrt(n * (2.0 * r + n));
    return vec2<f32>(l - r * atan2(l, r), l / (r + n));
}

// phi_s at A and B on the normal nu of the wall (c, r): `walls::at_a_and_b`.
fn at_a_and_b(c: vec2<f32>, r: f32, nu: vec2<f32>) -> vec2<f32> {
    let h = max(st.hx, st.hy);
    return vec2<f32>(
        interpolate(c + (r + NEAR_NODES * h) * nu),
        interpolate(c + (r + (NEAR_NODES + 1.0) * h) * nu),
    );
}

// `walls::kappa`.
fn kappa_on(c: vec2<f32>, r: f32, nu: vec2<f32>) -> f32 {
    let h = max(st.hx, st.hy);
    if (r < RESOLVED_NODES * h) {
        return 0.0;
    }
    let f = at_a_and_b(c, r, nu);
    let g = involute(r, (NEAR_NODES + 1.0) * h).x - involute(r, NEAR_NODES * h).x;
    return max((f.y - f.x) / g, 0.0);
}

// `walls::ghost`.
fn ghost(c: vec2<f32>, r: f32, nu: vec2<f32>, e: f32, kappa: f32) -> f32 {
    let h = max(st.hx, st.hy);
    let a = NEAR_NODES * h;
    let f = at_a_and_b(c, r, nu);
    let linear = f.x + (a + e) * (f.x - f.y) / h;
    return max(linear, f.x - kappa * involute(r, a).x);
}

// `walls::View`: the nearest wall (c, r), the involute's weight, its part's gradient.
struct View {
    c: vec2<f32>,
    r: f32,
    kappa: f32,
    part: vec2<f32>,
    found: bool,
}

// `walls::view`.
fn view_of(reader: vec2<f32>) -> View {
    var v = View(vec2<f32>(0.0), 0.0, 0.0, vec2<f32>(0.0), false);
    let reach = 3.0 * max(st.hx, st.hy);
    var best = 0.0;
    for (var o = 0u; o < st.n_obstacles; o = o + 1u) {
        if (!is_wall(o)) {
            continue;
        }
        let c = obstacles[2u * o].xy;
        let r = obstacles[2u * o + 1u].x;
        let d = reader - c;
        let r2 = dot(d, d);
        if (r2 >= sq(r + reach)) {
            continue;
        }
        let n = sqrt(r2) - r;
        if (n < 0.0) {
            v.found = false;
            return v;
        }
        if (!v.found || n < best) {
            best = n;
            v.c = c;
            v.r = r;
            v.found = true;
        }
    }
    if (v.found) {
        let nu = (reader - v.c) / (best + v.r);
        v.kappa = kappa_on(v.c, v.r, nu);
        v.part = v.kappa * involute(v.r, best).y * nu;
    }
    return v;
}

// `walls::read` (a WGSL keyword): what a reader with view v reads at node (i, j).
fn read_node(i: i32, j: i32, v: View) -> f32 {
    let ic = u32(clamp(i, 0, i32(st.nx) - 1));
    let jc = u32(clamp(j, 0, i32(st.ny) - 1));
    let k = jc * st.nx + ic;
    let q = vec2<f32>((f32(ic) - GHOST) * st.hx, (f32(jc) - GHOST) * st.hy);
    let rho = length(q - v.c);
    let n = rho - v.r;
    if (n >= 0.0) {
        return phi_s[k] - v.kappa * involute(v.r, n).x;
    }
    if (forbidden[k] > 0.0 || -n > wall_depth(v.r) || rho == 0.0) {
        return phi_s[k];
    }
    return ghost(v.c, v.r, (q - v.c) / rho, -n, v.kappa);
}

fn forbidden_near(k: u32, p: vec2<f32>) -> f32 {
    var s = forbidden[k];
    for (var o = 0u; o < st.n_obstacles; o = o + 1u) {
        let m = obstacles[2u * o];
        let g = obstacles[2u * o + 1u];
        let c = m.xy + m.zw * st.t_keep;
        let r = g.x + g.y * st.t_keep;
        let d = p - c;
        let r2 = dot(d, d);
        if (r2 < sq(r + st.band)) {
            s = max(s, r - sqrt(r2));
        }
    }
    return s;
}

// Raised to the forbidden regions' signed distance inside them, left as it is outside.
fn keep_out(next: f32, forbidden: f32) -> f32 {
    if (forbidden > 0.0) {
        return max(next, forbidden);
    }
    return next;
}

@compute @workgroup_size(16, 16)
fn stage(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= st.nx || id.y >= st.ny) {
        return;
    }
    let i = i32(id.x);
    let j = i32(id.y);
    let k = id.y * st.nx + id.x;
    let near = abs(phi_s[k]) < st.band;
    var ddx: array<f32, 6>;
    var ddy: array<f32, 6>;
    let ix = 1.0 / st.hx;
    let iy = 1.0 / st.hy;
    let p = vec2<f32>((f32(id.x) - GHOST) * st.hx, (f32(id.y) - GHOST) * st.hy);
    let v = view_of(p);
    var dx: vec2<f32>;
    var dy: vec2<f32>;
    if (v.found) {
        for (var a = 0; a < 6; a = a + 1) {
            ddx[a] = (read_node(i + a - 2, j, v) - read_node(i + a - 3, j, v)) * ix;
            ddy[a] = (read_node(i, j + a - 2, v) - read_node(i, j + a - 3, v)) * iy;
        }
        dx = one_sided(ddx, near) + vec2<f32>(v.part.x);
        dy = one_sided(ddy, near) + vec2<f32>(v.part.y);
    } else {
        for (var a = 0; a < 6; a = a + 1) {
            ddx[a] = (at(i + a - 2, j) - at(i + a - 3, j)) * ix;
            ddy[a] = (at(i, j + a - 2) - at(i, j + a - 3)) * iy;
        }
        dx = one_sided(ddx, near);
        dy = one_sided(ddy, near);
    }
    let c = vec2<f32>(
        (1.0 - st.w) * cu[st.fa * st.nodes + k] + st.w * cu[st.fb * st.nodes + k],
        (1.0 - st.w) * cv[st.fa * st.nodes + k] + st.w * cv[st.fb * st.nodes + k],
    );
    let h = hamiltonian(st.speed, c, dx, dy);
    let next = st.a * phi_n[k] + st.b * (phi_s[k] - st.dt * h);
    out[k] = keep_out(next, forbidden_near(k, p));
}
