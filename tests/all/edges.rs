//! Valid scenarios at the edges of MODEL.md §13 and arbitrary bytes for the parsers: every
//! library entry point a command reaches returns a result or an error, never a panic.

use proptest::prelude::*;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::evaluation::wire::parse_paths;
use asdplan::model::schemes::Scheme;
use asdplan::planning::graph::{GraphError, GraphSettings, Neighbourhood};
use asdplan::planning::opt::{
    Algorithm, NoObserver, PlanSettings, RunResult, SearchSettings, plan, search,
};
use asdplan::studies::montecarlo::{self, Shard, Study};
use asdplan::{Evaluation, Evaluator, Failure, Scenario};

/// A scenario's text from the edge parameters (every value one §13 allows).
#[allow(clippy::too_many_arguments)]
fn scenario_text(
    size: f64,
    m: usize,
    knots: usize,
    degree: usize,
    theta: (f64, f64),
    background: f64,
    obstacle_at_goal: bool,
    vortex: bool,
) -> String {
    let (s, g) = (0.1 * size, 0.9 * size);
    let mut t = format!(
        "name = \"edge\"\n[domain]\nwidth = {size}\nheight = {size}\ncell_size_m = 100.0\n\
         [vehicle]\nspeed_mps = 5.0\n[mission]\nstart = [{s}, {s}]\ngoal = [{g}, {g}]\n\
         [path]\ncontrol_points = {m}\nknots = {knots}\ndegree = {degree}\n\
         theta_deg = [{}, {}]\n[current]\nbackground_mps = [{background}, 0.0]\n",
        theta.0, theta.1
    );
    if vortex {
        t += &format!(
            "[[current.vortices]]\ncenter = [{}, {}]\nstrength = 15.0\nradius = 1.0\n",
            0.5 * size,
            0.4 * size
        );
    }
    if obstacle_at_goal {
        t += &format!(
            "[[obstacles]]\ncenter = [{g}, {g}]\nsigma = {}\n",
            0.05 * size
        );
    }
    t
}

/// What every evaluation must be, whatever the path: a finite cost exactly when feasible,
/// then equal to the travel time; no travel time only when a segment failed.
fn check_evaluation(e: &Evaluation) {
    match e.failure {
        None => {
            assert!(e.cost_s.is_finite() && e.cost_s >= 0.0, "{e:?}");
            assert_eq!(e.travel_time_s, Some(e.cost_s), "{e:?}");
        }
        Some(f) => {
            assert_eq!(e.cost_s, f64::INFINITY, "{e:?}");
            if e.travel_time_s.is_none() {
                assert!(
                    matches!(f, Failure::Land | Failure::CurrentTooStrong),
                    "{e:?}"
                );
            }
        }
    }
}

/// What every run must report: a best-so-far curve that never rises, ending at the best.
fn check_run(r: &RunResult, what: &str) {
    check_evaluation(&r.best);
    let curve = r.best_curve();
    assert!(curve.windows(2).all(|w| w[1] <= w[0]), "{what}: {curve:?}");
    if r.best.feasible() {
        assert_eq!(curve.last().copied(), Some(r.best.cost_s), "{what}");
    }
}

