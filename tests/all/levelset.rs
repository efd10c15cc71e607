//! The exact reference (MODEL.md §18) against closed forms: still water, a uniform steady
//! current along and across the route, a spatially uniform tidal current from a NetCDF
//! file, an obstacle the route must go round (tangent, arc, tangent), convergence as the
//! resolution doubles, a moving obstacle timed to block the straight route.

use asdplan::Scenario;
use asdplan::planning::levelset::{self, LevelSetError, LevelSetSettings, uniform_arrival};

use crate::grids::data;
use crate::testkit::{obstacle, open_scenario};

fn at(resolution: f64) -> LevelSetSettings {
    LevelSetSettings {
        resolution_cells: Some(resolution),
        estimate_error: false,
        ..LevelSetSettings::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b) / b
}

/// A route across the middle of the paper's domain, in a uniform current `c` (m/s).
fn across(s: [f64; 2], d: [f64; 2], c: [f64; 2]) -> (Scenario, f64) {
    let mut sc = open_scenario(12);
    sc.start = s;
    sc.goal = d;
    sc.current.background_mps = c;
    let want = uniform_arrival(s, d, 0.005, [c[0] / 1000.0, c[1] / 1000.0], 1e9).unwrap();
    (sc, want)
}

#[test]
fn still_water_takes_the_distance_over_the_speed() {
    let (s, want) = across([20.0, 20.0], [80.0, 80.0], [0.0, 0.0]);
    assert!((want - 60.0 * 2f64.sqrt() * 200.0).abs() < 1e-9);
    let f = levelset::solve_at(&s, &at(1.0), 1.0).unwrap();
    assert!(rel(f.time_s, want).abs() < 1e-4, "{} vs {want}", f.time_s);
    // The tracked path runs from S at 0 to D at T*, in time order, close to the line.
    let (first, last) = (f.path[0], f.path[f.path.len() - 1]);
    assert_eq!(first, [20.0, 20.0, 0.0]);
    assert_eq!(last, [80.0, 80.0, f.time_s]);
    assert!(f.path.windows(2).all(|w| w[1][2] > w[0][2]));
    for p in &f.path {
        assert!((p[0] - p[1]).abs() < 0.05, "{p:?} off the diagonal");
    }
    // The paper's corner start, the domain's edges one cell away: 0.1 %.
    let mut s = open_scenario(12);
    s.start = [1.0, 1.0];
    let f = levelset::solve_at(&s, &at(1.0), 1.0).unwrap();
    let want = 59f64.hypot(79.0) * 200.0;
    assert!(rel(f.time_s, want).abs() < 1e-3, "{} vs {want}", f.time_s);
}

#[test]
fn a_uniform_current_along_and_across_meets_the_closed_form() {
    for c in [[-2.0, 0.0], [2.0, 0.0], [0.0, 2.0], [1.5, -1.0]] {
        let (s, want) = across([20.0, 50.0], [80.0, 50.0], c);
        let f = levelset::solve_at(&s, &at(1.0), 1.0).unwrap();
        assert!(
            rel(f.time_s, want).abs() < 1e-4,
            "c = {c:?}: {} vs {want}",
            f.time_s
        );
    }
    // Across at 2 m/s: 60 km at sqrt(25 - 4) m/s.
    let (_, want) = across([20.0, 50.0], [80.0, 50.0], [0.0, 2.0]);
    assert!((want - 60_000.0 / 21f64.sqrt()).abs() < 1e-6);
}

/// `T*` for a spatially uniform current: the least `T` with `|D - S - int_0^T c| = V T`
/// (MODEL.md §18), `c(t)` in m/s, integrated by 1-s trapezoids (exact where `c` is linear
/// between whole seconds), the root bisected.
fn uniform_in_time(c: impl Fn(f64) -> [f64; 2], r: [f64; 2], v: f64) -> f64 {
    let (mut t, mut i) = (0.0, [0.0, 0.0]);
    let gap = |t: f64, i: [f64; 2]| (r[0] - i[0]).hypot(r[1] - i[1]) - v * t;
    loop {
        let (a, b) = (c(t), c(t + 1.0));
        let next = [i[0] + 0.5 * (a[0] + b[0]), i[1] + 0.5 * (a[1] + b[1])];
        if gap(t + 1.0, next) <= 0.0 {
            // Within the second c is linear: bisect on the exact quadratic integral.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                let cm = [a[0] + (b[0] - a[0]) * m, a[1] + (b[1] - a[1]) * m];
                let im = [
                    i[0] + 0.5 * (a[0] + cm[0]) * m,
                    i[1] + 0.5 * (a[1] + cm[1]) * m,
                ];
                if gap(t + m, im) <= 0.0 {
                    hi = m
                } else {
                    lo = m
                }
            }
            return t + 0.5 * (lo + hi);
        }
        (t, i) = (t + 1.0, next);
    }
}

