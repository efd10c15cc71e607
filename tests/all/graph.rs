//! The graph baseline (`--algo graph`) against analytic optima: still water, a uniform
//! current, a fixed obstacle on the straight line, and a moving one timed to meet it.

use crate::testkit;

use asdplan::planning::graph::{GraphSettings, Neighbourhood, baseline};
use asdplan::{CpuEvaluator, Evaluation, Evaluator, Failure};
use testkit::{obstacle, open_scenario, straight_control_points};

fn settings(nb: Neighbourhood) -> GraphSettings {
    GraphSettings {
        neighbourhood: nb,
        ..Default::default()
    }
}

/// Ground speed along unit direction `d` in a uniform current `c` (MODEL.md §4).
fn ground_speed(c: [f64; 2], d: [f64; 2], v: f64) -> f64 {
    let par = c[0] * d[0] + c[1] * d[1];
    let perp = c[0] * d[1] - c[1] * d[0];
    par + (v * v - perp * perp).sqrt()
}

/// Time of the lattice path that takes `a` moves `(1, 1)` and `b` moves `(1, 2)` of spacing
/// `h` cells: the two moves of the 16-neighbourhood that bracket the S -> D bearing of the
/// paper's geometry, so the lattice optimum is at most this.
fn two_move_time(c: [f64; 2], a: f64, b: f64, h: f64, v: f64) -> f64 {
    let (d1, d2) = (
        [1.0 / 2f64.sqrt(), 1.0 / 2f64.sqrt()],
        [1.0 / 5f64.sqrt(), 2.0 / 5f64.sqrt()],
    );
    let cell = 1000.0;
    a * h * 2f64.sqrt() * cell / ground_speed(c, d1, v)
        + b * h * 5f64.sqrt() * cell / ground_speed(c, d2, v)
}

#[test]
fn still_water_lattice_within_its_bound_and_refined_is_straight() {
    let s = open_scenario(12);
    let straight = s.straight_distance_m() / s.speed_mps;
    for nb in [Neighbourhood::N8, Neighbourhood::N16, Neighbourhood::N32] {
        let b = baseline(&s, &settings(nb)).unwrap();
        let lat = b.lattice_time_s;
        assert!(
            lat >= straight * (1.0 - 1e-12) && lat <= straight * nb.length_bound() * (1.0 + 1e-12),
            "{nb:?}: lattice {lat} vs straight {straight}, bound {}",
            nb.length_bound()
        );
        let r = b.refined_time_s();
        assert!(r <= lat, "{nb:?}: refined {r} slower than lattice {lat}");
        assert!(
            (r - straight).abs() < 1e-6 * straight,
            "{nb:?}: refined {r} vs straight {straight}"
        );
        let sp = b.spline_time_s().unwrap();
        assert!((sp - straight).abs() < 1e-6 * straight, "spline {sp}");
    }
    // 16 neighbours on this geometry: 78 diagonal and 40 knight moves of 0.5 cells.
    let b = baseline(&s, &settings(Neighbourhood::N16)).unwrap();
    let want = two_move_time([0.0, 0.0], 78.0, 40.0, 0.5, 5.0);
    assert!(
        (b.lattice_time_s - want).abs() < 1e-9 * want,
        "{} vs {want}",
        b.lattice_time_s
    );
}