/// Every entry point `plan`, `eval`, `compare` and `montecarlo` reach, on one valid
/// scenario: each returns its result (these settings are all valid), and the result keeps
/// its invariants.
fn exercise(s: &Scenario) {
    let m = s.path.control_points;
    let mut ev = CpuEvaluator::new(s);
    let cps: Vec<f64> = (0..3 * m)
        .flat_map(|i| [s.domain.width * (i % 7) as f64 / 7.0, s.domain.height * 0.5])
        .collect();
    let mut out = vec![Evaluation::UNEVALUATED; 3];
    ev.evaluate(&cps, &mut out).unwrap();
    out.iter().for_each(check_evaluation);
    for algo in ["ga", "qpso"] {
        for scheme in [
            Scheme::Fs,
            Scheme::Cc,
            Scheme::Asd { per_annulus: 1 },
            Scheme::Open,
        ] {
            let what = format!("{algo} {}", scheme.name());
            let base = PlanSettings {
                algorithm: Algorithm::by_name(algo).unwrap(),
                scheme,
                population: 6,
                iterations: 3,
                ..PlanSettings::default()
            };
            let r = plan(s, &base, &mut ev, &mut NoObserver).unwrap();
            check_run(&r, &what);
            assert_eq!(r.evaluations, 6 * 4, "{what}");
            assert_eq!(r.history.len(), 4, "{what}");
            let set = SearchSettings {
                base: base.clone(),
                budget: 150,
                islands: 2,
                migrate_every: 1,
                restarts: true,
                polish: true,
                polish_share: 0.5,
                polish_candidates: 3,
                epoch_polish: 20,
                seeds: vec![cps[..2 * m].to_vec()],
            };
            let r = search(s, &set, &mut ev, &mut NoObserver).unwrap();
            check_run(&r, &what);
            // The budget holds to within one generation of the islands.
            assert!(r.evaluations <= 150 + 12, "{what}: {}", r.evaluations);
        }
    }
    let g = GraphSettings {
        spacing_cells: Some(s.domain.width / 8.0),
        neighbourhood: Neighbourhood::N16,
        legs: Some(16),
        iterations: 20,
        routes: true,
    };
    match asdplan::planning::graph::baseline(s, &g) {
        Ok(b) => {
            check_evaluation(&b.refined.trace.evaluation);
            if let Some(r) = b.reference() {
                assert!(r.refined_time_s.is_finite() && r.refined_time_s > 0.0);
            }
        }
        // A lattice with no route to D is an answer, not a failure.
        Err(e) => assert!(matches!(e, GraphError::NoPath { .. }), "{e}"),
    }
    let study = Study {
        algorithms: Algorithm::builtin(),
        schemes: vec![Scheme::Cc],
        runs: 2,
        seed0: 0,
        base: PlanSettings {
            population: 4,
            iterations: 2,
            ..PlanSettings::default()
        },
        shard: Shard::WHOLE,
    };
    let jobs = study.jobs();
    let mut records = Vec::new();
    montecarlo::run_study(s, &jobs, &[], &mut ev, 2, &mut |r| {
        records.push(r);
        Ok(())
    })
    .unwrap();
    assert_eq!(records.len(), jobs.len());
    let (rows, files) = montecarlo::summary_artifacts("edge", &records, &Default::default());
    assert_eq!(rows.len(), Algorithm::builtin().len());
    assert!(rows.iter().all(|r| r.runs == 2), "{rows:?}");
    assert!(!files.is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn valid_scenarios_at_the_edges_never_panic(
        size in prop_oneof![Just(1e-3), Just(2.0), Just(10.0)],
        m in prop_oneof![Just(1usize), Just(2), Just(12)],
        knots in 1usize..4,
        degree in 1usize..6,
        theta in prop_oneof![Just((44.999_999, 45.0)), Just((0.0, 90.0)), Just((-180.0, 180.0))],
        background in prop_oneof![Just(0.0), Just(9.0)],
        obstacle_at_goal in any::<bool>(),
        vortex in any::<bool>(),
    ) {
        let text = scenario_text(size, m, knots, degree, theta, background, obstacle_at_goal, vortex);
        let parsed = Scenario::from_toml(&text, std::path::Path::new("edge.toml"));
        // Most of these are valid; the exercise must not run on nothing.
        if size >= 2.0 {
            prop_assert!(parsed.is_ok(), "{text}: {:?}", parsed.err());
        }
        if let Ok(s) = parsed {
            exercise(&s);
        }
    }

    #[test]
    fn arbitrary_text_never_panics_the_scenario_parser(text in "\\PC{0,400}") {
        if let Err(e) = Scenario::from_toml(&text, std::path::Path::new("fuzz.toml")) {
            prop_assert!(e.to_string().contains("fuzz.toml"), "{e}");
        }
    }

    #[test]
    fn scenario_like_toml_never_panics_the_parser(
        w in any::<f64>(), k in any::<i64>(), m in any::<i64>(), t0 in any::<f64>(),
        extra in "[a-z_]{0,8}",
    ) {
        let text = format!(
            "name = \"f\"\n[domain]\nwidth = {w:?}\nheight = 10.0\n[vehicle]\nspeed_mps = 5.0\n\
             [mission]\nstart = [1.0, 1.0]\ngoal = [5.0, 5.0]\n[path]\ncontrol_points = {m}\n\
             knots = {k}\ntheta_deg = [{t0:?}, 90.0]\n{extra} = 1\n"
        );
        // `extra = 1` is an unknown key (or a known one given a number), so never valid.
        let e = Scenario::from_toml(&text, std::path::Path::new("fuzz.toml")).map(|_| ());
        prop_assert!(e.as_ref().is_err_and(|e| e.to_string().contains("fuzz.toml")), "{text}: {e:?}");
    }

    #[test]
    fn arbitrary_text_never_panics_the_paths_parser(text in "\\PC{0,300}", m in 0usize..4) {
        if let Err(e) = parse_paths(&text, std::path::Path::new("paths.json"), m, 2) {
            prop_assert!(e.to_string().contains("paths.json"), "{e}");
        }
    }

    #[test]
    fn paths_like_json_never_panics_the_paths_parser(
        xs in proptest::collection::vec(any::<f64>(), 0..12), m in 0usize..4,
    ) {
        let pts: Vec<String> = xs.chunks(2).map(|c| format!("[{:?}, {:?}]", c[0], c.get(1).unwrap_or(&0.0))).collect();
        let text = format!("{{\"paths\": [[{}]]}}", pts.join(", "));
        match parse_paths(&text, std::path::Path::new("paths.json"), m, 2) {
            // Accepted only with the scenario's point count and finite numbers.
            Ok(paths) => prop_assert!(
                pts.len() == m && paths.len() == 2 * m && paths.iter().all(|x| x.is_finite()),
                "{text}"
            ),
            Err(e) => prop_assert!(e.to_string().contains("paths.json"), "{e}"),
        }
    }
}

/// The projected NetCDF fixture's scenario (a time-varying grid with land, a vortex and a
/// moving obstacle) with the edge parameters applied.
fn gridded_text(
    m: usize,
    knots: usize,
    degree: usize,
    background: f64,
    start_on_land: bool,
) -> String {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/grids/projected.toml"
    ))
    .unwrap();
    let mut t = base
        .replace("control_points = 4", &format!("control_points = {m}"))
        .replace(
            "knots = 300",
            &format!("knots = {knots}\ndegree = {degree}"),
        )
        .replace(
            "[[current.vortices]]",
            &format!("[current]\nbackground_mps = [{background}, 0.0]\n\n[[current.vortices]]"),
        );
    if start_on_land {
        // The fixture's land disc is about (10, 22) km.
        t = t.replace("start = [1.0, 2.0]", "start = [10.0, 22.0]");
    }
    t
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn gridded_scenarios_at_the_edges_never_panic(
        m in prop_oneof![Just(1usize), Just(2), Just(6)],
        knots in prop_oneof![Just(1usize), Just(3), Just(40)],
        degree in 1usize..6,
        background in prop_oneof![Just(0.0), Just(3.0)],
        start_on_land in any::<bool>(),
    ) {
        let text = gridded_text(m, knots, degree, background, start_on_land);
        let at = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/grids/edge.toml"));
        let s = Scenario::from_toml(&text, at);
        if start_on_land {
            // A file may not start on land (exit 2, naming the key); a scenario built past
            // that check (the library's own, a mission's re-plan) must still never panic.
            let e = s.err().map(|e| e.to_string()).unwrap_or_default();
            prop_assert!(e.contains("mission.start") && e.contains("a point at sea"), "{text}: {e}");
            let raw = asdplan::model::scenario::RawScenario::from_toml(&text, at).unwrap();
            let s = raw.validate_with(at, asdplan::model::scenario::Frames::All);
            prop_assert!(s.is_ok(), "{text}: {:?}", s.err());
            exercise(&s.unwrap());
        } else {
            prop_assert!(s.is_ok(), "{text}: {:?}", s.err());
            exercise(&s.unwrap());
        }
    }
}
