//! The budgeted search (islands, migration, restarts, seeds, polish) beyond MODEL.md.

use crate::testkit;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::model::schemes::Scheme;
use asdplan::planning::opt::polish::refine_minimum;
use asdplan::planning::opt::{
    Algorithm, IterationRecord, NoObserver, PlanSettings, RunResult, SearchSettings, plan, search,
};
use asdplan::{Evaluator, Scenario};
use testkit::{obstacle, open_scenario, straight_control_points, vortex};

fn small() -> Scenario {
    let mut s = open_scenario(6);
    s.path.knots = 60;
    s.current.vortices = vec![
        vortex([30.0, 30.0], 15.0, 2.0),
        vortex([50.0, 60.0], -15.0, 2.0),
    ];
    s.obstacles = vec![obstacle([30.5, 40.5], 3.0, 0.0, [0.0, 0.0])];
    s
}

fn settings(algo: &str, scheme: Scheme, budget: u64) -> SearchSettings {
    SearchSettings {
        base: PlanSettings {
            algorithm: Algorithm::by_name(algo).unwrap(),
            scheme,
            population: 20,
            iterations: 6,
            seed: 7,
            ..PlanSettings::default()
        },
        budget,
        islands: 3,
        migrate_every: 2,
        restarts: true,
        polish: true,
        polish_share: 0.2,
        polish_candidates: 4,
        epoch_polish: 40,
        seeds: Vec::new(),
    }
}

fn run(s: &Scenario, set: &SearchSettings) -> RunResult {
    search(s, set, &mut CpuEvaluator::new(s), &mut NoObserver).unwrap()
}

#[test]
fn the_budget_is_respected_and_every_evaluation_counted() {
    let s = small();
    for algo in ["ga", "qpso"] {
        let set = settings(algo, Scheme::Asd { per_annulus: 1 }, 3000);
        let generation = (set.islands * set.base.population) as u64;
        let r = run(&s, &set);
        assert!(
            r.evaluations <= set.budget + generation,
            "{algo}: {}",
            r.evaluations
        );
        // The islands stop within one generation of their share, the polish spends its own.
        let st = r.search.as_ref().unwrap();
        let islands = r.evaluations - st.polish_evaluations;
        assert!(
            islands + generation > 3000 - 600,
            "{algo}: islands spent {islands}"
        );
        assert!(st.polish_evaluations > 0, "{algo}: no polish");
        assert_eq!(r.history.last().unwrap().evaluations, r.evaluations);
        // And an evaluator that counts agrees.
        let mut counting = Counting(CpuEvaluator::new(&s), 0);
        let again = search(&s, &set, &mut counting, &mut NoObserver).unwrap();
        assert_eq!(counting.1, r.evaluations, "{algo}");
        assert_eq!(again.best_genes, r.best_genes, "{algo}");
    }
}

struct Counting(CpuEvaluator, u64);

impl Evaluator for Counting {
    fn describe(&self) -> String {
        "counting".into()
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn control_points(&self) -> usize {
        self.0.control_points()
    }
    fn set_scenario(&mut self, s: &Scenario) -> Result<(), asdplan::EvalError> {
        self.0.set_scenario(s)
    }
    fn evaluate(
        &mut self,
        cps: &[f64],
        out: &mut [asdplan::Evaluation],
    ) -> Result<(), asdplan::EvalError> {
        self.1 += out.len() as u64;
        self.0.evaluate(cps, out)
    }
}

#[test]
fn islands_migrate_and_restart_and_the_best_never_rises() {
    let s = small();
    let set = settings("qpso", Scheme::Asd { per_annulus: 1 }, 4000);
    let r = run(&s, &set);
    let st = r.search.as_ref().unwrap();
    // 3 islands of 20 run 6 iterations an epoch: 7 generations, then a restart each.
    assert!(st.restarts >= 3, "{st:?}");
    assert!(st.migrations >= 3, "{st:?}");
    let b = r.best_curve();
    assert!(b.windows(2).all(|w| w[1] <= w[0]), "{b:?}");
    assert!(r.best.feasible(), "{:?}", r.best);
    // Without restarts the islands end with their schedules, far inside the budget.
    let once = SearchSettings {
        restarts: false,
        polish: false,
        ..set.clone()
    };
    let r1 = run(&s, &once);
    assert_eq!(r1.evaluations, 3 * 20 * 7);
    assert_eq!(r1.search.unwrap().restarts, 0);
}

#[test]
fn a_search_does_not_depend_on_the_number_of_threads() {
    let s = small();
    for algo in ["ga", "qpso"] {
        let mut set = settings(algo, Scheme::Fs, 20_000);
        set.base.population = 400;
        let in_pool = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(&s, &set))
        };
        let (one, four) = (in_pool(1), in_pool(4));
        assert_eq!(one.best_genes, four.best_genes, "{algo}");
        assert_eq!(one.best_curve(), four.best_curve(), "{algo}");
        assert_eq!(one.evaluations, four.evaluations, "{algo}");
    }
}

