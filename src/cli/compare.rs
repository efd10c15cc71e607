//! `asdplan compare`: every scheme for every optimizer on one scenario, the paper's figure
//! pairs (the comparison itself is `asdplan::studies::compare`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use asdplan::model::scenario::ScenarioId;
use asdplan::output;
use asdplan::planning::opt::Algorithm;

use super::args::{ReferenceArg, ReferenceArgs, RunArgs, SchemeArg};
use super::settings::{check_schemes, load};
use super::{baseline_or_warn, emit, levelset_or_warn, make_evaluator};

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
    /// Print compare.json instead of the table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub refs: ReferenceArgs,
}

pub fn run(a: CompareArgs) -> Result<()> {
    let scenario = load(&a.scenario)?;
    // --no-baseline skips every reference, the level set too (as in `plan`).
    let reference = if a.refs.no_baseline {
        ReferenceArg::None
    } else {
        a.refs.reference.resolved(&scenario)
    };
    // Every setting is checked before anything is written.
    let algorithms = a.run.algorithms(&Algorithm::paper_names(), false)?;
    let base = a
        .run
        .settings(algorithms[0].clone(), SchemeArg::Asd, false)?;
    let schemes: Vec<_> = SchemeArg::ALL
        .iter()
        .map(|&s| a.run.planner.scheme(s))
        .collect();
    check_schemes(&scenario, &a.scenario, &schemes)?;
    if a.refs.levelset.given() && reference != ReferenceArg::Levelset {
        anyhow::bail!(
            "--resolution and --max-time are the level set's: give them with --reference levelset"
        );
    }
    let wanted = reference != ReferenceArg::None;
    let graph = a.refs.graph.for_study(&scenario, wanted)?;
    let levelset_settings = a.refs.levelset.settings(a.run.backend());
    if reference == ReferenceArg::Levelset {
        levelset_settings
            .validate(&scenario)
            .map_err(|e| anyhow::anyhow!("--{e}"))?;
    }
    let out = a.run.out_dir("compare")?;
    let mut ev = make_evaluator(a.run.backend(), &scenario)?;
    let baseline = graph
        .as_ref()
        .and_then(|g| baseline_or_warn(g, &scenario, a.run.quiet))
        .map(|(b, _)| b);
    let mut cmp = asdplan::studies::compare::compare(
        &scenario,
        &base,
        &algorithms,
        &schemes,
        ev.as_mut(),
        baseline,
    )?;
    if reference == ReferenceArg::Levelset {
        let exact = levelset_or_warn(&levelset_settings, &scenario, a.run.quiet)?;
        cmp.levelset = exact.map(|x| x.optimum());
    }
    let files = cmp.artifacts(&scenario, ScenarioId::of(&scenario));
    let written = output::write_listed(out, &files)?;
    if a.json {
        return emit(None, &output::json_text(&cmp.file(&scenario)));
    }
    emit(None, &format!("{}wrote {written}\n", cmp.table()))
}
