//! `asdplan eval`: cost given paths (MODEL.md §14).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use asdplan::Evaluation;
use asdplan::evaluation::wire::{EvalOutput, read_scenario_paths};

use super::args::BackendArg;
use super::{emit, make_evaluator, settings::load};

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// JSON file `{"paths": [[[x, y], ...], ...]}`, control points in cells (`[x, y, z]`
    /// with z in metres for a 3-D scenario).
    pub paths: PathBuf,
    /// Which evaluator runs the work.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendArg,
    /// Write the results here (atomically) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: EvalArgs) -> Result<()> {
    let scenario = load(&a.scenario)?;
    let m = scenario.path.control_points;
    let dims = scenario.dims();
    let cps = read_scenario_paths(&a.paths, &scenario)?;
    let mut ev = make_evaluator(a.backend.lib(), &scenario)?;
    let mut out = vec![Evaluation::UNEVALUATED; cps.len() / (dims * m)];
    ev.evaluate(&cps, &mut out)?;
    let text = asdplan::output::json_text(&EvalOutput::new(&out));
    emit(a.out.as_deref(), &text)
}