#[test]
fn one_island_without_restarts_or_polish_is_the_papers_run() {
    let s = small();
    for algo in ["ga", "qpso"] {
        let mut set = settings(algo, Scheme::Asd { per_annulus: 2 }, 0);
        set.islands = 1;
        set.restarts = false;
        set.polish = false;
        set.base.iterations = 15;
        set.budget = (set.base.population * 16) as u64;
        let a = run(&s, &set);
        let b = plan(&s, &set.base, &mut CpuEvaluator::new(&s), &mut NoObserver).unwrap();
        assert_eq!(a.best_genes, b.best_genes, "{algo}");
        assert_eq!(a.best_curve(), b.best_curve(), "{algo}");
        assert_eq!(a.evaluations, b.evaluations, "{algo}");
    }
}

#[test]
fn the_polish_reaches_the_analytic_optimum_in_a_uniform_current() {
    // A uniform current and no obstacles: the straight line is optimal, with time
    // l / (c_par + sqrt(V^2 - c_perp^2)) (MODEL.md §4). CC fixes each point's distance, so
    // the optimum's genes are unique: every bearing the goal's.
    let mut s = open_scenario(4);
    s.path.knots = 200;
    s.current.background_mps = [0.8, -0.6];
    let (dx, dy) = (s.goal[0] - s.start[0], s.goal[1] - s.start[1]);
    let len = dx.hypot(dy);
    let (ux, uy) = (dx / len, dy / len);
    let [cx, cy] = s.current.background_mps;
    let c_par = cx * ux + cy * uy;
    let c_perp = cx * uy - cy * ux;
    let optimum = s.straight_distance_m() / (c_par + (25.0 - c_perp * c_perp).sqrt());
    let straight = CpuEvaluator::new(&s).trace(&straight_control_points(&s));
    assert!((straight.evaluation.cost_s - optimum).abs() <= 1e-9 * optimum);
    // Two generations of the islands only: the polish has to do the rest.
    let mut set = settings("qpso", Scheme::Cc, 2000);
    set.polish_share = 0.94;
    let mut seen: Vec<IterationRecord> = Vec::new();
    let mut watch = |r: &IterationRecord| {
        seen.push(*r);
        std::ops::ControlFlow::Continue(())
    };
    let r = search(&s, &set, &mut CpuEvaluator::new(&s), &mut watch).unwrap();
    let before = r.search.as_ref().unwrap().before_polish_s.unwrap();
    assert!(
        before > optimum * (1.0 + 1e-5),
        "the islands alone got {before}"
    );
    let rel = (r.best.cost_s - optimum) / optimum;
    assert!(
        (0.0..1e-6).contains(&rel),
        "{} vs {optimum}: {rel:e}",
        r.best.cost_s
    );
    assert_eq!(seen.len(), r.history.len());
}

