//! The CPU evaluator on gridded currents (MODEL.md §15) against closed forms: a uniform
//! grid is a background current, a grid sampled from vortices times like them, a current
//! growing in time gives the ODE's solution, and land comes first among the reasons.

use crate::model::field::grid::Grid;
use crate::model::field::grid::tests::analytic;

/// The open test scenario (100 x 100 cells, S = (1, 1), D = (60, 80), 5 m/s) with the
/// grid `g` as its current and a straight path.
fn timed(g: Grid, background: [f64; 2]) -> (f64, crate::Evaluation) {
    use crate::testkit::{open_scenario, straight_control_points};
    let mut s = open_scenario(4);
    s.current.background_mps = background;
    s.current.grid = Some(std::sync::Arc::new(g));
    let ctx = crate::evaluation::context::Context::new(&s);
    let e = crate::evaluation::cpu::trace(&ctx, &straight_control_points(&s)).evaluation;
    (s.straight_distance_m(), e)
}

#[test]
fn a_uniform_grid_is_a_background_current() {
    // 0.8 m/s along S -> D (direction (59, 79) / 98.6) and 0.3 across it.
    let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
    let c = [0.8 * d[0] + 0.3 * d[1], 0.8 * d[1] - 0.3 * d[0]];
    let (l, on_grid) = timed(analytic(11, 11, 10.0, &[0.0], |_, _, _| c), [0.0, 0.0]);
    let (_, as_background) = timed(analytic(11, 11, 10.0, &[0.0], |_, _, _| [0.0; 2]), c);
    // Ground speed 0.8 + sqrt(25 - 0.09): the §4 solve, by hand.
    let want = l / (0.8 + (25.0f64 - 0.09).sqrt());
    let (a, b) = (on_grid.cost_s, as_background.cost_s);
    assert!(
        (a - want).abs() < 1e-9 * want && (b - want).abs() < 1e-9 * want,
        "{a} {b} {want}"
    );
}

#[test]
fn a_grid_sampled_from_a_lamb_field_times_like_the_vortices() {
    use crate::model::field::{CurrentSource, Vortex};
    let vortices = CurrentSource {
        levels: None,
        members: None,
        member_levels: None,
        background_mps: [0.0, 0.0],
        vortices: vec![
            Vortex {
                center: [30.0, 45.0],
                strength: 15.0,
                radius: 4.0,
            },
            Vortex {
                center: [45.0, 50.0],
                strength: -12.0,
                radius: 5.0,
            },
        ],
        grid: None,
    };
    let g = analytic(401, 401, 0.25, &[0.0], |x, y, _| {
        vortices.velocity_direct([x, y])
    });
    let (_, gridded) = timed(g, [0.0, 0.0]);
    let mut s = crate::testkit::open_scenario(4);
    s.current = vortices;
    let ctx = crate::evaluation::context::Context::new(&s);
    let direct = crate::evaluation::cpu::trace(&ctx, &crate::testkit::straight_control_points(&s));
    let (a, b) = (gridded.cost_s, direct.evaluation.cost_s);
    // Bilinear interpolation at a quarter cell against a vortex of radius 4 cells.
    assert!((a - b).abs() < 2e-4 * b && a != b, "{a} vs {b}");
}

#[test]
fn a_current_growing_in_time_gives_the_ode_solution() {
    // u = k t along S -> D, linear between frames at 0 and 40,000 s (exact in time):
    // ds/dt = V + k t, so l = V T + k T^2 / 2 and T = (-V + sqrt(V^2 + 2 k l)) / k.
    let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
    let k = 1e-4; // m/s per second: 2 m/s after 20,000 s
    let g = analytic(11, 11, 10.0, &[0.0, 40_000.0], |_, _, t| {
        [k * t * d[0], k * t * d[1]]
    });
    assert!(!g.is_steady());
    let (l, e) = timed(g, [0.0, 0.0]);
    let v = 5.0f64;
    let want = (-v + (v * v + 2.0 * k * l).sqrt()) / k;
    // Each segment takes the current when the vehicle passes its midpoint, found by one
    // predictor step (MODEL.md §15): second order in the segment time, so over 1153
    // segments of ~17 s the error is ~3e-8 of the whole (the first-order rule, the current
    // at each segment's start, was 1e-3 off here).
    let got = e.cost_s;
    assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
}

#[test]
fn land_on_the_route_is_the_first_reason() {
    let mut g = analytic(11, 11, 10.0, &[0.0], |_, _, _| [0.0, 0.0]);
    // Cell (3, 4) covers x 30..40, y 40..50: on the straight line S -> D.
    g.land[4 * 10 + 3] = true;
    let (_, e) = timed(g, [9.0, 0.0]); // also too strong everywhere
    assert_eq!(e.failure, Some(crate::evaluation::Failure::Land));
    assert_eq!(e.travel_time_s, None);
}
