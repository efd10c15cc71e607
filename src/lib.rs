//! asdplan: time-optimal AUV path planning through Lamb-vortex currents around uncertain
//! obstacles, after "Optimal Path Planning based on Annular Space Decomposition for AUVs
//! Operating in a Variable Environment", read through `MODEL.md`.
//!
//! Layers, bottom up:
//! - data: [`scenario`] (files in, validated data out), [`field`] (the current: the
//!   scenario's [`field::CurrentSource`] and the [`field::CurrentField`] every CPU consumer
//!   evaluates; gridded NetCDF currents in `field::netcdf` and `field::grid`, MODEL.md §15),
//!   [`geo`] (the lon/lat projection), [`spline`] (paths from control points);
//! - evaluation: [`evaluate`] (the [`evaluate::Evaluator`] trait and the MODEL.md §14
//!   files), [`cpu`] (the f64 reference, stage by stage, and `cpu::shader`, the shader's
//!   f32 port), [`gpu`] (the WGSL evaluator, by concern), [`backend`] (which of the two runs);
//! - search: [`schemes`] (FS/CC/ASD gene encodings), [`opt`] (the driver, GA, QPSO and the
//!   optimizer registry, checked by [`setting`]), [`graph`] (the deterministic near-optimal
//!   baseline every result is measured against);
//! - studies and outputs: [`montecarlo`] (Tables I–II, study.json, shards), [`compare`] (the
//!   paper's figure pairs), [`report`] (result files), [`output`] (every file a run writes,
//!   as artifacts written atomically), [`plot`] (figures), [`generate`] (random scenarios),
//!   [`bench`](mod@bench);
//! - missions: [`mission`] (flying a plan in the truth, what a re-plan observes, MODEL.md
//!   §16), [`export`] (GeoJSON, GPX, ROS, MOOS-IvP, CSV).
//!
//! The `asdplan` binary is a thin layer on top. The README's layout section maps every
//! MODEL.md formula to its CPU function and its WGSL function.

pub mod backend;
pub mod bench;
pub mod compare;
pub mod cpu;
pub mod evaluate;
pub mod export;
pub mod field;
pub mod generate;
pub mod geo;
pub mod gpu;
pub mod graph;
pub mod lbfgs;
pub mod mission;
pub mod montecarlo;
pub mod opt;
pub mod output;
pub mod planner;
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
pub use planner::{PlanOptions, PlanResult, PlannerError, plan};
pub use scenario::{Scenario, ScenarioError};