#[test]
fn a_tide_uniform_in_space_from_netcdf_meets_the_closed_form() {
    let s = Scenario::load(&data("tide-uniform.toml")).unwrap();
    // The file's frames, hourly from 00:00; the mission starts at 02:00.
    let w = 2.0 * std::f64::consts::PI / (12.42 * 3600.0);
    let frame = |k: f64| [1.5 * (w * k * 3600.0).cos(), (w * k * 3600.0).sin() - 0.5];
    let c = |t: f64| {
        let h = (t + 7200.0) / 3600.0;
        let (k, f) = (h.floor(), h - h.floor());
        let (a, b) = (frame(k), frame(k + 1.0));
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    };
    let want = uniform_in_time(c, [59_000.0, 79_000.0], 5.0);
    let f = levelset::solve_at(&s, &at(1.0), 1.0).unwrap();
    assert!(rel(f.time_s, want).abs() < 1e-3, "{} vs {want}", f.time_s);
    // Not the steady answer of any one frame: the tide matters.
    let steady = uniform_arrival(s.start, s.goal, 0.005, [0.0015, -0.0005], 1e9).unwrap();
    assert!((steady - want).abs() > 100.0);
}

/// An obstacle of radius 10 cells centred between S and D, 40 cells from each: the shortest
/// way is a tangent, the arc between the tangent points, and a tangent.
fn round_the_disc() -> (Scenario, f64) {
    let mut s = open_scenario(12);
    s.start = [10.0, 50.0];
    s.goal = [90.0, 50.0];
    s.obstacles = vec![obstacle([50.0, 50.0], 5.0, 0.0, [0.0, 0.0])];
    let (d, r): (f64, f64) = (40.0, 10.0);
    let len = 2.0 * (d * d - r * r).sqrt() + r * (std::f64::consts::PI - 2.0 * (r / d).acos());
    (s, len * 200.0)
}

/// The disc of [`round_the_disc`] with D moved 6 cells north, off the line behind the disc
/// where the fronts that went round either side meet: one way round, the tangent from S,
/// the arc, the tangent to D.
fn round_one_side() -> (Scenario, f64) {
    let (mut s, _) = round_the_disc();
    s.goal = [90.0, 56.0];
    let (c, r) = ([50.0, 50.0], 10.0);
    let (cs, cd) = (
        [s.start[0] - c[0], s.start[1] - c[1]],
        [s.goal[0] - c[0], s.goal[1] - c[1]],
    );
    let (ls, ld) = (cs[0].hypot(cs[1]), cd[0].hypot(cd[1]));
    let between = ((cs[0] * cd[0] + cs[1] * cd[1]) / (ls * ld)).acos();
    let arc = between - (r / ls).acos() - (r / ld).acos();
    assert!(arc > 0.0, "the straight line misses the disc");
    let len = (ls * ls - r * r).sqrt() + (ld * ld - r * r).sqrt() + r * arc;
    (s, len * 200.0)
}