#[test]
fn a_seed_enters_the_first_population() {
    // The seed is the best path there is (straight, no current); one generation of a tiny
    // population cannot find it by chance.
    let mut s = open_scenario(4);
    s.path.knots = 100;
    let mut set = settings("ga", Scheme::Fs, 40);
    set.islands = 2;
    set.polish = false;
    set.seeds = vec![straight_control_points(&s)];
    let r = run(&s, &set);
    assert_eq!(r.evaluations, 40);
    let t0 = s.straight_distance_m() / s.speed_mps;
    assert!(
        (r.best.cost_s - t0).abs() <= 1e-9 * t0,
        "{} vs {t0}",
        r.best.cost_s
    );
}

#[test]
fn epochs_are_polished_and_the_end_polish_takes_several_candidates() {
    // Eight genes: a refine is worth 960 evaluations at least, so the end's 20 % of 12,000
    // takes two candidates (of the four asked for) and no more.
    let s = small();
    let least = refine_minimum(8);
    for algo in ["ga", "qpso"] {
        let set = settings(algo, Scheme::Asd { per_annulus: 1 }, 12_000);
        let r = run(&s, &set);
        let st = r.search.as_ref().unwrap();
        assert!(st.epoch_polish_evaluations > 0, "{algo}: {st:?}");
        assert!(st.polished_candidates > 1, "{algo}: {st:?}");
        let left = set.budget - (r.evaluations - st.polish_evaluations);
        assert!(
            st.polished_candidates as u64 * least <= left,
            "{algo}: {} candidates of {least} in {left}",
            st.polished_candidates
        );
        assert!(
            r.evaluations <= set.budget + 60,
            "{algo}: {}",
            r.evaluations
        );
        // Without the epoch polish and with one candidate, the end polish is the old one:
        // it spends nothing during the islands' share.
        let plain = SearchSettings {
            epoch_polish: 0,
            polish_candidates: 1,
            ..set.clone()
        };
        let p = run(&s, &plain);
        let pst = p.search.as_ref().unwrap();
        assert_eq!(pst.epoch_polish_evaluations, 0, "{algo}");
        assert_eq!(pst.polished_candidates, 1, "{algo}");
        // Each epoch's best polished gives no worse a result here, and is deterministic.
        assert!(
            r.best.cost_s <= p.best.cost_s * (1.0 + 1e-3),
            "{algo}: {} vs {}",
            r.best.cost_s,
            p.best.cost_s
        );
        assert_eq!(run(&s, &set).best_genes, r.best_genes, "{algo}");
    }
}

#[test]
fn a_search_where_nothing_is_feasible_restarts_and_returns_none() {
    // A current twice the vehicle's speed everywhere: no path is feasible, no island ever
    // has a best of its own to refine, and nothing is polished.
    let mut s = small();
    s.current.background_mps = [-10.0, -10.0];
    for algo in ["ga", "qpso"] {
        let set = settings(algo, Scheme::Asd { per_annulus: 1 }, 3000);
        let r = run(&s, &set);
        let st = r.search.as_ref().unwrap();
        assert!(!r.best.cost_s.is_finite(), "{algo}: {:?}", r.best);
        assert!(
            st.restarts >= 6,
            "{algo}: two restarts an island at least: {st:?}"
        );
        assert_eq!(st.polished_candidates, 0, "{algo}");
        assert_eq!(
            st.polish_evaluations + st.epoch_polish_evaluations,
            0,
            "{algo}"
        );
    }
}

#[test]
fn a_small_budget_polishes_the_best_alone() {
    // 200 evaluations left for the end polish, 12 genes: ten steps cost 200, so one
    // candidate, as many as the budget affords, gets them all.
    let s = small();
    let mut set = settings("qpso", Scheme::Asd { per_annulus: 1 }, 1000);
    set.polish_candidates = 8;
    let r = run(&s, &set);
    let st = r.search.as_ref().unwrap();
    assert_eq!(st.polished_candidates, 1, "{st:?}");
    set.budget = 20_000;
    let r = run(&s, &set);
    assert!(r.search.as_ref().unwrap().polished_candidates > 1);
}