#[test]
fn uniform_current_matches_the_analytic_optimum() {
    // In a uniform current the straight line is time-optimal, at ground speed g(d).
    let mut s = open_scenario(12);
    let c = [1.2, -0.8];
    s.current.background_mps = c;
    let (dx, dy): (f64, f64) = (59.0, 79.0);
    let l: f64 = dx * dx + dy * dy;
    let d = [dx / l.sqrt(), dy / l.sqrt()];
    let optimum = s.straight_distance_m() / ground_speed(c, d, 5.0);
    let b = baseline(&s, &settings(Neighbourhood::N16)).unwrap();
    let upper = two_move_time(c, 78.0, 40.0, 0.5, 5.0);
    assert!(
        b.lattice_time_s >= optimum * (1.0 - 1e-12) && b.lattice_time_s <= upper * (1.0 + 1e-12),
        "lattice {} outside [{optimum}, {upper}]",
        b.lattice_time_s
    );
    let r = b.refined_time_s();
    assert!(r <= b.lattice_time_s);
    assert!(
        (r - optimum).abs() < 1e-6 * optimum,
        "refined {r} vs {optimum}"
    );
    let gap = b.gap(optimum * 1.01).unwrap();
    assert!((gap.total_pct - 1.0).abs() < 1e-3, "{gap:?}");
    let sum = gap.family_pct.unwrap() + gap.optimizer_pct.unwrap();
    assert!((sum - gap.total_pct).abs() < 1e-9);
}

fn collides(s: &asdplan::Scenario, cps: &[f64]) -> Evaluation {
    let mut ev = CpuEvaluator::new(s);
    let mut out = [Evaluation::UNEVALUATED];
    ev.evaluate(cps, &mut out).unwrap();
    out[0]
}

#[test]
fn an_obstacle_on_the_straight_line_is_avoided() {
    let mut s = open_scenario(12);
    s.obstacles
        .push(obstacle([30.5, 40.5], 2.0, 0.0, [0.0, 0.0]));
    assert_eq!(
        collides(&s, &straight_control_points(&s)).failure,
        Some(Failure::Collision)
    );
    let b = baseline(&s, &GraphSettings::default()).unwrap();
    let straight = s.straight_distance_m() / s.speed_mps;
    let r = b.refined_time_s();
    assert!(
        r.is_finite() && r > straight && r <= b.lattice_time_s,
        "{r}"
    );
    assert!(b.refined.trace.evaluation.feasible());
    // The detour around a disc of radius 4 cells at the midpoint costs little: the refined
    // path hugs the disc, within the margin, and is within 1 % of the straight line.
    assert!(r < straight * 1.01, "{r} vs {straight}");
    assert_eq!(b.obstacles_at_margin, vec![0]);
    let sp = b.spline_time_s().unwrap();
    // A smooth spline can hug the disc a little closer than a polyline of 256 legs, but not
    // by more than the polyline's own discretisation.
    assert!(
        sp >= r * (1.0 - 1e-4),
        "the spline family {sp} beats the polyline {r}"
    );
    assert!(b.spline.trace.evaluation.feasible());
}

#[test]
fn a_moving_obstacle_timed_to_meet_the_straight_path_is_avoided() {
    // In still water the vehicle passes the midpoint (30.5, 40.5) at l / 2V = 9,862 s. An
    // obstacle moving east at 1 m/s (0.001 cells/s) from 9.86 cells west of it arrives then.
    let mut s = open_scenario(12);
    let half = s.straight_distance_m() / s.speed_mps / 2.0;
    s.obstacles
        .push(obstacle([30.5 - half / 1000.0, 40.5], 1.5, 0.0, [1.0, 0.0]));
    assert_eq!(
        collides(&s, &straight_control_points(&s)).failure,
        Some(Failure::Collision)
    );
    // Frozen at its t = 0 position it would be nowhere near the straight line.
    let mut frozen = s.clone();
    frozen.obstacles[0].velocity_mps = [0.0, 0.0];
    assert!(collides(&frozen, &straight_control_points(&s)).feasible());
    let b = baseline(&s, &GraphSettings::default()).unwrap();
    let r = b.refined_time_s();
    let straight = 2.0 * half;
    assert!(b.refined.trace.evaluation.feasible());
    assert!(
        r > straight && r <= b.lattice_time_s && r < straight * 1.01,
        "{r}"
    );
    // Every lattice point is clear of the disc at its own arrival time.
    let o = &s.obstacles[0];
    for (p, &t) in b.lattice.points.iter().zip(&b.lattice.times_s) {
        let (c, rad) = o.disc_at(t, 1000.0);
        assert!((p[0] - c[0]).hypot(p[1] - c[1]) > rad, "{p:?} at {t}");
    }
}

