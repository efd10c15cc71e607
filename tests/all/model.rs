//! The evaluator against hand-computed and analytic values (MODEL.md §2–6).

use crate::testkit;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::{Evaluation, Evaluator, Failure, Scenario};
use testkit::{bundled, obstacle, open_scenario, straight_control_points, vortex};

const V: f64 = 5.0;

fn eval_one(s: &Scenario, cps: &[f64]) -> Evaluation {
    let mut ev = CpuEvaluator::new(s);
    let mut out = [Evaluation::UNEVALUATED];
    ev.evaluate(cps, &mut out).unwrap();
    // The batch and the single-path trace agree exactly.
    assert_eq!(ev.trace(cps).evaluation, out[0]);
    out[0]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Unit vector S -> D and `l` in metres.
fn line(s: &Scenario) -> ([f64; 2], f64) {
    let dx = s.goal[0] - s.start[0];
    let dy = s.goal[1] - s.start[1];
    let n = dx.hypot(dy);
    ([dx / n, dy / n], n * s.domain.cell_size_m)
}

#[test]
fn zero_current_time_is_polyline_length_over_speed() {
    let s = open_scenario(4);
    let cps = [10.0, 30.0, 40.0, 20.0, 70.0, 50.0, 30.0, 90.0];
    let ev = CpuEvaluator::new(&s);
    let tr = ev.trace(&cps);
    let len_m: f64 = tr
        .points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) * 1000.0)
        .sum();
    let t = tr.evaluation.travel_time_s.unwrap();
    assert!(rel(t, len_m / V) < 1e-12, "{t} vs {}", len_m / V);
    assert_eq!(tr.evaluation.cost_s, t);
    // Arrival times are the running sums of segment times.
    let times = tr.times_s.unwrap();
    assert_eq!(times[0], 0.0);
    assert_eq!(*times.last().unwrap(), t);
    assert!(times.windows(2).all(|w| w[1] >= w[0]));
}

#[test]
fn straight_path_in_zero_current_takes_l_over_v() {
    let s = open_scenario(12);
    let (_, l) = line(&s);
    let e = eval_one(&s, &straight_control_points(&s));
    assert!(e.feasible());
    assert!(rel(e.cost_s, l / V) < 1e-12, "{} vs {}", e.cost_s, l / V);
}

#[test]
fn uniform_current_along_and_against_the_path() {
    let c = 1.5;
    for sign in [1.0, -1.0] {
        let mut s = open_scenario(12);
        let (d, l) = line(&s);
        s.current.background_mps = [sign * c * d[0], sign * c * d[1]];
        let e = eval_one(&s, &straight_control_points(&s));
        let want = l / (V + sign * c);
        assert!(
            rel(e.cost_s, want) < 1e-12,
            "sign {sign}: {} vs {want}",
            e.cost_s
        );
    }
}

#[test]
fn uniform_current_across_the_path() {
    let mut s = open_scenario(12);
    let (d, l) = line(&s);
    let across = [d[1], -d[0]];
    // |c| < V: the vehicle crabs, ground speed sqrt(V^2 - c^2).
    s.current.background_mps = [3.0 * across[0], 3.0 * across[1]];
    let e = eval_one(&s, &straight_control_points(&s));
    assert!(rel(e.cost_s, l / 4.0) < 1e-12, "{}", e.cost_s);
    // |c| > V: no heading keeps the vehicle on the segment.
    s.current.background_mps = [5.5 * across[0], 5.5 * across[1]];
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, Some(Failure::CurrentTooStrong));
    assert_eq!(e.cost_s, f64::INFINITY);
    assert_eq!(e.travel_time_s, None);
}

#[test]
fn current_against_the_path_as_fast_as_the_vehicle_makes_no_headway() {
    let mut s = open_scenario(12);
    let (d, _) = line(&s);
    s.current.background_mps = [-V * d[0], -V * d[1]];
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, Some(Failure::CurrentTooStrong));
}

