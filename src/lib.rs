//! asdplan: time-optimal AUV path planning through Lamb-vortex currents around uncertain
//! obstacles, after "Optimal Path Planning based on Annular Space Decomposition for AUVs
//! Operating in a Variable Environment", read through `MODEL.md`.
//!
//! Layers, bottom up: [`scenario`] (files in, validated data out), [`field`] (currents),
//! [`spline`] (paths from control points), [`evaluate`] (the [`evaluate::Evaluator`] trait),
//! [`cpu`] (the f64 reference evaluator) and [`gpu`] (its f32 WGSL mirror), [`backend`]
//! (which of the two runs), [`schemes`] (FS/CC/ASD gene encodings), [`opt`] (GA and QPSO,
//! their [`setting`] checks), [`graph`] (the deterministic near-optimal baseline every result
//! is measured against), [`montecarlo`] (studies), [`report`], [`output`] and [`plot`]
//! (files and figures), [`generate`] (random scenarios), [`bench`](mod@bench).
//! The `asdplan` binary is a thin layer on top.

pub mod backend;
pub mod bench;
pub mod compare;
pub mod cpu;
pub mod evaluate;
pub mod field;
pub mod generate;
pub mod gpu;
pub mod graph;
pub mod montecarlo;
pub mod opt;
pub mod output;
pub mod plot;
pub mod report;
pub mod scenario;
pub mod schemes;
pub mod setting;
pub mod spline;
#[doc(hidden)]
pub mod testkit;

pub use cpu::CpuEvaluator;
pub use evaluate::{EvalError, Evaluation, Evaluator, Failure};
pub use scenario::{Scenario, ScenarioError};