#[test]
fn an_obstacle_is_gone_round_within_its_estimate_and_half_a_permille() {
    // Beside a disc's edge the stencil differentiates `phi` less the edge's involute
    // profile (`walls.rs`). Measured: round the disc -0.160, -0.027, +0.011 % at 2, 1,
    // 0.5 cells; one way round -0.126, -0.005, +0.024 % (+0.021 % at 0.25); with the
    // disc's held values read, as before: +0.29, +0.23, +0.11 and +0.17, +0.15, +0.08 %.
    // The coarsest lattice (5 nodes across the radius) is early, so `T*` there is no
    // lower bound; at 1 and 0.5 cells it is within 0.04 % either way.
    for (name, (s, want), last) in [
        ("round the disc", round_the_disc(), 4e-4),
        ("one way round", round_one_side(), 5e-4),
    ] {
        let errors: Vec<f64> = [1.0, 0.5]
            .iter()
            .map(|&r| rel(levelset::solve_at(&s, &at(r), r).unwrap().time_s, want))
            .collect();
        assert!(errors.iter().all(|e| e.abs() < last), "{name}: {errors:?}");
        // The default study's estimate covers the true error.
        let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
        let est = x.error_estimate_s.unwrap();
        assert!(
            (x.fine.time_s - want).abs() <= est,
            "{name}: {} vs {want} +- {est}",
            x.fine.time_s
        );
        // The path tracked back and refined is feasible and within 0.03 % of the least time
        // (the refined polyline's own distance from the tangent-arc-tangent; on the line
        // behind the disc the track-back takes one of the two fronts that meet there).
        let c = x.confirmed.as_ref().expect("a confirmed path");
        let u = c.refined.cost_s();
        assert!(
            u >= want * (1.0 - 1e-9) && rel(u, want) < 3e-4,
            "{name}: {u} vs {want}"
        );
        // T* is proved late by the refined path, and the estimate covers what it proves.
        assert!(x.error_estimate_s.unwrap() >= x.fine.time_s - u, "{name}");
    }
}

/// A small disc (radius 4 cells, 8 nodes at 0.5 cells) gone round over 53 degrees of its
/// edge to a goal one cell off it, in still water: the paper-fixed geometry without its
/// vortices. The front behind the disc is the edge's involute, whose curvature is singular
/// at the edge; the stencil takes its profile out (`walls::involute`).
#[test]
fn a_small_disc_wrapped_to_a_goal_beside_it_is_within_its_estimate() {
    let mut s = open_scenario(12);
    s.start = [64.0, 30.0];
    s.goal = [60.0, 80.0];
    s.obstacles = vec![obstacle([60.0, 75.0], 2.0, 0.0, [0.0, 0.0])];
    let r = 4.0f64;
    let (cs, cd) = ([4.0f64, -45.0f64], [0.0f64, 5.0f64]);
    let (ls, ld) = (cs[0].hypot(cs[1]), cd[0].hypot(cd[1]));
    let between = ((cs[0] * cd[0] + cs[1] * cd[1]) / (ls * ld)).acos();
    let arc = between - (r / ls).acos() - (r / ld).acos();
    assert!(arc > 0.9, "{arc}");
    let want = ((ls * ls - r * r).sqrt() + (ld * ld - r * r).sqrt() + r * arc) * 200.0;
    // Measured: +3.01, +0.121, +0.073 % at 2, 1, 0.5 cells and +0.049 % at 0.25 (+0.88 %
    // at 0.5 with the disc's held values read; at 2 cells the radius spans two spacings
    // and the involute is not taken out, `walls::RESOLVED_NODES`).
    let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let e = rel(x.fine.time_s, want);
    assert!(e > 0.0 && e < 1.5e-3, "{e}");
    assert!((x.fine.time_s - want).abs() <= x.error_estimate_s.unwrap());
}

/// #37's case: the paper's 50-vortex field, D a cell off the last obstacle, whose edge the
/// optimal path slides along against a vortex flowing off it. `T*` within 0.05 % of the
/// path tracked back, refined and timed by the evaluator (a feasible path: an upper bound),
/// and the estimate covering the gap.
#[test]
fn on_paper_fixed_t_star_is_within_half_a_permille_of_a_confirmed_path() {
    let s = crate::testkit::bundled("paper-fixed");
    let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let u = x
        .confirmed
        .as_ref()
        .expect("a confirmed path")
        .refined
        .cost_s();
    let gap = rel(x.fine.time_s, u);
    // Measured: T* 20,150.7 s, the refined path 20,143.7 s (+0.035 %; 20,148.3 s at 0.25
    // cells, +0.023 %); +0.50 % before.
    assert!(gap.abs() < 5e-4, "T* {} vs {u}", x.fine.time_s);
    assert!((x.fine.time_s - u).abs() <= x.error_estimate_s.unwrap());
}