#[test]
fn against_an_obstacle_the_cmaes_polish_goes_on_where_lbfgs_stops() {
    use asdplan::model::schemes::Encoding;
    use asdplan::planning::opt::polish::{polish, refine};
    // No current, a disc on the straight line: the best path grazes the disc, where every
    // finite-difference probe into it is infeasible.
    let mut s = open_scenario(6);
    s.path.knots = 80;
    s.obstacles = vec![obstacle([50.0, 50.0], 6.0, 0.0, [0.0, 0.0])];
    let set = PlanSettings {
        algorithm: Algorithm::by_name("ga").unwrap(),
        scheme: Scheme::Asd { per_annulus: 1 },
        population: 40,
        iterations: 20,
        seed: 3,
        ..PlanSettings::default()
    };
    let mut ev = CpuEvaluator::new(&s);
    let start = plan(&s, &set, &mut ev, &mut NoObserver).unwrap();
    assert!(start.best.feasible());
    let enc = Encoding::new(&s, set.scheme).unwrap();
    let budget = 4000;
    let lbfgs = polish(
        &enc,
        &mut ev,
        &start.best_genes,
        start.best,
        budget,
        &mut |_, _| std::ops::ControlFlow::Continue(()),
    )
    .unwrap();
    let mut refined = || {
        refine(
            &enc,
            &mut ev,
            &start.best_genes,
            start.best,
            budget,
            11,
            &mut |_, _| std::ops::ControlFlow::Continue(()),
        )
        .unwrap()
    };
    let both = refined();
    assert!(lbfgs.evaluations <= budget && both.evaluations <= budget);
    assert!(both.best.feasible());
    let (a, b) = (lbfgs.best.cost_s, both.best.cost_s);
    assert!(b < a * (1.0 - 1e-4), "L-BFGS alone {a}, with CMA-ES {b}");
    // Deterministic for its seed.
    let again = refined();
    assert_eq!(again.best.cost_s, b);
    assert_eq!(again.genes, both.genes);
}

#[test]
fn a_search_converges_where_its_best_reached_the_final_value_not_at_its_end() {
    // Before the fix every search reported its last generation, wherever it had converged
    // (four NorKyst plans all said 167), because the end polish always improves a little.
    let s = small();
    let set = settings("qpso", Scheme::Asd { per_annulus: 1 }, 3000);
    let r = run(&s, &set);
    let st = r.search.as_ref().unwrap();
    let (t, h) = (r.convergence_generation, &r.history);
    let last = h.last().unwrap().best_cost_s;
    let tol = set.base.stop_rule.tol * last;
    assert!(h[t].best_cost_s <= last + tol, "{t}: {}", h[t].best_cost_s);
    assert!(
        t == 0 || h[t - 1].best_cost_s > last + tol,
        "{t} is not the first"
    );
    assert_eq!(r.convergence_record().map(|c| c.iteration), Some(t));
    // The figure's axis is the summary's: evaluations for a search, to its total.
    let (unit, curve) = r.progress_curve();
    assert_eq!(unit, asdplan::planning::opt::Progress::Evaluations);
    assert_eq!(curve.last().unwrap()[0], r.evaluations as f64);
    assert!(h.len() > st.generations, "the polish recorded its steps");
}

/// Stops a run at its `at`-th record.
struct StopAt(usize);

impl asdplan::planning::opt::IterationObserver for StopAt {
    fn on_iteration(&mut self, r: &IterationRecord) -> std::ops::ControlFlow<()> {
        if r.iteration >= self.0 {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    }
}

#[test]
fn an_observers_stop_during_the_end_polish_stops_it() {
    // Before, the polish's records ignored the observer's Break and polished on.
    let s = small();
    let set = settings("qpso", Scheme::Asd { per_annulus: 1 }, 3000);
    let whole = run(&s, &set);
    let generations = whole.search.as_ref().unwrap().generations;
    assert!(whole.history.len() > generations + 2, "no polish to stop");
    let mut ev = CpuEvaluator::new(&s);
    let stopped = search(&s, &set, &mut ev, &mut StopAt(generations + 1)).unwrap();
    assert!(stopped.stopped_early);
    assert_eq!(
        stopped.history.len(),
        generations + 2,
        "records past the stop"
    );
    assert!(stopped.evaluations < whole.evaluations);
}
