//! `asdplan montecarlo` (a study: Tables I–II) and `asdplan montecarlo-merge` (its shards
//! put back together). The study's bookkeeping is the library's (`asdplan::studies::montecarlo`);
//! this module reads flags and prints.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use clap::Args;

use asdplan::Scenario;
use asdplan::model::scenario::ScenarioId;
use asdplan::output::report::{GraphResultFile, LevelSetResultFile};
use asdplan::output::{self, Artifact};
use asdplan::planning::graph::Reference;
use asdplan::planning::levelset::{LevelSetSettings, Optimum};
use asdplan::studies::montecarlo::{
    self, BASELINE_FILE, LEVELSET_FILE, LevelSetRecord, RUNS_FILE, References, RunLog, SPEC_FILE,
    Shard, Study, StudySpec, SummaryRow, read_baseline, read_levelset,
};

use super::args::{ReferenceArg, ReferenceArgs, RunArgs, SchemeArg, algorithm_names};
use super::settings::{check_schemes, load_any};
use super::{baseline_or_warn, emit, levelset_or_warn, make_evaluator, progress};

#[derive(Args, Debug)]
pub struct MonteCarloArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Runs per optimizer and scheme (seeds seed, seed + 1, ...).
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Optimizers of the registry, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "ga,qpso", value_parser = algorithm_names())]
    pub algos: Vec<String>,
    /// Control-point schemes, comma separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "fs,cc,asd")]
    pub schemes: Vec<SchemeArg>,
    #[command(flatten)]
    pub run: RunArgs,
    /// Runs advanced in lockstep per evaluation (default: 10 on the CPU, all on a GPU).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Run only jobs k with k % n == i (`i/n`), for a cluster job array.
    #[arg(long)]
    pub shard: Option<String>,
    /// Continue a study in --out, skipping the runs already in runs.jsonl.
    #[arg(long)]
    pub resume: bool,
    /// On an ensemble (MODEL.md §20): the runs minimise the members' mean arrival, and each
    /// run's best path is flown in every member in turn (`members_s` in runs.jsonl,
    /// members.csv, and the summary's lines per member).
    #[arg(long)]
    pub over_members: bool,
    #[command(flatten)]
    pub refs: ReferenceArgs,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Study folders, each with a runs.jsonl.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Folder for the merged study.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(a: MonteCarloArgs) -> Result<()> {
    let command_started = std::time::Instant::now();
    let scenario = load_any(&a.scenario)?;
    match (&scenario.current.members, a.over_members) {
        (Some(m), false) => bail!(
            "{}: an ensemble of {} members: a study on it flies every run in each member; \
             pass --over-members (MODEL.md §20)",
            a.scenario.display(),
            m.len()
        ),
        (None, true) => bail!(
            "--over-members: {} is not an ensemble (current.grid.members or a member \
             dimension, MODEL.md §20)",
            a.scenario.display()
        ),
        _ => {}
    }
    // --no-baseline skips every reference, the level set too (as in `plan`).
    // On an ensemble the references would be the mean current's times, not the members'
    // objective: no gap is measured.
    let reference = if a.refs.no_baseline || scenario.current.members.is_some() {
        ReferenceArg::None
    } else {
        a.refs.reference.resolved(&scenario)
    };
    // Every setting is checked before anything is written.
    let study = study_of(&a, &scenario)?;
    if a.refs.levelset.given() && reference != ReferenceArg::Levelset {
        bail!(
            "--resolution and --max-time are the level set's: give them with --reference levelset"
        );
    }
    let wanted = reference != ReferenceArg::None;
    let graph = a.refs.graph.for_study(&scenario, wanted)?;
    let levelset = (reference == ReferenceArg::Levelset)
        .then(|| {
            let s = a.refs.levelset.settings(a.run.backend());
            s.validate(&scenario).map(|()| s)
        })
        .transpose()
        .map_err(|e| anyhow::anyhow!("--{e}"))?;
    let out = a.run.out_dir("montecarlo")?;
    output::create_dir(out)?;
    let log_path = out.join(RUNS_FILE);
    let done = montecarlo::read_runs(&log_path)?;
    if !done.is_empty() && !a.resume {
        bail!(
            "{}: holds {} finished run{}; pass --resume to continue this study, or choose another --out",
            log_path.display(),
            done.len(),
            if done.len() == 1 { "" } else { "s" }
        );
    }
    // What every run of the study shares: a resumed study must continue with the same.
    let spec = StudySpec::of(&study, &scenario)?;
    let spec = if a.resume { spec.resume(out)? } else { spec };
    output::write_all(out, &[spec.artifact()])?;
    let baseline = match &graph {
        Some(g) => study_baseline(g, &scenario, out, a.resume, a.run.quiet)?,
        None => None,
    };
    let optimum = match &levelset {
        Some(l) => study_levelset(l, &scenario, out, a.resume, a.run.quiet)?,
        None => None,
    };
    let jobs = study.jobs();
    let mut ev = make_evaluator(a.run.backend(), &scenario)?;
    let batch = a.batch.unwrap_or(if ev.backend() == "gpu" {
        a.runs.max(1)
    } else {
        10
    });
    let already = jobs.len() - montecarlo::pending(&jobs, &done).len();
    let bar = progress(jobs.len() as u64, a.run.quiet, "runs");
    bar.set_position(already as u64);
    let mut log = RunLog::open(&log_path)?;
    let started = std::time::Instant::now();
    montecarlo::run_study(&scenario, &jobs, &done, ev.as_mut(), batch, &mut |r| {
        log.append(&r)?;
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let runs_s = started.elapsed().as_secs_f64();
    let all = montecarlo::read_runs(&log_path)?;
    let references = References {
        graph: baseline,
        levelset: optimum,
    };
    let (rows, files) = montecarlo::summary_artifacts(&scenario.name, &all, &references);
    output::write_all(out, &files)?;
    let mut names = vec![Artifact::new(RUNS_FILE, ""), Artifact::new(SPEC_FILE, "")];
    names.extend(baseline.is_some().then(|| Artifact::new(BASELINE_FILE, "")));
    names.extend(optimum.is_some().then(|| Artifact::new(LEVELSET_FILE, "")));
    names.extend(files);
    let mut text = format!(
        "{} runs on {} ({}), {:.1} s wall in all (the runs' {:.1} s, the references and the \
         files included); wrote {}\n",
        jobs.len() - already,
        scenario.name,
        ev.describe(),
        command_started.elapsed().as_secs_f64(),
        runs_s,
        output::describe(out, &names)
    );
    text += &references_text(&references, &rows);
    text += &montecarlo::summary_text(&rows);
    text += &montecarlo::members_text(&montecarlo::member_rows(&all));
    emit(None, &text)
}

/// The lines of the summary that report the references (the graph baseline, the level
/// set's `T*`), with a warning on standard error for runs that beat `T*` beyond its
/// error estimate.
fn references_text(refs: &References, rows: &[SummaryRow]) -> String {
    let mut text = String::new();
    if let Some(b) = &refs.graph {
        text += &format!(
            "graph baseline: refined {:.1} s, spline family {} ({BASELINE_FILE})\n",
            b.refined_time_s,
            b.spline_family_time_s
                .map_or("infeasible".into(), |f| format!("{f:.1} s"))
        );
    }
    if let Some(l) = &refs.levelset {
        text += &format!(
            "level set: T* {:.1} s{} ({LEVELSET_FILE})\n",
            l.t_star_s,
            l.error_estimate_s
                .map_or(String::new(), |e| format!(", known to +-{e:.1} s"))
        );
        let below: usize = rows.iter().filter_map(|r| r.below_levelset_runs).sum();
        if below > 0 {
            eprintln!(
                "asdplan: warning: {below} run{} beat the level set's T* by more than its error \
                 estimate: a defect of the planner or of the level set; please report it with \
                 this scenario (the runs are in {RUNS_FILE})",
                if below == 1 { "" } else { "s" }
            );
        }
    }
    text
}

/// The study the flags ask for, its schemes checked against the scenario.
fn study_of(a: &MonteCarloArgs, scenario: &asdplan::Scenario) -> Result<Study> {
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::WHOLE,
    };
    let algorithms = a.run.algorithms(&a.algos, true)?;
    let base = a
        .run
        .settings(a.run.planner.algorithm("ga")?, SchemeArg::Asd, true)?;
    let study = Study {
        algorithms,
        schemes: a.schemes.iter().map(|&s| a.run.planner.scheme(s)).collect(),
        runs: a.runs,
        seed0: a.run.seed,
        base,
        shard,
    };
    check_schemes(scenario, &a.scenario, &study.schemes)?;
    Ok(study)
}

/// A study's baseline: the one in `out` when resuming, else computed and saved there
/// (`None`, with a warning, when there is none to be had).
fn study_baseline(
    settings: &asdplan::planning::graph::GraphSettings,
    scenario: &Scenario,
    out: &Path,
    resume: bool,
    quiet: bool,
) -> Result<Option<Reference>> {
    if resume && let Some(r) = read_baseline(out)? {
        return Ok(Some(r));
    }
    let Some((b, r)) = baseline_or_warn(settings, scenario, quiet) else {
        return Ok(None);
    };
    let file = GraphResultFile::new(scenario, ScenarioId::of(scenario), &b);
    output::write_all(out, &[Artifact::json(BASELINE_FILE, &file)])?;
    Ok(Some(r))
}

/// A study's `T*`: the one in `out` when resuming (solved at the resolution asked for now),
/// else solved and saved there (`None`, with a warning, when no front reaches the goal).
fn study_levelset(
    settings: &LevelSetSettings,
    scenario: &Scenario,
    out: &Path,
    resume: bool,
    quiet: bool,
) -> Result<Option<Optimum>> {
    let asked = settings.resolution(scenario);
    if resume
        && let Some(LevelSetRecord {
            optimum,
            resolution_cells,
        }) = read_levelset(out)?
    {
        if resolution_cells != asked {
            bail!(
                "{}: T* was solved at {resolution_cells} cells, this run asks for {asked}; \
                 resume with --resolution {resolution_cells}, or choose another --out",
                out.join(LEVELSET_FILE).display()
            );
        }
        return Ok(Some(optimum));
    }
    let Some(x) = levelset_or_warn(settings, scenario, quiet)? else {
        return Ok(None);
    };
    let file = LevelSetResultFile::new(scenario, ScenarioId::of(scenario), settings, &x);
    output::write_all(out, &[Artifact::json(LEVELSET_FILE, &file)])?;
    Ok(Some(x.optimum()))
}

pub fn merge(a: MergeArgs) -> Result<()> {
    let merged = montecarlo::merge(&a.dirs)?;
    let (rows, files) = merged.artifacts()?;
    output::write_all(&a.out, &files)
        .with_context(|| format!("merging into {}", a.out.display()))?;
    emit(None, &montecarlo::summary_text(&rows))
}