#[test]
fn a_moving_obstacle_timed_to_meet_the_vehicle_costs_a_detour_and_one_that_is_late_does_not() {
    // Straight east 60 km at 5 m/s: 12,000 s, the route's midpoint (50, 50) at 6000 s.
    let straight = 12_000.0;
    let run = |velocity_y_mps: f64| {
        let mut s = open_scenario(12);
        s.start = [20.0, 50.0];
        s.goal = [80.0, 50.0];
        // A disc of radius 6 cells moving north, its centre on the route at 6000 s (timed)
        // or at 12,000 s (after the vehicle has passed: no cost).
        let y0 = 50.0 - velocity_y_mps * 6.0;
        s.obstacles = vec![obstacle([50.0, y0], 3.0, 0.0, [0.0, velocity_y_mps])];
        (levelset::solve_at(&s, &at(1.0), 1.0).unwrap(), s)
    };
    let (timed, s) = run(2.0);
    assert!(timed.time_s > straight * 1.005, "{}", timed.time_s);
    // The tracked path keeps out of the disc at every time it passes.
    let disc = s.obstacles[0].in_cells(1000.0);
    for p in &timed.path {
        let (c, r) = disc.at(p[2]);
        assert!(
            (p[0] - c[0]).hypot(p[1] - c[1]) > r - 0.3,
            "{p:?} inside the disc"
        );
    }
    let mut late = open_scenario(12);
    late.start = [20.0, 50.0];
    late.goal = [80.0, 50.0];
    late.obstacles = vec![obstacle([50.0, 20.0], 3.0, 0.0, [0.0, 1.0])];
    let f = levelset::solve_at(&late, &at(1.0), 1.0).unwrap();
    assert!(rel(f.time_s, straight).abs() < 1e-4, "{}", f.time_s);
}

#[test]
fn a_goal_no_front_reaches_is_unreachable_not_a_panic() {
    // A 6 m/s current straight out of the domain, faster than the vehicle: the reachable
    // set is pushed over the edge and vanishes.
    let mut s = open_scenario(12);
    s.current.background_mps = [-6.0, 0.0];
    let e = levelset::solve_at(&s, &at(2.0), 2.0).unwrap_err();
    assert!(e.is_unreachable(), "{e}");
    // A time limit shorter than the way: Unreached at the limit.
    let (s, _) = across([20.0, 50.0], [80.0, 50.0], [0.0, 0.0]);
    let settings = LevelSetSettings {
        max_time_s: Some(5000.0),
        ..at(2.0)
    };
    match levelset::solve_at(&s, &settings, 2.0) {
        Err(LevelSetError::Unreached {
            limit_s,
            stalled_at_s,
        }) => {
            assert_eq!((limit_s, stalled_at_s), (5000.0, None))
        }
        other => panic!("{other:?}"),
    }
    // A goal inside an obstacle's disc: the reachable set fills the rest of the domain and
    // stops growing long before the limit, and the message says the goal is cut off.
    let mut walled = open_scenario(12);
    walled.obstacles = vec![obstacle([60.0, 80.0], 4.0, 0.0, [0.0, 0.0])];
    let e = levelset::solve_at(&walled, &at(2.0), 2.0).unwrap_err();
    match &e {
        LevelSetError::Unreached {
            limit_s,
            stalled_at_s: Some(t),
        } => assert!(*t < 0.5 * limit_s, "{t} of {limit_s}"),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("the goal is cut off"), "{e}");
    // Bad settings name the setting.
    let bad = LevelSetSettings {
        resolution_cells: Some(-1.0),
        ..at(1.0)
    };
    let e = levelset::solve(&s, &bad).unwrap_err().to_string();
    assert!(e.starts_with("resolution"), "{e}");
}

#[test]
fn on_a_steady_vortex_field_it_meets_the_graph_baseline_within_their_errors() {
    let s = crate::testkit::bundled("paper-moving");
    let exact = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let b = asdplan::planning::graph::baseline(&s, &Default::default()).unwrap();
    let refined = b.refined_time_s();
    let est = exact.error_estimate_s.unwrap();
    // The refined path is a feasible path: T* is no later, up to its error; and the
    // baseline is near-optimal there (0.02 % by the paper's tables), so not far above.
    assert!(
        exact.fine.time_s <= refined + est,
        "{} vs {refined} (+- {est})",
        exact.fine.time_s
    );
    assert!(rel(refined, exact.fine.time_s) < 2e-3 + est / refined);
}

/// `T*` with the convergence study's estimate at `resolution` (and twice and four times it).
fn studied(s: &Scenario, resolution: f64) -> levelset::Exact {
    let set = LevelSetSettings {
        resolution_cells: Some(resolution),
        ..LevelSetSettings::default()
    };
    levelset::solve(s, &set).unwrap()
}

