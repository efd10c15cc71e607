//! asdplan: time-optimal AUV path planning through ocean currents around uncertain
//! obstacles, after "Optimal Path Planning based on Annular Space Decomposition for AUVs
//! Operating in a Variable Environment"; `docs/MODEL.md` states every formula it computes.
//!
//! The folders are the layers, each using only those above it in this list:
//! - [`model`]: what a problem is (scenario files, the current, splines, gene schemes);
//! - [`evaluation`]: what a path costs, the [`Evaluator`] trait with its CPU reference
//!   ([`evaluation::cpu`]) and WGSL ([`evaluation::gpu`]) backends;
//! - [`planning`]: finding paths ([`plan`], the optimizers in [`planning::opt`], the graph
//!   baseline in [`planning::graph`], missions in [`planning::mission`]);
//! - [`output`]: the files a run writes (results, figures, exports), written atomically;
//! - [`studies`]: Monte Carlo tables, the paper's comparisons, generated scenarios, benches.
//!
//! The `asdplan` binary (`src/cli/`) is a thin layer on top: flags into options, one call,
//! and what it prints. The library itself prints nothing; see [`planning::Observer`].

pub mod evaluation;
pub mod model;
pub mod output;
pub mod planning;
pub mod simd;
pub mod studies;

pub use evaluation::cpu::CpuEvaluator;
pub use evaluation::{EvalError, Evaluation, Evaluator, Failure};
pub use model::scenario::{Scenario, ScenarioError};
pub use planning::mission;
pub use planning::{PlanOptions, PlanResult, PlannerError, plan};

// The helpers the tests and benches share are not part of the API: one file, included by
// the unit tests here and by `tests/` and `benches/` alike, written against `asdplan::`.
#[cfg(test)]
extern crate self as asdplan;
#[cfg(test)]
#[path = "../tests/common/testkit.rs"]
mod testkit;