#[test]
fn bad_settings_are_refused() {
    let s = open_scenario(12);
    for bad in [
        GraphSettings {
            spacing_cells: Some(0.0),
            ..Default::default()
        },
        GraphSettings {
            spacing_cells: Some(f64::NAN),
            ..Default::default()
        },
        GraphSettings {
            legs: Some(1),
            ..Default::default()
        },
        GraphSettings {
            spacing_cells: Some(0.01),
            ..Default::default()
        },
        GraphSettings {
            spacing_cells: Some(60.0),
            ..Default::default()
        },
        GraphSettings {
            iterations: 0,
            ..Default::default()
        },
    ] {
        assert!(baseline(&s, &bad).is_err(), "{bad:?}");
    }
}

#[test]
fn bundled_scenarios_refine_below_the_lattice_deterministically() {
    for name in ["paper-fixed", "paper-moving"] {
        let s = testkit::bundled(name);
        let a = baseline(&s, &GraphSettings::default()).unwrap();
        assert!(a.refined.trace.evaluation.feasible(), "{name}");
        assert!(a.spline.trace.evaluation.feasible(), "{name}");
        assert!(a.refined_time_s() <= a.lattice_time_s, "{name}");
        // The spline family costs something over the polyline, but not much here.
        let fam = a.spline_time_s().unwrap();
        assert!(
            (fam - a.refined_time_s()).abs() < 0.01 * a.refined_time_s(),
            "{name}"
        );
        if name == "paper-moving" {
            let b = baseline(&s, &GraphSettings::default()).unwrap();
            assert_eq!(a.refined.control_points, b.refined.control_points);
            assert_eq!(a.refined_time_s().to_bits(), b.refined_time_s().to_bits());
            assert_eq!(a.spline.control_points, b.spline.control_points);
            assert_eq!(a.lattice.points, b.lattice.points);
        }
    }
}

#[test]
fn every_route_is_tried_so_a_coarse_lattice_still_finds_the_best_side() {
    // On paper-fixed the 8-neighbour lattice passes obstacle 1 on its slower side; refined
    // alone, that route ends ~0.5 % above the 16-neighbour one. With the routes of all
    // three neighbourhoods refined coarsely, the same optimum is found either way.
    let s = testkit::bundled("paper-fixed");
    let nb8 = |routes| GraphSettings {
        neighbourhood: Neighbourhood::N8,
        routes,
        ..Default::default()
    };
    let alone = baseline(&s, &nb8(false)).unwrap();
    let all = baseline(&s, &nb8(true)).unwrap();
    let sixteen = baseline(&s, &GraphSettings::default()).unwrap();
    assert_eq!(alone.routes.len(), 1);
    assert_eq!(all.routes.len(), 3);
    assert!(all.routes[all.route].neighbours != 8, "{:?}", all.routes);
    let (a, b, c) = (
        alone.refined_time_s(),
        all.refined_time_s(),
        sixteen.refined_time_s(),
    );
    assert!(a > c * 1.002, "the lone 8-neighbour route {a} vs {c}");
    assert!((b - c).abs() < 1e-4 * c, "{b} vs {c}");
    // The lattice time reported is the configured neighbourhood's.
    assert_eq!(all.lattice_time_s, alone.lattice_time_s);
}

#[test]
fn a_single_refinement_level_still_reaches_the_obstacles_margin() {
    // 24 legs halve to 12 < 16, so the refinement has one level: it must end with the
    // narrow stages too, or the path stays half a cell off the disc.
    let mut s = open_scenario(12);
    s.obstacles
        .push(obstacle([30.5, 40.5], 2.0, 0.0, [0.0, 0.0]));
    let b = baseline(
        &s,
        &GraphSettings {
            legs: Some(24),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(b.refined.trace.evaluation.feasible());
    assert_eq!(b.obstacles_at_margin, vec![0]);
}