#[test]
fn the_convergence_studys_estimate_covers_the_error_on_every_closed_form() {
    // MODEL.md §18 (amended): the estimate must bound the true error, not only the change
    // between two resolutions. Still water, uniform currents along, against and across,
    // a tide uniform in space, and the disc gone round (where the scheme is first order).
    let mut cases: Vec<(String, Scenario, f64)> = Vec::new();
    for c in [[0.0, 0.0], [-2.0, 0.0], [2.0, 0.0], [0.0, 2.0], [1.5, -1.0]] {
        let (s, want) = across([20.0, 50.0], [80.0, 50.0], c);
        cases.push((format!("uniform {c:?}"), s, want));
    }
    let (s, want) = round_the_disc();
    cases.push(("round the disc".into(), s, want));
    for (name, s, want) in &cases {
        for r in [1.0, 0.5] {
            let x = studied(s, r);
            let (t, e) = (x.fine.time_s, x.error_estimate_s.unwrap());
            assert!(x.coarsest_time_s.is_some(), "{name}: three resolutions");
            assert!(
                (t - want).abs() <= e,
                "{name} at {r}: T* {t} vs {want}: error {} above the estimate {e} ({:?})",
                (t - want).abs(),
                x.convergence
            );
        }
    }
}

#[test]
fn the_study_observes_the_order_and_extrapolates_as_richardson_says() {
    use levelset::{Convergence, SAFETY_MONOTONE, SAFETY_UNCERTAIN};
    // T(h) = 100 + 8 h^2 at h = 1, 2, 4: 108, 132, 228; order 2, extrapolated 100; the
    // estimate at order 1 (ESTIMATE_ORDER) is 1.25 * 24.
    let c = Convergence::of([108.0, 132.0, 228.0]);
    assert!((c.observed_order.unwrap() - 2.0).abs() < 1e-12);
    assert!((c.extrapolated_s.unwrap() - 100.0).abs() < 1e-9);
    assert!((c.error_estimate_s - SAFETY_MONOTONE * 24.0).abs() < 1e-9);
    // Below order 1 the observed order is the estimate's: 100 + 8 sqrt(h).
    let r = 2f64.sqrt();
    let c = Convergence::of([108.0, 100.0 + 8.0 * r, 116.0]);
    assert!((c.observed_order.unwrap() - 0.5).abs() < 1e-12);
    assert!((c.error_estimate_s - SAFETY_MONOTONE * 8.0).abs() < 1e-9);
    // First order from below: 100 - 3 h.
    let c = Convergence::of([97.0, 94.0, 88.0]);
    assert!((c.observed_order.unwrap() - 1.0).abs() < 1e-12);
    assert!((c.extrapolated_s.unwrap() - 100.0).abs() < 1e-9);
    // Oscillating, or growing finer: no order, three times the larger difference.
    let c = Convergence::of([100.0, 101.0, 99.0]);
    assert_eq!((c.observed_order, c.extrapolated_s), (None, None));
    assert!((c.error_estimate_s - SAFETY_UNCERTAIN * 2.0).abs() < 1e-12);
    let c = Convergence::of([100.0, 104.0, 106.0]);
    assert_eq!(c.observed_order, None);
    assert!((c.error_estimate_s - SAFETY_UNCERTAIN * 4.0).abs() < 1e-12);
    // Exactly converged: no error.
    assert_eq!(Convergence::of([5.0, 5.0, 5.0]).error_estimate_s, 0.0);
}

/// A fixture of `tests/data/closed-forms` (scripts/make_grids.py): grids whose least time
/// is known in closed form, kept apart from the reader layouts of `tests/data/grids`.
fn closed_form(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/closed-forms")
        .join(name)
}

