//! An optimizer added through the registry alone: a random search defined here, in the
//! test, run through `plan` and a Monte Carlo study with no file of the crate touched.

use crate::testkit;

use std::sync::Arc;

use rand_chacha::ChaCha8Rng;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::planning::opt::{
    Algorithm, Custom, NoObserver, PlanSettings, Solver, SolverFactory, plan,
};
use asdplan::studies::montecarlo::{self, Shard, Study, StudySpec};
use testkit::{obstacle, open_scenario};

/// Every generation a fresh uniform population within the scheme's bounds (MODEL.md §7).
struct RandomSearch {
    enc: Encoding,
    rng: ChaCha8Rng,
    genes: Vec<f64>,
}

impl Solver for RandomSearch {
    fn genes(&self) -> &[f64] {
        &self.genes
    }
    fn advance(&mut self, _costs: &[f64], _t: usize, _g: usize) {
        self.enc.random_genes(&mut self.rng, &mut self.genes);
    }
    fn seed(&mut self, index: usize, genes: &[f64]) {
        let n = genes.len();
        self.genes[index * n..(index + 1) * n].copy_from_slice(genes);
    }
}

struct RandomSearchFactory;

impl SolverFactory for RandomSearchFactory {
    fn name(&self) -> &str {
        "random"
    }
    fn build(
        &self,
        enc: Encoding,
        population: usize,
        mut rng: ChaCha8Rng,
    ) -> Box<dyn Solver + Send> {
        let mut genes = vec![0.0; population * enc.genes()];
        enc.random_genes(&mut rng, &mut genes);
        Box::new(RandomSearch { enc, rng, genes })
    }
}

fn random_search() -> Algorithm {
    Algorithm::Custom(Custom(Arc::new(RandomSearchFactory)))
}

fn scenario() -> asdplan::Scenario {
    let mut s = open_scenario(4);
    s.path.knots = 40;
    s.obstacles = vec![obstacle([30.5, 40.5], 3.0, 0.0, [0.0, 0.0])];
    s
}

#[test]
fn a_custom_optimizer_plans_like_the_built_in_ones() {
    let s = scenario();
    let set = PlanSettings {
        algorithm: random_search(),
        population: 20,
        iterations: 15,
        seed: 3,
        ..PlanSettings::default()
    };
    assert_eq!(set.label(), "RANDOM-ASD");
    let r = plan(&s, &set, &mut CpuEvaluator::new(&s), &mut NoObserver).unwrap();
    assert_eq!(r.evaluations, 20 * 16);
    assert_eq!(r.history.len(), 16);
    let b = r.best_curve();
    assert!(b.windows(2).all(|w| w[1] <= w[0]), "{b:?}");
    assert!(r.best.feasible(), "{:?}", r.best);
    // The same seed gives the same result; another seed another.
    let again = plan(&s, &set, &mut CpuEvaluator::new(&s), &mut NoObserver).unwrap();
    assert_eq!(again.best_genes, r.best_genes);
    let other = PlanSettings { seed: 4, ..set };
    let other = plan(&s, &other, &mut CpuEvaluator::new(&s), &mut NoObserver).unwrap();
    assert_ne!(other.best_genes, r.best_genes);
}

#[test]
fn a_custom_optimizer_gets_its_own_table_in_a_study() {
    let s = scenario();
    let base = PlanSettings {
        population: 12,
        iterations: 6,
        stop: true,
        ..PlanSettings::default()
    };
    let study = Study {
        algorithms: vec![random_search(), Algorithm::by_name("ga").unwrap()],
        schemes: vec![Scheme::Cc, Scheme::Asd { per_annulus: 1 }],
        runs: 3,
        seed0: 0,
        base,
        shard: Shard::WHOLE,
    };
    let jobs = study.jobs();
    assert_eq!(jobs.len(), 2 * 2 * 3);
    let mut records = Vec::new();
    let mut ev = CpuEvaluator::new(&s);
    montecarlo::run_study(&s, &jobs, &[], &mut ev, 4, &mut |r| {
        records.push(r);
        Ok(())
    })
    .unwrap();
    assert_eq!(records.len(), 12);
    let rows = montecarlo::summarize(&records, &Default::default());
    let names: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r.algorithm.as_str(), r.scheme.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("ga", "cc"),
            ("ga", "asd"),
            ("random", "cc"),
            ("random", "asd")
        ]
    );
    assert!(rows.iter().all(|r| r.runs == 3));
    let md = montecarlo::summary_md("t", &rows, &Default::default());
    assert!(
        md.contains("## Table I: GA") && md.contains("## Table II: RANDOM"),
        "{md}"
    );
    // It has no serde form, so its study cannot be recorded for --resume.
    let e = StudySpec::of(&study, &s).unwrap_err();
    assert!(e.to_string().contains("`random`"), "{e}");
}
