//! Valid scenarios at the edges of MODEL.md §13 and arbitrary bytes for the parsers: every
//! library entry point a command reaches returns a result or an error, never a panic.

use proptest::prelude::*;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::evaluation::wire::parse_paths;
use asdplan::model::schemes::Scheme;
use asdplan::planning::graph::{GraphSettings, Neighbourhood};
use asdplan::planning::opt::{Algorithm, NoObserver, PlanSettings, SearchSettings, plan, search};
use asdplan::studies::montecarlo::{self, Shard, Study};
use asdplan::{Evaluation, Evaluator, Scenario};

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

/// Every entry point `plan`, `eval`, `compare` and `montecarlo` reach, on one scenario.
fn exercise(s: &Scenario) {
    let m = s.path.control_points;
    let mut ev = CpuEvaluator::new(s);
    let cps: Vec<f64> = (0..3 * m)
        .flat_map(|i| [s.domain.width * (i % 7) as f64 / 7.0, s.domain.height * 0.5])
        .collect();
    let mut out = vec![Evaluation::UNEVALUATED; 3];
    ev.evaluate(&cps, &mut out).unwrap();
    for algo in ["ga", "qpso"] {
        for scheme in [
            Scheme::Fs,
            Scheme::Cc,
            Scheme::Asd { per_annulus: 1 },
            Scheme::Open,
        ] {
            let base = PlanSettings {
                algorithm: Algorithm::by_name(algo).unwrap(),
                scheme,
                population: 6,
                iterations: 3,
                ..PlanSettings::default()
            };
            let _ = plan(s, &base, &mut ev, &mut NoObserver);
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
            let _ = search(s, &set, &mut ev, &mut NoObserver);
        }
    }
    let g = GraphSettings {
        spacing_cells: s.domain.width / 8.0,
        neighbourhood: Neighbourhood::N16,
        legs: 16,
        iterations: 20,
        routes: true,
    };
    if let Ok(b) = asdplan::planning::graph::baseline(s, &g) {
        let _ = b.reference();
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
    let mut records = Vec::new();
    let _ = montecarlo::run_study(s, &study.jobs(), &[], &mut ev, 2, &mut |r| {
        records.push(r);
        Ok(())
    });
    let _ = montecarlo::summary_artifacts("edge", &records, None);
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
        let _ = Scenario::from_toml(&text, std::path::Path::new("fuzz.toml"));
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
        let _ = Scenario::from_toml(&text, std::path::Path::new("fuzz.toml"));
    }

    #[test]
    fn arbitrary_text_never_panics_the_paths_parser(text in "\\PC{0,300}", m in 0usize..4) {
        let _ = parse_paths(&text, std::path::Path::new("paths.json"), m);
    }

    #[test]
    fn paths_like_json_never_panics_the_paths_parser(
        xs in proptest::collection::vec(any::<f64>(), 0..12), m in 0usize..4,
    ) {
        let pts: Vec<String> = xs.chunks(2).map(|c| format!("[{:?}, {:?}]", c[0], c.get(1).unwrap_or(&0.0))).collect();
        let text = format!("{{\"paths\": [[{}]]}}", pts.join(", "));
        let _ = parse_paths(&text, std::path::Path::new("paths.json"), m);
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
        prop_assert!(s.is_ok(), "{text}: {:?}", s.err());
        exercise(&s.unwrap());
    }
}