#[test]
fn single_vortex_segment_time_by_hand() {
    // A degree-1 path with one control point on the line and N = 1: two segments,
    // S -> (20, 10) and (20, 10) -> D, timed with the field computed by hand at their
    // midpoints.
    let mut s = open_scenario(1);
    s.path.degree = 1;
    s.path.knots = 1;
    s.start = [10.0, 10.0];
    s.goal = [30.0, 10.0];
    s.current.vortices = vec![vortex([20.0, 13.0], 15.0, 2.0)];
    // Midpoints (15, 10) and (25, 10): dx = -5/+5, dy = -3, r2 = 34.
    let f = 15.0 / (2.0 * std::f64::consts::PI * 34.0) * (1.0 - (-34.0f64 / 4.0).exp());
    // u = -f dy = 3f (east, along the path); v = f dx = -5f / +5f (across).
    let g = 3.0 * f + (V * V - 25.0 * f * f).sqrt();
    let want = 2.0 * 10_000.0 / g;
    let e = eval_one(&s, &[20.0, 10.0]);
    assert!(rel(e.cost_s, want) < 1e-12, "{} vs {want}", e.cost_s);
}

#[test]
fn zero_length_segments_take_no_time() {
    // Every control point on S: the first segments have zero length.
    let mut s = open_scenario(3);
    s.path.degree = 1;
    s.path.knots = 7;
    let cps = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let (_, l) = line(&s);
    let e = eval_one(&s, &cps);
    assert!(rel(e.cost_s, l / V) < 1e-12, "{}", e.cost_s);
}

/// The straight path's arrival time at its midpoint (30.5, 40.5) in zero current.
fn midpoint_time(s: &Scenario) -> f64 {
    0.5 * line(s).1 / V
}

#[test]
fn fixed_obstacle_on_the_straight_line_collides() {
    let mut s = open_scenario(12);
    s.obstacles = vec![obstacle([30.5, 40.5], 0.5, 0.0, [0.0, 0.0])];
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, Some(Failure::Collision));
    assert_eq!(e.cost_s, f64::INFINITY);
    let (_, l) = line(&s);
    assert!(rel(e.travel_time_s.unwrap(), l / V) < 1e-12);
}

#[test]
fn moving_obstacle_that_crosses_after_the_vehicle_passed_does_not_collide() {
    // An obstacle of radius 1 cell moving east at 2 m/s along y = 40.5 reaches the path's
    // midpoint 3000 s after the vehicle did; when the vehicle crosses y = 40.5 it is 6 cells
    // west.
    let mut s = open_scenario(12);
    let tm = midpoint_time(&s);
    let x0 = 30.5 - 0.002 * (tm + 3000.0);
    s.obstacles = vec![obstacle([x0, 40.5], 0.5, 0.0, [2.0, 0.0])];
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, None, "{e:?}");
}

#[test]
fn moving_obstacle_timed_to_meet_the_vehicle_collides() {
    let mut s = open_scenario(12);
    let tm = midpoint_time(&s);
    let x0 = 30.5 - 0.002 * tm;
    s.obstacles = vec![obstacle([x0, 40.5], 0.5, 0.0, [2.0, 0.0])];
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, Some(Failure::Collision));
    // The same obstacle standing still at its start position is far from the path.
    s.obstacles[0].velocity_mps = [0.0, 0.0];
    assert_eq!(eval_one(&s, &straight_control_points(&s)).failure, None);
}

#[test]
fn growth_turns_a_near_miss_into_a_collision() {
    // Static disc of radius 1 cell whose centre is 1.5 cells off the path's midpoint.
    let mut s = open_scenario(12);
    let (d, _) = line(&s);
    let c = [30.5 + 1.5 * d[1], 40.5 - 1.5 * d[0]];
    s.obstacles = vec![obstacle(c, 0.5, 0.0, [0.0, 0.0])];
    assert_eq!(eval_one(&s, &straight_control_points(&s)).failure, None);
    // 0.1 m/s for ~9860 s grows the radius by ~0.99 cells, past 1.5.
    s.obstacles[0].growth_mps = 0.1;
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, Some(Failure::Collision));
}

