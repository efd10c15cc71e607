//! The `asdplan` command line, in ripgrep's layers: [`args`] holds the raw clap flags (the
//! ones several commands share are one flattened struct), [`settings`] makes them into the
//! library's checked settings, and each command is one module that calls the library and
//! prints. No model logic lives here.

mod args;
mod bench;
mod compare;
mod current;
mod eval;
mod export;
mod generate;
mod grid_info;
mod mission;
mod montecarlo;
mod plan;
mod settings;

use std::io::Write;
use std::path::Path;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand};

use asdplan::evaluation::backend::Backend;
use asdplan::output::write_atomic;
use asdplan::planning::Observer;
use asdplan::planning::graph::{Baseline, GraphSettings, Reference};
use asdplan::{Evaluator, Scenario};

#[derive(Parser, Debug)]
#[command(
    name = "asdplan",
    version,
    about = "Time-optimal AUV path planning: GA, QPSO or CMA-ES over the FS, CC, ASD or open schemes, against a graph baseline"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Cost given paths (Cartesian control points in cells) on a scenario (MODEL.md §14).
    Eval(eval::EvalArgs),
    /// Write a scenario file with randomly placed vortices.
    Generate(generate::GenerateArgs),
    /// Plan a path: GA, QPSO or CMA-ES over the FS, CC, ASD or open scheme, or the graph baseline alone.
    #[command(after_help = "Examples:\n  \
        asdplan plan scenarios/paper-fixed.toml --out runs/fixed        the default search, files in runs/fixed\n  \
        asdplan plan scenarios/paper-fixed.toml --preset paper --out runs/paper   the paper's GA-ASD run\n  \
        asdplan plan scenarios/double-gyre.toml --reference levelset    the gap to the level set's T*\n  \
        asdplan plan scenarios/paper-fixed.toml --algo graph            the graph baseline alone\n\n\
        Without --out nothing is written: the summary is printed (--json: result.json's content).")]
    Plan(plan::PlanArgs),
    /// Measure evaluator throughput on random ASD populations.
    Bench(bench::BenchArgs),
    /// List the GPU adapters and the one `--backend auto` would pick.
    Devices,
    /// Monte Carlo study: many seeded runs per algorithm and scheme (Tables I–II).
    Montecarlo(montecarlo::MonteCarloArgs),
    /// Merge the runs.jsonl of several study folders (shards) into one summary.
    MontecarloMerge(montecarlo::MergeArgs),
    /// Run FS, CC and ASD for GA and for QPSO and draw the paper's figure pairs.
    Compare(compare::CompareArgs),
    /// Plan on a forecast, fly it in the truth, re-plan as obstacles move (MODEL.md §16).
    Mission(mission::MissionArgs),
    /// Export a plan's path or a mission's track (GeoJSON, GPX, ROS, MOOS-IvP, CSV).
    Export(export::ExportArgs),
    /// The scenario's current at given points and times (cells, seconds): m/s east and north.
    Current(current::CurrentArgs),
    /// Describe a NetCDF current file: variables, axes, extent, times, land, peak speed.
    GridInfo(grid_info::GridInfoArgs),
    /// Print a shell completion script (e.g. `asdplan completions bash > ~/.local/share/bash-completion/completions/asdplan`).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Eval(a) => eval::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Devices => bench::devices(),
        Command::Montecarlo(a) => montecarlo::run(a),
        Command::MontecarloMerge(a) => montecarlo::merge(a),
        Command::Compare(a) => compare::run(a),
        Command::GridInfo(a) => grid_info::run(a),
        Command::Current(a) => current::run(a),
        Command::Mission(a) => mission::run(a),
        Command::Export(a) => export::run(a),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut text = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "asdplan", &mut text);
            emit(None, &String::from_utf8_lossy(&text))
        }
    }
}

/// `plan` ran and found no feasible path (exit code 3, not 2: the input was fine, and the
/// result, where there is one, has been printed and written).
#[derive(Debug, thiserror::Error)]
#[error("no feasible path: {0}")]
pub struct NoFeasiblePath(pub String);

fn make_evaluator(backend: Backend, scenario: &Scenario) -> Result<Box<dyn Evaluator>> {
    asdplan::evaluation::backend::make_evaluator(backend, scenario)
        .with_context(|| format!("--backend {}", backend.name()))
}