/// Zermelo's least time in the shear `u = s (y - y0)`, `v = 0` from S to D (metres) at
/// speed `v`: the heading obeys `d theta/dt = -s cos^2 theta`; the initial heading is
/// bisected until the extremal, integrated by RK4 at 1 s, crosses `x = D_x` at `D_y`.
/// Returns the time and the extremal's northmost `y`.
fn zermelo(s: f64, y0: f64, v: f64, from: [f64; 2], to: [f64; 2]) -> (f64, f64) {
    let rhs = |q: [f64; 3]| {
        let [_, y, th] = q;
        [
            v * th.cos() + s * (y - y0),
            v * th.sin(),
            -s * th.cos().powi(2),
        ]
    };
    // The extremal from heading `th0` to where it crosses x = to[0]: (y there, t, max y).
    let shoot = |th0: f64| {
        let (mut q, mut t, mut top) = ([from[0], from[1], th0], 0.0, from[1]);
        let h = 1.0;
        // An extremal turned south into the opposing current never gets there: below D.
        for _ in 0..200_000 {
            let k1 = rhs(q);
            let at = |k: [f64; 3], f: f64| std::array::from_fn(|i| q[i] + f * h * k[i]);
            let k2 = rhs(at(k1, 0.5));
            let k3 = rhs(at(k2, 0.5));
            let k4 = rhs(at(k3, 1.0));
            let next: [f64; 3] = std::array::from_fn(|i| {
                q[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            if next[0] >= to[0] {
                let w = (to[0] - q[0]) / (next[0] - q[0]);
                return (q[1] + w * (next[1] - q[1]), t + w * h, top);
            }
            (q, t) = (next, t + h);
            top = top.max(q[1]);
        }
        (f64::NEG_INFINITY, f64::INFINITY, top)
    };
    let (mut lo, mut hi) = (0.0, 1.4);
    assert!(shoot(lo).0 < to[1] && shoot(hi).0 > to[1], "no bracket");
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if shoot(m).0 < to[1] { lo = m } else { hi = m }
    }
    let (_, t, top) = shoot(0.5 * (lo + hi));
    (t, top)
}

#[test]
fn zermelos_linear_shear_is_met_within_the_estimate() {
    // closed-forms/shear.nc (scripts/make_grids.py's write_shear): u = 2e-5 (y - 50 km), exact under
    // bilinear interpolation; V = 2 m/s from (10, 50) km to (90, 50) km. The extremal goes
    // north into the following current and back. Measured: T* 39,043.65 s against
    // Zermelo's 39,030.52 (+0.034 %), the estimate 43.8 s, the extrapolation 39,029.0.
    let s = Scenario::load(&closed_form("shear.toml")).unwrap();
    let (want, top) = zermelo(
        2e-5,
        50_000.0,
        2.0,
        [10_000.0, 50_000.0],
        [90_000.0, 50_000.0],
    );
    assert!(
        top < 100_000.0 && top > 55_000.0,
        "not the northern extremal: {top}"
    );
    // Faster than the straight line in still water (40,000 s): it rides the shear.
    assert!(want < 40_000.0, "{want}");
    let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let (t, e) = (x.fine.time_s, x.error_estimate_s.unwrap());
    assert!(rel(t, want).abs() < 5e-4, "T* {t} vs Zermelo {want}");
    assert!(
        (t - want).abs() <= e,
        "error {} above the estimate {e}",
        (t - want).abs()
    );
}

#[test]
fn on_a_time_varying_field_with_an_island_the_estimate_covers_a_finer_lattices_answer() {
    // The double gyre (time-varying, an island): at 1 cell (its default) the three coarse
    // lattices observe order 2.85 and the order-2.85 estimate said 5.0 s where the value at
    // 0.25 and 0.125 cells (75,596.3 s both) lies 9.8 s away; the estimate at order 1
    // covers that, and T at 0.5 cells (75,593.8 s) from 2 and from 1 cell.
    let s = crate::testkit::bundled("double-gyre");
    let finer = levelset::solve_at(&s, &at(0.5), 0.5).unwrap().time_s;
    for r in [2.0, 1.0] {
        let x = studied(&s, r);
        let (t, e) = (x.fine.time_s, x.error_estimate_s.unwrap());
        assert!(
            (t - finer).abs() <= e,
            "at {r}: T {t} vs {finer} at 0.5 cells, the estimate {e} ({:?})",
            x.convergence
        );
    }
}

#[test]
fn bryson_and_hos_vortex_wind_is_met_at_its_global_extremal() {
    // closed-forms/vortex-wind.nc (scripts/make_grids.py's write_vortex_wind): w = (y h, -x h), h =
    // exp(-x^2 - y^2 + 1/4) in km and 1000-s units, V = 1 m/s from (-2, 0) to (0.5, -1.6)
    // km. Bryson and Ho: least time 3.5197397 (3,519.7397 s); 3.6820085, often published,
    // is a second, local extremal. Measured: T* 3,519.1 s (-0.018 %), the estimate 5.9 s;
    // the default plan 3,519.9 s (+0.005 %).
    let want = 3519.7397;
    let s = Scenario::load(&closed_form("vortex-wind.toml")).unwrap();
    let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let (t, e) = (x.fine.time_s, x.error_estimate_s.unwrap());
    assert!(rel(t, want).abs() < 5e-4, "T* {t} vs {want}");
    assert!(
        (t - want).abs() <= e,
        "error {} above the estimate {e}",
        (t - want).abs()
    );
    // The default plan finds the global extremal, not the local one 4.6 % above it.
    let o = crate::asdplan(&[
        "plan",
        closed_form("vortex-wind.toml").to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let best = v["best_cost_s"].as_f64().unwrap();
    assert!(
        rel(best, want).abs() < 5e-4,
        "the default plan {best} vs {want}"
    );
}

/// The least time across the steady meandering jet of `tests/data/closed-forms/jet.nc`
/// (scripts/make_grids.py's `write_jet`) from S to D (metres) at 2.5 m/s, on the field as the
/// file gives it: the formula at its 500-m nodes, rounded to f32, bilinear between them
/// (written out here, not the reader's). The extremal of Zermelo's heading equation
/// `theta' = sin^2 v_x + sin cos (u_x - v_y) - cos^2 u_y`, RK4 at 5 s, is bisected on the
/// side of D it passes until it passes within a metre.
fn jet_extremal(from: [f64; 2], to: [f64; 2], v: f64) -> f64 {
    let (u0, l, a, k, axis) = (
        1.3,
        9000.0,
        14_000.0,
        std::f64::consts::TAU / 90_000.0,
        50_000.0,
    );
    let h = 500.0;
    let node = |i: usize, j: usize| {
        let (x, y) = (i as f64 * h, j as f64 * h);
        let s = 1.0 / ((y - axis - a * (k * x).sin()) / l).cosh().powi(2);
        [
            (u0 * s) as f32 as f64,
            (u0 * s * a * k * (k * x).cos()) as f32 as f64,
        ]
    };
    // Value and gradient of both components at (x, y).
    let field = |x: f64, y: f64| {
        let (i, j) = (
            ((x / h).floor() as usize).min(319),
            ((y / h).floor() as usize).min(199),
        );
        let (fx, fy) = (x / h - i as f64, y / h - j as f64);
        let (p, q, r, t) = (
            node(i, j),
            node(i + 1, j),
            node(i, j + 1),
            node(i + 1, j + 1),
        );
        std::array::from_fn::<[f64; 3], 2, _>(|c| {
            let (p, q, r, t) = (p[c], q[c], r[c], t[c]);
            [
                (1.0 - fy) * ((1.0 - fx) * p + fx * q) + fy * ((1.0 - fx) * r + fx * t),
                ((1.0 - fy) * (q - p) + fy * (t - r)) / h,
                ((1.0 - fx) * (r - p) + fx * (t - q)) / h,
            ]
        })
    };
    let rhs = |q: [f64; 3]| {
        let [[u, ux, uy], [w, wx, wy]] = field(q[0], q[1]);
        let (c, s) = (q[2].cos(), q[2].sin());
        [
            v * c + u,
            v * s + w,
            s * s * wx + s * c * (ux - wy) - c * c * uy,
        ]
    };
    // The closest pass to D from heading `th0`: (signed distance, left of the track > 0; time).
    let shoot = |th0: f64| {
        let (mut q, mut t, dt) = ([from[0], from[1], th0], 0.0, 5.0);
        let mut best = (f64::INFINITY, 0.0);
        while t < 70_000.0 {
            let k1 = rhs(q);
            let at = |k: [f64; 3], f: f64| std::array::from_fn(|i| q[i] + f * dt * k[i]);
            let (k2, k3) = (rhs(at(k1, 0.5)), rhs(at(rhs(at(k1, 0.5)), 0.5)));
            let k4 = rhs(at(k3, 1.0));
            let next: [f64; 3] = std::array::from_fn(|i| {
                q[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            let (ax, ay, dx, dy) = (q[0] - to[0], q[1] - to[1], next[0] - q[0], next[1] - q[1]);
            let w = (-(ax * dx + ay * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let m = (ax + w * dx).hypot(ay + w * dy);
            if m < best.0.abs() {
                best = ((dx * -ay - dy * -ax).signum() * m, t + w * dt);
            }
            if m > best.0.abs() + 30_000.0 {
                break;
            }
            (q, t) = (next, t + dt);
        }
        best
    };
    // The extremal that enters the jet and rides it east; 0.365 and 0.375 rad pass D on
    // either side. Along the jet the heading equation amplifies a change of the initial
    // heading some 1e12 times, and RK4 across the bilinear cells' edges (where the
    // gradients jump) is not continuous at that scale: the bisection ends on two headings
    // an ulp apart that pass D some 60 m either side. Where the current vanishes at D the
    // heading is the track, so a miss across it changes the time only at second order:
    // both headings' times must agree, and their mean is the least time.
    let (mut lo, mut hi) = (0.365, 0.375);
    let side = shoot(lo).0.signum();
    assert!(side != shoot(hi).0.signum(), "no bracket");
    while hi - lo > 4.0 * f64::EPSILON * hi {
        let m = 0.5 * (lo + hi);
        if shoot(m).0.signum() == side {
            lo = m
        } else {
            hi = m
        }
    }
    let ((a, ta), (b, tb)) = (shoot(lo), shoot(hi));
    assert!(a.abs() < 200.0 && b.abs() < 200.0, "misses {a} {b} m");
    assert!((ta - tb).abs() < 0.1, "{ta} vs {tb}");
    0.5 * (ta + tb)
}

#[test]
fn a_steady_meandering_jet_is_met_where_the_current_strains_the_front() {
    // Measured: the extremal 48,929.72 s; T* 48,929.7 s, the path tracked back and refined
    // 48,930.0 s. The pass that lowered the front's inside to slope-0.8 cones (removed)
    // gave 48,856.3 s at 0.8 cells and 48,876.5 at 0.4 (-0.14 %, -0.10 %: order 0.6,
    // towards a wrong value), below every feasible path.
    let want = jet_extremal([12_000.0, 28_000.0], [150_000.0, 84_000.0], 2.5);
    assert!((48_900.0..48_960.0).contains(&want), "{want}");
    let s = Scenario::load(&closed_form("jet.toml")).unwrap();
    let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let (t, e) = (x.fine.time_s, x.error_estimate_s.unwrap());
    assert!(rel(t, want).abs() < 5e-5, "T* {t} vs the extremal {want}");
    assert!(
        (t - want).abs() <= e,
        "error {} above the estimate {e}",
        (t - want).abs()
    );
    let u = x.confirmed.as_ref().unwrap().refined.cost_s();
    assert!(
        u >= want - 0.5 && rel(u, t) < 2e-4,
        "the refined path {u} vs T* {t}"
    );
}

#[test]
fn on_a_drifting_eddy_forecast_with_land_the_default_plan_meets_the_level_sets_confirmed_path() {
    // tests/data/forecasts/eddies.nc (scripts/make_grids.py's write_eddies): 36 hourly
    // frames, int16 packed, eddies drifting across a meandering jet, a coast and an island,
    // peaks 2.56 m/s against 2.5. Measured: T* 49,441.6 s (+- 71.1), the path tracked back
    // and refined 49,430.3 s, the default plan 49,432.5 s (+0.005 % over it; seeded from
    // that path, --reference auto), 5.1 s in all.
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/forecasts/eddies.toml");
    let s = Scenario::load(&file).unwrap();
    let x = levelset::solve(&s, &LevelSetSettings::default()).unwrap();
    let (t, e) = (x.fine.time_s, x.error_estimate_s.unwrap());
    let u = x
        .confirmed
        .as_ref()
        .expect("a confirmed path")
        .refined
        .cost_s();
    // The refined path bounds the least time from above; T* is within its estimate of it.
    assert!(
        u.is_finite() && (t - u).abs() <= e,
        "T* {t} +- {e}, the refined path {u}"
    );
    let o = crate::asdplan(&["plan", file.to_str().unwrap(), "--quiet", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let best = v["best_cost_s"].as_f64().unwrap();
    assert!(
        rel(best, u) < 5e-4,
        "the default plan {best} vs the confirmed path {u}"
    );
    assert!(
        best >= t - e,
        "the plan {best} beats T* {t} by more than its estimate {e}"
    );
}
