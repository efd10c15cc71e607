//! `asdplan eval`: cost given paths (MODEL.md §14).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use asdplan::Evaluation;
use asdplan::evaluation::ensemble::{EnsembleObjective, ensemble_evaluator};
use asdplan::evaluation::wire::{EvalOutput, EvalResult, read_scenario_paths};

use super::args::BackendArg;
use super::plan::{ObjectiveArg, parse_objective};
use super::{emit, make_evaluator, settings::load_any};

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
    /// As `plan --objective`; `eval` costs by the time (`time`, the default), or on an
    /// ensemble (MODEL.md §20) by `mean` (the default there), `worst`, `pQ` (the
    /// ceil(Q M / 100)-th smallest) or `cvarQ` (the mean of the ceil((100 - Q) M / 100)
    /// largest), Q in 1..99.
    #[arg(long, value_parser = parse_objective, value_name = "OBJECTIVE")]
    pub objective: Option<ObjectiveArg>,
}

pub fn run(a: EvalArgs) -> Result<()> {
    let scenario = load_any(&a.scenario)?;
    ObjectiveArg::check(a.objective, &scenario)?;
    if let Some(o @ (ObjectiveArg::Energy | ObjectiveArg::Pareto)) = a.objective {
        anyhow::bail!(
            "--objective {}: eval costs paths by their time (MODEL.md §14), with their energy \
             where the scenario has [vehicle.power]; the objective is plan's",
            o.name()
        );
    }
    let m = scenario.path.control_points;
    let dims = scenario.dims();
    let cps = read_scenario_paths(&a.paths, &scenario)?;
    let mut out = vec![Evaluation::UNEVALUATED; cps.len() / (dims * m)];
    let objective = match a.objective {
        Some(ObjectiveArg::Ensemble(o)) => o,
        _ => EnsembleObjective::Mean,
    };
    // An ensemble's evaluator as plans use it: every member in one GPU dispatch.
    let output = match ensemble_evaluator(a.backend.lib(), &scenario, objective)? {
        Some(mut ev) => {
            asdplan::Evaluator::evaluate(&mut ev, &cps, &mut out)?;
            let results = (out.iter().enumerate())
                .map(|(i, e)| EvalResult::of_members(e, ev.members(i)))
                .collect();
            EvalOutput { results }
        }
        None => {
            let mut ev = make_evaluator(a.backend.lib(), &scenario)?;
            ev.evaluate(&cps, &mut out)?;
            EvalOutput::new(&out)
        }
    };
    emit(a.out.as_deref(), &asdplan::output::json_text(&output))
}