/// Writes to `--out` atomically, or to stdout.
fn emit(out: Option<&Path>, text: &str) -> Result<()> {
    match out {
        Some(p) => Ok(write_atomic(p, text.as_bytes())?),
        None => {
            let mut so = std::io::stdout().lock();
            so.write_all(text.as_bytes())?;
            so.flush()?;
            Ok(())
        }
    }
}

/// A progress bar on stderr of `len` steps named `what`; hidden with `--quiet`.
fn progress(len: u64, quiet: bool, what: &str) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    // The template is a constant of ours; should it ever not parse, the bar keeps its
    // default style.
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} {what}, {{elapsed}} elapsed, ETA {{eta}}  {{msg}}"
    )) {
        b.set_style(style);
    }
    b
}

/// The library's [`Observer`] on stderr: a spinner for a stage of unknown length (the graph
/// baseline), a bar for the search (both hidden with `--quiet`), and warnings, always.
pub(crate) struct Progress {
    quiet: bool,
    bar: Option<indicatif::ProgressBar>,
    /// How the preset's choice is said before the search (`plan`'s summary line).
    describe_choice: Option<DescribeChoice>,
}

type DescribeChoice = Box<dyn Fn(&asdplan::planning::Choice) -> String>;

impl Progress {
    pub(crate) fn new(quiet: bool) -> Progress {
        Progress {
            quiet,
            bar: None,
            describe_choice: None,
        }
    }

    /// Says the preset's choice as `describe` words it, before the search runs.
    pub(crate) fn saying_the_choice(
        mut self,
        describe: impl Fn(&asdplan::planning::Choice) -> String + 'static,
    ) -> Progress {
        self.describe_choice = Some(Box::new(describe));
        self
    }

    /// A line on stderr, above any bar; none with `--quiet`.
    fn say(&mut self, line: &str) {
        if self.quiet || line.is_empty() {
            return;
        }
        let line = format!("asdplan: {}", line.trim_end());
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }

    fn clear(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn stage(&mut self, what: &str) {
        self.clear();
        if self.quiet {
            return;
        }
        let b =
            indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
        if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} {msg}, {elapsed}") {
            b.set_style(style);
        }
        b.set_message(what.to_string());
        b.enable_steady_tick(std::time::Duration::from_millis(200));
        self.bar = Some(b);
    }

    fn start(&mut self, steps: u64, unit: &str) {
        self.clear();
        self.bar = Some(progress(steps, self.quiet, unit));
    }

    fn progress(&mut self, position: u64, best_cost_s: f64) -> std::ops::ControlFlow<()> {
        if let Some(b) = &self.bar {
            b.set_position(position);
            if best_cost_s.is_finite() {
                b.set_message(format!("best {best_cost_s:.1} s"));
            }
        }
        std::ops::ControlFlow::Continue(())
    }

    fn finish(&mut self) {
        self.clear();
    }

    fn chose(&mut self, choice: &asdplan::planning::Choice) {
        if let Some(describe) = &self.describe_choice {
            let line = describe(choice);
            self.say(&line);
        }
    }

    fn note(&mut self, line: &str) {
        self.say(line);
    }

    fn warning(&mut self, message: &str) {
        let line = format!("asdplan: warning: {message}");
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }
}

/// The baseline a planner's gap is measured against, or `None` with a warning on stderr.
fn baseline_or_warn(
    settings: &GraphSettings,
    scenario: &Scenario,
    quiet: bool,
) -> Option<(Baseline, Reference)> {
    let mut observer = Progress::new(quiet);
    let b = asdplan::planning::baseline(scenario, settings, &mut observer);
    observer.finish();
    b
}

/// The level set's answer as a gap's reference (`--reference levelset`), with a spinner; `None`,
/// with a warning, where no front reaches the goal. Any other failure is an error of the flag.
fn levelset_or_warn(
    settings: &asdplan::planning::levelset::LevelSetSettings,
    scenario: &Scenario,
    quiet: bool,
) -> anyhow::Result<Option<asdplan::planning::levelset::Exact>> {
    let mut spinner = Progress::new(quiet);
    spinner.stage("level set (the exact reference, MODEL.md §18)");
    let exact = asdplan::planning::levelset::solve(scenario, settings);
    spinner.finish();
    match exact {
        Ok(x) => Ok(Some(x)),
        Err(e) if e.is_unreachable() => {
            spinner.warning(&format!("{e}; no gap to T* is reported"));
            Ok(None)
        }
        Err(e) => Err(anyhow::anyhow!("--reference levelset: {e}")),
    }
}
