//! `asdplan eval`: cost given paths (MODEL.md §14).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use asdplan::evaluation::ensemble::{EnsembleEvaluator, EnsembleObjective, member_scenarios};
use asdplan::evaluation::wire::{EvalOutput, EvalResult, read_scenario_paths};
use asdplan::{Evaluation, Scenario};

use super::args::BackendArg;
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
    /// An ensemble's objective over the members' arrival times (MODEL.md §20): `mean`,
    /// `worst`, `pQ` (the ceil(Q M / 100)-th smallest) or `cvarQ` (the mean of the
    /// ceil((100 - Q) M / 100) largest), Q in 1..99; default `mean`. Only for an ensemble.
    #[arg(long, value_name = "OBJECTIVE")]
    pub objective: Option<String>,
}

pub fn run(a: EvalArgs) -> Result<()> {
    let scenario = load_any(&a.scenario)?;
    let m = scenario.path.control_points;
    let dims = scenario.dims();
    let cps = read_scenario_paths(&a.paths, &scenario)?;
    let mut out = vec![Evaluation::UNEVALUATED; cps.len() / (dims * m)];
    let output = match member_scenarios(&scenario) {
        Some(members) => ensemble(&a, &members, &cps, &mut out)?,
        None => {
            if let Some(o) = &a.objective {
                anyhow::bail!(
                    "--objective {o}: the scenario is not an ensemble (current.grid.members, \
                     MODEL.md §20)"
                );
            }
            let mut ev = make_evaluator(a.backend.lib(), &scenario)?;
            ev.evaluate(&cps, &mut out)?;
            EvalOutput::new(&out)
        }
    };
    emit(a.out.as_deref(), &asdplan::output::json_text(&output))
}

/// Every path in every member, combined by `--objective`: each result with `member` and
/// `members_s` (MODEL.md §20).
fn ensemble(
    a: &EvalArgs,
    members: &[Scenario],
    cps: &[f64],
    out: &mut [Evaluation],
) -> Result<EvalOutput> {
    let name = a.objective.as_deref().unwrap_or("mean");
    let Some(objective) = EnsembleObjective::parse(name) else {
        anyhow::bail!(
            "--objective {name}: expected mean, worst, pQ or cvarQ with Q an integer in 1..99"
        );
    };
    let each = members
        .iter()
        .map(|s| make_evaluator(a.backend.lib(), s))
        .collect::<Result<Vec<_>>>()?;
    let mut ev = EnsembleEvaluator::new(each, objective);
    asdplan::Evaluator::evaluate(&mut ev, cps, out)?;
    let results = (out.iter().enumerate())
        .map(|(i, e)| EvalResult::of_members(e, ev.members(i)))
        .collect();
    Ok(EvalOutput { results })
}