#[test]
fn a_point_on_the_obstacle_boundary_collides() {
    // The disc is closed: the goal (60, 80) lies exactly on a disc of radius 2 sigma = 2.
    let mut s = open_scenario(12);
    s.obstacles = vec![obstacle([60.0, 82.0], 1.0, 0.0, [0.0, 0.0])];
    let e = eval_one(&s, &straight_control_points(&s));
    assert_eq!(e.failure, Some(Failure::Collision));
    s.obstacles[0].center = [60.0, 82.000001];
    assert_eq!(eval_one(&s, &straight_control_points(&s)).failure, None);
}

#[test]
fn a_path_leaving_the_domain_is_out_of_domain_before_collision() {
    let mut s = open_scenario(2);
    let cps = [-20.0, 30.0, 30.0, 60.0];
    let e = eval_one(&s, &cps);
    assert_eq!(e.failure, Some(Failure::OutOfDomain));
    assert!(e.travel_time_s.is_some() && e.cost_s == f64::INFINITY);
    // Also colliding: the domain failure is the one named (MODEL.md §14).
    s.obstacles = vec![obstacle([60.0, 78.0], 0.5, 0.0, [0.0, 0.0])];
    assert_eq!(eval_one(&s, &cps).failure, Some(Failure::OutOfDomain));
}

#[test]
fn current_too_strong_is_named_before_out_of_domain() {
    let mut s = open_scenario(2);
    s.current.background_mps = [30.0, -30.0];
    let e = eval_one(&s, &[-20.0, 30.0, 30.0, 60.0]);
    assert_eq!(e.failure, Some(Failure::CurrentTooStrong));
}

#[test]
fn a_path_along_the_domain_edge_is_inside() {
    let mut s = open_scenario(2);
    s.start = [0.0, 0.0];
    s.goal = [50.0, 0.0];
    let e = eval_one(&s, &[10.0, 0.0, 30.0, 0.0]);
    assert_eq!(e.failure, None);
    assert!(rel(e.cost_s, 50_000.0 / V) < 1e-12);
}

#[test]
fn batch_results_follow_input_order_and_do_not_depend_on_population_size() {
    let s = bundled("paper-fixed");
    let cps = asdplan::studies::bench::random_population(&s, 37, 9);
    let mut ev = CpuEvaluator::new(&s);
    let mut all = vec![Evaluation::UNEVALUATED; 37];
    ev.evaluate(&cps, &mut all).unwrap();
    let m2 = 2 * s.path.control_points;
    for (i, want) in all.iter().enumerate() {
        let mut one = [Evaluation::UNEVALUATED];
        ev.evaluate(&cps[i * m2..(i + 1) * m2], &mut one).unwrap();
        assert_eq!(one[0], *want, "path {i}");
    }
    let mut short = vec![Evaluation::UNEVALUATED; 36];
    assert!(ev.evaluate(&cps, &mut short).is_err());
}

/// A hand-made detour west of the straight line: S -> (10, 25) -> (30, 50) -> (52, 78) -> D,
/// resampled to 12 control points.
const DETOUR: [f64; 24] = [
    3.742, 8.311, 6.483, 15.622, 9.225, 22.932, 13.498, 29.373, 18.376, 35.47, 23.253, 41.566,
    28.131, 47.663, 32.975, 53.787, 37.799, 59.926, 42.623, 66.066, 47.447, 72.205, 52.425, 78.106,
];

#[test]
fn every_bundled_scenario_admits_a_collision_free_path() {
    for name in [
        "paper-open",
        "paper-fixed",
        "paper-propagated",
        "paper-moving",
    ] {
        let s = bundled(name);
        assert_eq!(s.current.vortices.len(), 50, "{name}");
        let e = eval_one(&s, &DETOUR);
        assert!(e.feasible(), "{name}: {e:?}");
        // The straight line is blocked wherever there are obstacles.
        let straight = eval_one(&s, &straight_control_points(&s));
        assert_eq!(
            straight.failure.is_some(),
            !s.obstacles.is_empty(),
            "{name}: {straight:?}"
        );
    }
}

#[test]
fn bundled_scenarios_share_one_field() {
    let open = bundled("paper-open");
    for name in ["paper-fixed", "paper-propagated", "paper-moving"] {
        assert_eq!(bundled(name).current, open.current, "{name}");
    }
}
