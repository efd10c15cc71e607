//! The `asdplan` command line: parse flags, call the library, print. No model logic here.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use serde::{Deserialize, Serialize};

use asdplan::bench;
use asdplan::generate::{GenerateSettings, generate};
use asdplan::output::write_atomic;
use asdplan::scenario::RawObstacle;
use asdplan::{Evaluation, Evaluator, Scenario};

#[derive(Parser, Debug)]
#[command(
    name = "asdplan",
    version,
    about = "Time-optimal AUV path planning (ASD, GA, QPSO)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Cost given paths (Cartesian control points in cells) on a scenario (MODEL.md §14).
    Eval(EvalArgs),
    /// Write a scenario file with randomly placed vortices.
    Generate(GenerateArgs),
    /// Plan a path with GA or QPSO over the FS, CC or ASD scheme.
    Plan(PlanArgs),
    /// Measure evaluator throughput on random ASD populations.
    Bench(BenchArgs),
    /// List the GPU adapters and the one `--backend auto` would pick.
    Devices,
    /// Monte Carlo study: many seeded runs per algorithm and scheme (Tables I–II).
    Montecarlo(MonteCarloArgs),
    /// Merge the runs.jsonl of several study folders (shards) into one summary.
    MontecarloMerge(MergeArgs),
    /// Run FS, CC and ASD for GA and for QPSO and draw the paper's figure pairs.
    Compare(CompareArgs),
}

#[derive(Args, Debug)]
pub struct MonteCarloArgs {
    pub scenario: PathBuf,
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    #[arg(long, value_enum, value_delimiter = ',', default_value = "ga,qpso")]
    pub algos: Vec<AlgoArg>,
    #[arg(long, value_enum, value_delimiter = ',', default_value = "fs,cc,asd")]
    pub schemes: Vec<SchemeArg>,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// The stopping rule is on by default here (Section V-D); `--stop false` turns it off.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub stop: bool,
    /// First seed; run r uses seed + r.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Runs advanced in lockstep per evaluation (default: 10 on the CPU, all on a GPU).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Run only jobs k with k % n == i (`i/n`), for a cluster job array.
    #[arg(long)]
    pub shard: Option<String>,
    /// Continue a study in --out, skipping the runs already in runs.jsonl.
    #[arg(long)]
    pub resume: bool,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub quiet: bool,
    /// Skip the graph baseline (baseline.json) and the gap columns.
    #[arg(long)]
    pub no_baseline: bool,
    #[command(flatten)]
    pub graph: GraphArgs,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Study folders, each with a runs.jsonl.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    pub scenario: PathBuf,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub planner: PlannerArgs,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    #[arg(long)]
    pub out: PathBuf,
    /// Skip the graph baseline and the gap column.
    #[arg(long)]
    pub no_baseline: bool,
    #[command(flatten)]
    pub graph: GraphArgs,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlgoArg {
    Ga,
    Qpso,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanAlgoArg {
    Ga,
    Qpso,
    /// The deterministic baseline: lattice A*, continuous refinement, spline-family fit.
    Graph,
}

/// The graph baseline's settings, shared by `plan`, `compare` and `montecarlo`.
#[derive(Args, Debug, Clone)]
pub struct GraphArgs {
    /// Graph baseline: lattice spacing, cells.
    #[arg(long, default_value_t = 0.5)]
    pub spacing: f64,
    /// Graph baseline: lattice neighbours, 8, 16 or 32.
    #[arg(long, default_value_t = 16)]
    pub neighbours: usize,
    /// Graph baseline: straight legs of the refined polyline.
    #[arg(long, default_value_t = 256)]
    pub legs: usize,
    /// Graph baseline: L-BFGS iterations per refinement stage.
    #[arg(long, default_value_t = 200)]
    pub refine_iters: usize,
    /// Graph baseline: refine only the route of `--neighbours` (by default the 8-, 16- and
    /// 32-neighbour routes all go through the coarse levels and the best is kept).
    #[arg(long)]
    pub single_route: bool,
}

impl GraphArgs {
    fn settings(&self) -> Result<asdplan::graph::GraphSettings> {
        let Some(neighbourhood) = asdplan::graph::Neighbourhood::from_count(self.neighbours) else {
            bail!(
                "--neighbours: expected 8, 16 or 32, got {}",
                self.neighbours
            );
        };
        Ok(asdplan::graph::GraphSettings {
            spacing_cells: self.spacing,
            neighbourhood,
            legs: self.legs,
            iterations: self.refine_iters,
            routes: !self.single_route,
        })
    }

    /// The settings, checked against the scenario (errors name the flag).
    fn checked(&self, scenario: &Scenario) -> Result<asdplan::graph::GraphSettings> {
        let settings = self.settings()?;
        settings
            .validate(scenario)
            .map_err(|e| anyhow::anyhow!("--{e}"))?;
        Ok(settings)
    }

    /// The baseline (`plan --algo graph`): its failure is the command's.
    fn baseline(&self, scenario: &Scenario) -> Result<asdplan::graph::Baseline> {
        Ok(asdplan::graph::baseline(
            scenario,
            &self.checked(scenario)?,
        )?)
    }
}

/// The baseline a planner's gap is measured against. A baseline that cannot be found (no
/// lattice route, or no feasible refinement) must not fail the planner's own run: it is a
/// warning, and the gap is left out.
fn baseline_or_warn(
    settings: &asdplan::graph::GraphSettings,
    scenario: &Scenario,
) -> Option<(asdplan::graph::Baseline, asdplan::graph::Reference)> {
    match asdplan::graph::baseline(scenario, settings) {
        Ok(b) => match b.reference() {
            Some(r) => Some((b, r)),
            None => {
                eprintln!(
                    "asdplan: warning: the graph baseline found no feasible path; no gap is reported"
                );
                None
            }
        },
        Err(e) => {
            eprintln!("asdplan: warning: {e}; no gap is reported");
            None
        }
    }
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SelectionArg {
    InverseCost,
    Rank,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SchemeArg {
    Fs,
    Cc,
    Asd,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// `ga`, `qpso`, or `graph` (the deterministic baseline every result is compared with).
    #[arg(long, value_enum, default_value = "ga")]
    pub algo: PlanAlgoArg,
    #[arg(long, value_enum, default_value = "asd")]
    pub scheme: SchemeArg,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop early by the rule of Eq. 39.
    #[arg(long)]
    pub stop: bool,
    #[command(flatten)]
    pub planner: PlannerArgs,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Write result.json, path.csv, plan.svg and convergence.svg into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print result.json instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the graph baseline, and with it the optimality gap.
    #[arg(long)]
    pub no_gap: bool,
    #[command(flatten)]
    pub graph: GraphArgs,
}

/// The planner settings `plan`, `compare` and `montecarlo` share (MODEL.md §7–10; the
/// paper's values are the defaults).
#[derive(Args, Debug, Clone, Serialize)]
pub struct PlannerArgs {
    /// ASD control points per annulus, `q` (must divide the scenario's control points).
    #[arg(long, default_value_t = 1)]
    pub per_annulus: usize,
    /// Population size `rho`.
    #[arg(long, default_value_t = 200)]
    pub pop: usize,
    /// Iterations `g` after the initial population.
    #[arg(long, default_value_t = 100)]
    pub iters: usize,
    /// Stopping-rule tolerance.
    #[arg(long, default_value_t = 1e-6)]
    pub tol: f64,
    /// Stopping-rule window `w`.
    #[arg(long, default_value_t = 5)]
    pub window: usize,
    /// GA: elite fraction.
    #[arg(long, default_value_t = 0.05)]
    pub elite_fraction: f64,
    /// GA: crossover fraction of the non-elites.
    #[arg(long, default_value_t = 0.8)]
    pub crossover_fraction: f64,
    /// GA: heuristic crossover ratio.
    #[arg(long, default_value_t = 1.2)]
    pub ratio: f64,
    /// GA: per-gene mutation probability.
    #[arg(long, default_value_t = 0.01)]
    pub mutation_rate: f64,
    /// GA: roulette weights, `inverse-cost` (1/F, MODEL.md) or `rank` (1/sqrt(rank), as
    /// MATLAB's ga scales by default; beyond MODEL.md).
    #[arg(long, value_enum, default_value = "inverse-cost")]
    pub selection: SelectionArg,
    /// QPSO: beta at the first iteration.
    #[arg(long, default_value_t = 1.0)]
    pub beta_start: f64,
    /// QPSO: beta at the last iteration.
    #[arg(long, default_value_t = 0.5)]
    pub beta_end: f64,
}

impl PlannerArgs {
    /// The settings of one run, checked (errors name the flag).
    fn settings(
        &self,
        algorithm: asdplan::opt::Algorithm,
        scheme: SchemeArg,
        seed: u64,
        stop: bool,
    ) -> Result<asdplan::opt::PlanSettings> {
        use asdplan::opt::{Algorithm, GaParams, PlanSettings, QpsoParams, Selection, StopRule};
        let algorithm = match algorithm {
            Algorithm::Ga(_) => Algorithm::Ga(GaParams {
                elite_fraction: self.elite_fraction,
                crossover_fraction: self.crossover_fraction,
                ratio: self.ratio,
                mutation_rate: self.mutation_rate,
                selection: match self.selection {
                    SelectionArg::InverseCost => Selection::InverseCost,
                    SelectionArg::Rank => Selection::Rank,
                },
            }),
            Algorithm::Qpso(_) => Algorithm::Qpso(QpsoParams {
                beta_start: self.beta_start,
                beta_end: self.beta_end,
            }),
            other => other,
        };
        let settings = PlanSettings {
            algorithm,
            scheme: scheme_of(scheme, self.per_annulus),
            population: self.pop,
            iterations: self.iters,
            seed,
            stop,
            stop_rule: StopRule {
                window: self.window,
                tol: self.tol,
            },
        };
        settings.validate().map_err(|e| anyhow::anyhow!("--{e}"))?;
        Ok(settings)
    }
}

/// Which evaluator runs the work.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// A hardware GPU when one is present (never a software adapter), else the CPU.
    Auto,
    /// The multi-threaded f64 reference evaluator.
    Cpu,
    /// Any GPU adapter, software ones included; an error when there is none.
    Gpu,
}

impl Backend {
    fn lib(self) -> asdplan::backend::Backend {
        match self {
            Backend::Auto => asdplan::backend::Backend::Auto,
            Backend::Cpu => asdplan::backend::Backend::Cpu,
            Backend::Gpu => asdplan::backend::Backend::Gpu,
        }
    }
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// JSON file `{"paths": [[[x, y], ...], ...]}`, control points in cells.
    pub paths: PathBuf,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Write the results here (atomically) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// Number of vortices, at uniformly random centres in the domain.
    #[arg(long, default_value_t = 50)]
    pub vortices: usize,
    /// Seed of the vortex centres (recorded in the file's description).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Strength `eta` of every vortex.
    #[arg(long, default_value_t = 15.0, allow_negative_numbers = true)]
    pub strength: f64,
    /// Radius `zeta` of every vortex, cells.
    #[arg(long, default_value_t = 2.0)]
    pub radius: f64,
    /// Scenario name.
    #[arg(long, default_value = "generated")]
    pub name: String,
    /// Domain width, cells.
    #[arg(long, default_value_t = 100.0)]
    pub width: f64,
    /// Domain height, cells.
    #[arg(long, default_value_t = 100.0)]
    pub height: f64,
    /// Cell size, metres.
    #[arg(long, default_value_t = 1000.0)]
    pub cell_size_m: f64,
    /// Vehicle speed through the water, m/s.
    #[arg(long, default_value_t = 5.0)]
    pub speed: f64,
    /// Start `x,y` in cells.
    #[arg(long, value_parser = parse_pair, default_value = "1,1")]
    pub start: [f64; 2],
    /// Goal `x,y` in cells.
    #[arg(long, value_parser = parse_pair, default_value = "60,80")]
    pub goal: [f64; 2],
    /// Control points per path, `m`.
    #[arg(long, default_value_t = 12)]
    pub control_points: i64,
    /// Internal knots `N`.
    #[arg(long, default_value_t = 1152)]
    pub knots: i64,
    /// Spline degree.
    #[arg(long, default_value_t = 3)]
    pub degree: i64,
    /// Bearing bounds `lo,hi` in degrees from north; `auto` for the goal bearing +/- 45.
    #[arg(long, default_value = "0,90")]
    pub theta: String,
    /// An obstacle `x,y,sigma[,growth_mps[,vx_mps,vy_mps]]` (repeatable).
    #[arg(long = "obstacle", value_parser = parse_obstacle, allow_hyphen_values = true)]
    pub obstacles: Vec<RawObstacle>,
    /// Write the scenario here (atomically) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Backends to measure, comma separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "cpu")]
    pub backend: Vec<Backend>,
    /// Population sizes, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "200,2000,20000")]
    pub pop: Vec<usize>,
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper-open.toml")]
    pub scenario: PathBuf,
    /// Timed repetitions per population (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn parse_numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|t| {
            let x: f64 = t
                .trim()
                .parse()
                .map_err(|_| format!("`{t}` is not a number"))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("`{t}` is not finite"))
            }
        })
        .collect()
}

fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    match parse_numbers(s)?.as_slice() {
        &[x, y] => Ok([x, y]),
        _ => Err(format!("expected `x,y`, got `{s}`")),
    }
}

fn parse_obstacle(s: &str) -> Result<RawObstacle, String> {
    let v = parse_numbers(s)?;
    let (growth, vel) = match v.len() {
        3 => (None, None),
        4 => (Some(v[3]), None),
        6 => (Some(v[3]), Some([v[4], v[5]])),
        _ => {
            return Err(format!(
                "expected `x,y,sigma[,growth_mps[,vx_mps,vy_mps]]`, got `{s}`"
            ));
        }
    };
    Ok(RawObstacle {
        center: [v[0], v[1]],
        sigma: v[2],
        growth_mps: growth,
        velocity_mps: vel,
    })
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Eval(a) => eval(a),
        Command::Generate(a) => generate_cmd(a),
        Command::Plan(a) => plan_cmd(a),
        Command::Bench(a) => bench_cmd(a),
        Command::Devices => devices(),
        Command::Montecarlo(a) => montecarlo_cmd(a),
        Command::MontecarloMerge(a) => merge_cmd(a),
        Command::Compare(a) => compare_cmd(a),
    }
}

fn algo(a: AlgoArg) -> asdplan::opt::Algorithm {
    match a {
        AlgoArg::Ga => asdplan::opt::Algorithm::Ga(Default::default()),
        AlgoArg::Qpso => asdplan::opt::Algorithm::Qpso(Default::default()),
    }
}

fn scheme_of(s: SchemeArg, q: usize) -> asdplan::schemes::Scheme {
    use asdplan::schemes::Scheme;
    match s {
        SchemeArg::Fs => Scheme::Fs,
        SchemeArg::Cc => Scheme::Cc,
        SchemeArg::Asd => Scheme::Asd { per_annulus: q },
    }
}

fn progress(len: u64, quiet: bool, what: &str) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what}, {{elapsed}} elapsed, ETA {{eta}}"
        ))
        .expect("valid template"),
    );
    b
}

fn montecarlo_cmd(a: MonteCarloArgs) -> Result<()> {
    use asdplan::montecarlo::{self, RunLog, Shard, Study};
    let scenario = Scenario::load(&a.scenario)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::WHOLE,
    };
    let base = a
        .planner
        .settings(algo(AlgoArg::Ga), SchemeArg::Asd, a.seed, a.stop)?;
    let study = Study {
        algorithms: a
            .algos
            .iter()
            .map(|&x| {
                Ok(a.planner
                    .settings(algo(x), SchemeArg::Asd, a.seed, a.stop)?
                    .algorithm)
            })
            .collect::<Result<_>>()?,
        schemes: a
            .schemes
            .iter()
            .map(|&s| scheme_of(s, a.planner.per_annulus))
            .collect(),
        runs: a.runs,
        seed0: a.seed,
        base,
        shard,
    };
    for s in &study.schemes {
        asdplan::schemes::Encoding::new(&scenario, *s)
            .with_context(|| format!("{}: path.control_points", a.scenario.display()))?;
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create", a.out.display()))?;
    let log_path = a.out.join("runs.jsonl");
    let done = montecarlo::read_runs(&log_path)?;
    if !done.is_empty() && !a.resume {
        bail!(
            "{}: holds {} finished runs; pass --resume to continue this study, or choose another --out",
            log_path.display(),
            done.len()
        );
    }
    // What every run of the study shares: a resumed study must continue with the same.
    let spec_path = a.out.join("study.json");
    let spec = serde_json::json!({
        "scenario_sha256": scenario.source_sha256,
        "planner": a.planner,
        "stop": a.stop,
    });
    if a.resume
        && let Ok(text) = std::fs::read_to_string(&spec_path)
    {
        let old: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a study description", spec_path.display()))?;
        if old != spec {
            bail!(
                "{}: this study was run with other settings ({old}); resume it with the same \
                 scenario file and planner flags ({spec} now), or choose another --out",
                spec_path.display()
            );
        }
    }
    asdplan::report::write_json(&spec_path, &spec)?;
    let baseline = if a.no_baseline {
        None
    } else {
        study_baseline(&a.graph, &scenario, &a.scenario, &a.out, a.resume)?
    };
    let jobs = study.jobs();
    let mut ev = make_evaluator(a.backend, &scenario)?;
    let batch = a.batch.unwrap_or(if ev.backend() == "gpu" {
        a.runs.max(1)
    } else {
        10
    });
    let already = jobs.len() - montecarlo::pending(&jobs, &done).len();
    let bar = progress(jobs.len() as u64, a.quiet, "runs");
    bar.set_position(already as u64);
    let mut log = RunLog::open(&log_path)?;
    let started = std::time::Instant::now();
    montecarlo::run_study(&scenario, &jobs, &done, ev.as_mut(), batch, &mut |r| {
        log.append(&r)?;
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let all = montecarlo::read_runs(&log_path)?;
    let rows = montecarlo::write_summary(&a.out, &scenario.name, &all, baseline.as_ref())?;
    let mut text = format!(
        "{} runs on {} ({}), {:.1} s wall; wrote {}/{{runs.jsonl, summary.md, summary.csv, summary.json, fitness.svg, convergence.svg}}\n",
        jobs.len() - already,
        scenario.name,
        ev.describe(),
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    if let Some(b) = &baseline {
        text += &format!(
            "graph baseline: refined {:.1} s, spline family {} (baseline.json)\n",
            b.refined_time_s,
            b.spline_family_time_s
                .map_or("infeasible".into(), |f| format!("{f:.1} s"))
        );
    }
    text += &montecarlo::summary_csv(&rows);
    emit(None, &text)
}

/// A study's baseline: the one in `out` when resuming, else computed and saved there
/// (`None`, with a warning, when there is none to be had).
fn study_baseline(
    g: &GraphArgs,
    scenario: &Scenario,
    scenario_path: &Path,
    out: &Path,
    resume: bool,
) -> Result<Option<asdplan::graph::Reference>> {
    use asdplan::montecarlo::{BASELINE_FILE, read_baseline};
    use asdplan::report::{GraphResultFile, ScenarioId};
    let settings = g.checked(scenario)?;
    if resume && let Some(r) = read_baseline(out)? {
        return Ok(Some(r));
    }
    let Some((b, r)) = baseline_or_warn(&settings, scenario) else {
        return Ok(None);
    };
    let file = GraphResultFile::new(scenario, ScenarioId::of_file(scenario, scenario_path), &b);
    asdplan::report::write_json(&out.join(BASELINE_FILE), &file)?;
    Ok(Some(r))
}

fn merge_cmd(a: MergeArgs) -> Result<()> {
    use asdplan::montecarlo;
    let mut all = Vec::new();
    for d in &a.dirs {
        let p = d.join("runs.jsonl");
        if !p.exists() {
            bail!("{}: no runs.jsonl there", d.display());
        }
        all.extend(montecarlo::read_runs(&p)?);
    }
    // The shards must be parts of one study: the same scenario, planner settings and
    // baseline. Both are checked before anything is written.
    let mut specs = Vec::new();
    let mut baselines = Vec::new();
    for d in &a.dirs {
        let p = d.join("study.json");
        if let Ok(text) = std::fs::read_to_string(&p) {
            let v: serde_json::Value = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a study description", p.display()))?;
            specs.push((p, v));
        }
        if let Some(r) = montecarlo::read_baseline(d)? {
            baselines.push((d.join(montecarlo::BASELINE_FILE), r));
        }
    }
    let spec = shards_agree(specs, "study settings", |v| v.to_string())?;
    let baseline = shards_agree(baselines, "graph baseline", |r| {
        format!("refined {:.3} s", r.refined_time_s)
    })?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create", a.out.display()))?;
    let mut seen = std::collections::HashSet::new();
    all.retain(|r| seen.insert(r.key()));
    let mut lines = String::new();
    for r in &all {
        lines += &serde_json::to_string(r)?;
        lines.push('\n');
    }
    write_atomic(&a.out.join("runs.jsonl"), lines.as_bytes())?;
    if let Some((_, v)) = &spec {
        asdplan::report::write_json(&a.out.join("study.json"), v)?;
    }
    if let Some((from, _)) = &baseline {
        let bytes =
            std::fs::read(from).with_context(|| format!("{}: cannot read", from.display()))?;
        write_atomic(&a.out.join(montecarlo::BASELINE_FILE), &bytes)?;
    }
    let baseline = baseline.map(|(_, r)| r);
    let rows = montecarlo::write_summary(&a.out, "merged study", &all, baseline.as_ref())?;
    emit(None, &montecarlo::summary_csv(&rows))
}

/// The value every shard that has one agrees on, with the file it came from; an error
/// naming the first that disagrees.
fn shards_agree<T: PartialEq>(
    found: Vec<(PathBuf, T)>,
    what: &str,
    describe: impl Fn(&T) -> String,
) -> Result<Option<(PathBuf, T)>> {
    let mut found = found.into_iter();
    let Some(first) = found.next() else {
        return Ok(None);
    };
    for (p, v) in found {
        if v != first.1 {
            bail!(
                "{}: its {what} ({}) differ from {}'s ({}): not shards of one study",
                p.display(),
                describe(&v),
                first.0.display(),
                describe(&first.1)
            );
        }
    }
    Ok(Some(first))
}

fn compare_cmd(a: CompareArgs) -> Result<()> {
    use asdplan::opt::{PlanSettings, plan_lockstep};
    use asdplan::plot::{PlotPath, convergence_svg, plan_svg};
    let scenario = Scenario::load(&a.scenario)?;
    let mut ev = make_evaluator(a.backend, &scenario)?;
    // Every setting is checked before anything is written.
    for al in [AlgoArg::Ga, AlgoArg::Qpso] {
        a.planner
            .settings(algo(al), SchemeArg::Asd, a.seed, false)?;
    }
    for s in [SchemeArg::Fs, SchemeArg::Cc, SchemeArg::Asd] {
        asdplan::schemes::Encoding::new(&scenario, scheme_of(s, a.planner.per_annulus))
            .with_context(|| format!("{}: path.control_points", a.scenario.display()))?;
    }
    let graph_settings = if a.no_baseline {
        None
    } else {
        Some(a.graph.checked(&scenario)?)
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create", a.out.display()))?;
    let dynamic = scenario
        .obstacles
        .iter()
        .any(|o| o.growth_mps > 0.0 || o.velocity_mps != [0.0, 0.0]);
    let baseline = if let Some(g) = &graph_settings
        && let Some((b, _)) = baseline_or_warn(g, &scenario)
    {
        let id = asdplan::report::ScenarioId::of_file(&scenario, &a.scenario);
        let file = asdplan::report::GraphResultFile::new(&scenario, id, &b);
        asdplan::report::write_json(&a.out.join("baseline.json"), &file)?;
        Some(b)
    } else {
        None
    };
    let reference = baseline.as_ref().and_then(|b| b.reference());
    let gap_text = |c: Option<f64>| match (reference, c) {
        (Some(r), Some(c)) => r.gap(c).map_or("-".into(), |g| {
            format!(
                "{:+.3} % ({})",
                g.total_pct,
                g.optimizer_pct
                    .map_or("-".into(), |o| format!("optimizer {o:+.3} %"))
            )
        }),
        _ => "-".into(),
    };
    let mut text = format!(
        "{:<10} {:>14} {:>10} {:>12}  {}\n",
        "planner", "best (s)", "h:mm:ss", "conv. gen.", "gap to the graph baseline"
    );
    if let Some(b) = &baseline {
        let t = b.refined_time_s();
        text += &format!(
            "{:<10} {:>14.1} {:>10} {:>12}  lattice {:.1} s, spline family {}\n",
            "GRAPH",
            t,
            asdplan::report::hms(t),
            "-",
            b.lattice_time_s,
            b.spline_time_s().map_or("infeasible".into(), |f| format!(
                "{f:.1} s ({:+.3} %)",
                100.0 * (f - t) / t
            ))
        );
    }
    let mut summary = Vec::new();
    for al in [AlgoArg::Ga, AlgoArg::Qpso] {
        let sets: Vec<PlanSettings> = [SchemeArg::Fs, SchemeArg::Cc, SchemeArg::Asd]
            .iter()
            .map(|&s| a.planner.settings(algo(al), s, a.seed, false))
            .collect::<Result<_>>()
            .expect("checked before the output folder was made");
        let results = plan_lockstep(&scenario, &sets, ev.as_mut(), &mut |_, _| {
            std::ops::ControlFlow::Continue(())
        })?;
        let name = algo(al).name().to_string();
        let mut paths = Vec::new();
        let mut curves = Vec::new();
        for r in &results {
            let label = r.settings.label();
            let trace = asdplan::report::trace_best(&scenario, r);
            let cost = r.best.cost_s.is_finite().then_some(r.best.cost_s);
            text += &format!(
                "{:<10} {:>14} {:>10} {:>12}  {}\n",
                label,
                cost.map_or("infeasible".into(), |c| format!("{c:.1}")),
                cost.map_or("-".into(), asdplan::report::hms),
                r.convergence_generation,
                gap_text(cost)
            );
            summary.push(serde_json::json!({
                "planner": label, "best_cost_s": cost,
                "gap": reference.and_then(|b| b.gap(r.best.cost_s)),
                "convergence_generation": r.convergence_generation,
                "control_points_cells": r.best_points.chunks(2).map(|p| [p[0], p[1]]).collect::<Vec<_>>(),
            }));
            if dynamic {
                let one = [PlotPath {
                    label: label.clone(),
                    trace: trace.clone(),
                }];
                write_atomic(
                    &a.out
                        .join(format!("{name}-{}-timed.svg", r.settings.scheme.name())),
                    plan_svg(&scenario, &one).as_bytes(),
                )?;
            }
            paths.push(PlotPath {
                label: label.clone(),
                trace,
            });
            curves.push((label, r.best_curve()));
        }
        if let Some(b) = &baseline {
            paths.push(PlotPath {
                label: format!(
                    "GRAPH (refined, {})",
                    asdplan::report::hms(b.refined_time_s())
                ),
                trace: b.refined.trace.clone(),
            });
        }
        write_atomic(
            &a.out.join(format!("{name}-paths.svg")),
            plan_svg(&scenario, &paths).as_bytes(),
        )?;
        write_atomic(
            &a.out.join(format!("{name}-convergence.svg")),
            convergence_svg(&curves).as_bytes(),
        )?;
    }
    let json = serde_json::json!({
        "scenario": scenario.name, "seed": a.seed, "population": a.planner.pop,
        "iterations": a.planner.iters, "backend": ev.describe(), "baseline": reference,
        "results": summary,
    });
    asdplan::report::write_json(&a.out.join("compare.json"), &json)?;
    emit(None, &text)
}

fn devices() -> Result<()> {
    let (list, auto) = asdplan::gpu::list_adapters();
    let mut t = String::new();
    if list.is_empty() {
        t += "no GPU adapters found; --backend auto uses the CPU evaluator\n";
    }
    for (i, a) in list.iter().enumerate() {
        t += &format!(
            "{} [{i}] {} | backend {} | type {}{}\n",
            if Some(i) == auto { "*" } else { " " },
            a.name,
            a.backend,
            a.device_type,
            if a.hardware { "" } else { " (software)" }
        );
    }
    if !list.is_empty() {
        t += &match auto {
            Some(i) => format!("--backend auto uses [{i}] (marked *)\n"),
            None => "no hardware adapter: --backend auto uses the CPU evaluator \
                     (--backend gpu uses the first adapter listed)\n"
                .to_string(),
        };
    }
    emit(None, &t)
}

fn plan_cmd(a: PlanArgs) -> Result<()> {
    use asdplan::opt;
    use asdplan::report::{self, ResultFile, ScenarioId};

    let scenario = Scenario::load(&a.scenario)?;
    let algorithm = match a.algo {
        PlanAlgoArg::Ga => opt::Algorithm::Ga(Default::default()),
        PlanAlgoArg::Qpso => opt::Algorithm::Qpso(Default::default()),
        PlanAlgoArg::Graph => return graph_plan(&a, &scenario),
    };
    let graph_settings = if a.no_gap {
        None
    } else {
        Some(a.graph.checked(&scenario)?)
    };
    let settings = a.planner.settings(algorithm, a.scheme, a.seed, a.stop)?;
    asdplan::schemes::Encoding::new(&scenario, settings.scheme)
        .with_context(|| format!("{}: path.control_points", a.scenario.display()))?;
    let mut ev = make_evaluator(a.backend, &scenario)?;
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::with_draw_target(
            Some(a.planner.iters as u64 + 1),
            indicatif::ProgressDrawTarget::stderr(),
        );
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} iterations, {elapsed} elapsed, {eta} left  {msg}",
            )
            .expect("valid template"),
        );
        b
    };
    let mut observer = |r: &opt::IterationRecord| {
        bar.set_position(r.iteration as u64 + 1);
        if r.best_cost_s.is_finite() {
            bar.set_message(format!("best {:.1} s", r.best_cost_s));
        }
        std::ops::ControlFlow::Continue(())
    };
    let result = opt::plan(&scenario, &settings, ev.as_mut(), &mut observer)?;
    bar.finish_and_clear();
    let trace = report::trace_best(&scenario, &result);
    let id = ScenarioId::of_file(&scenario, &a.scenario);
    let mut file = ResultFile::new(&scenario, id, ev.describe(), &result, &trace);
    let baseline = graph_settings
        .as_ref()
        .and_then(|g| baseline_or_warn(g, &scenario));
    if let Some((_, r)) = &baseline {
        file.gap = Some(report::GapRecord::new(r, result.best.cost_s));
    }
    if let Some(dir) = &a.out {
        let b = baseline.as_ref().map(|(b, _)| b);
        report::write_run(dir, &scenario, &file, &result, &trace, b)?;
    }
    let text = if a.json {
        let mut t = serde_json::to_string_pretty(&file)?;
        t.push('\n');
        t
    } else {
        let head = format!(
            "{} {} on {} (population {}, {} iterations, seed {}, {})\n",
            settings.algorithm.name().to_uppercase(),
            settings.scheme.name().to_uppercase(),
            scenario.name,
            settings.population,
            settings.iterations,
            settings.seed,
            ev.describe()
        );
        let best = match file.best_cost_s {
            Some(c) => format!(
                "best travel time: {c:.1} s ({}), feasible\n",
                report::hms(c)
            ),
            None => format!(
                "no feasible path found (best candidate: {})\n",
                file.reason.unwrap_or("unevaluated")
            ),
        };
        let conv = format!(
            "evaluations: {} in {:.2} s wall; convergence generation {}{}\n",
            result.evaluations,
            result.wall_s,
            result.convergence_generation,
            if result.stopped_early {
                " (stopped early)"
            } else {
                ""
            }
        );
        let gap = match &file.gap {
            Some(g) => format!(
                "gap to the graph baseline ({:.1} s): {}\n",
                g.refined_time_s,
                g.describe()
            ),
            None => String::new(),
        };
        let files = match &a.out {
            Some(d) => format!(
                "wrote {}/{{result.json, path.csv, plan.svg, convergence.svg}}\n",
                d.display()
            ),
            None => String::new(),
        };
        head + &best + &conv + &gap + &files
    };
    emit(None, &text)
}

/// `plan --algo graph`: the baseline alone, with its three paths.
fn graph_plan(a: &PlanArgs, scenario: &Scenario) -> Result<()> {
    use asdplan::report::{self, GraphResultFile, ScenarioId, hms};
    let b = a.graph.baseline(scenario)?;
    let id = ScenarioId::of_file(scenario, &a.scenario);
    let file = GraphResultFile::new(scenario, id, &b);
    if let Some(dir) = &a.out {
        report::write_graph_run(dir, scenario, &file, &b)?;
    }
    if a.json {
        let mut t = serde_json::to_string_pretty(&file)?;
        t.push('\n');
        return emit(None, &t);
    }
    let time = |t: Option<f64>| t.map_or("infeasible".into(), |t| format!("{t:.1} s ({})", hms(t)));
    let mut t = format!(
        "GRAPH on {} (spacing {} cells, {} neighbours, {} legs, cpu)\n",
        scenario.name,
        b.settings.spacing_cells,
        b.settings.neighbourhood.count(),
        b.settings.legs
    );
    t += &format!(
        "lattice path:  {}  [{} nodes, {} edges, {} expanded, {:.2} s]\n",
        time(Some(b.lattice_time_s)),
        b.lattice.nodes,
        b.lattice.edges,
        b.lattice.expanded,
        b.lattice_s
    );
    if b.routes.len() > 1 {
        let r = &b.routes[b.route];
        t += &format!(
            "routes:        {} lattices refined coarsely; the {}-neighbour route was best\n",
            b.routes.len(),
            r.neighbours
        );
    }
    t += &format!(
        "refined path:  {}  [{} legs, {:.2} s]  <- best_cost_s\n",
        time(file.best_cost_s),
        b.settings.legs,
        b.refine_s
    );
    let fam = b.spline_time_s();
    t += &format!(
        "spline family: {}{}  [m = {}, {:.2} s]\n",
        time(fam),
        fam.map_or(String::new(), |f| format!(
            ", {:+.3} % over the refined path",
            100.0 * (f - b.refined_time_s()) / b.refined_time_s()
        )),
        scenario.path.control_points,
        b.fit_s
    );
    t += &if b.obstacles_at_margin.is_empty() {
        "no obstacle constrains the refined path\n".to_string()
    } else {
        format!(
            "the refined path keeps the {}-cell margin from obstacle(s) {:?}\n",
            asdplan::graph::refine::MARGIN_CELLS,
            b.obstacles_at_margin
        )
    };
    if let Some(d) = &a.out {
        t += &format!(
            "wrote {}/{{result.json, path.csv, plan.svg}}\n",
            d.display()
        );
    }
    emit(None, &t)
}

fn make_evaluator(backend: Backend, scenario: &Scenario) -> Result<Box<dyn Evaluator>> {
    asdplan::backend::make_evaluator(backend.lib(), scenario)
        .with_context(|| format!("--backend {}", backend.lib().name()))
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PathsFile {
    paths: Vec<Vec<[f64; 2]>>,
}

#[derive(Serialize)]
struct EvalResult {
    cost_s: Option<f64>,
    feasible: bool,
    reason: Option<&'static str>,
    travel_time_s: Option<f64>,
}

#[derive(Serialize)]
struct EvalOutput {
    results: Vec<EvalResult>,
}

/// Reads and checks a paths file against the scenario's control-point count.
fn read_paths(path: &Path, m: usize) -> Result<Vec<f64>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let mut de = serde_json::Deserializer::from_str(&text);
    let file: PathsFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let key = e.path().to_string();
        anyhow::anyhow!(
            "{}: key `{}`: expected {{\"paths\": [[[x, y], ...], ...]}}: {}",
            path.display(),
            if key == "." {
                "(top level)".into()
            } else {
                key
            },
            e.into_inner()
        )
    })?;
    let mut flat = Vec::with_capacity(file.paths.len() * 2 * m);
    for (i, p) in file.paths.iter().enumerate() {
        if p.len() != m {
            bail!(
                "{}: key `paths[{i}]`: expected {m} control points (the scenario's \
                 path.control_points), got {}",
                path.display(),
                p.len()
            );
        }
        flat.extend(p.iter().flatten());
    }
    Ok(flat)
}

fn eval(a: EvalArgs) -> Result<()> {
    let scenario = Scenario::load(&a.scenario)?;
    let cps = read_paths(&a.paths, scenario.path.control_points)?;
    let mut ev = make_evaluator(a.backend, &scenario)?;
    let mut out = vec![Evaluation::UNEVALUATED; cps.len() / (2 * scenario.path.control_points)];
    ev.evaluate(&cps, &mut out)?;
    let results = out
        .iter()
        .map(|e| EvalResult {
            cost_s: e.cost_s.is_finite().then_some(e.cost_s),
            feasible: e.feasible(),
            reason: e.failure.map(|f| f.as_str()),
            travel_time_s: e.travel_time_s,
        })
        .collect();
    let mut text = serde_json::to_string_pretty(&EvalOutput { results })?;
    text.push('\n');
    emit(a.out.as_deref(), &text)
}

fn generate_cmd(a: GenerateArgs) -> Result<()> {
    let theta_deg = if a.theta == "auto" {
        None
    } else {
        Some(parse_pair(&a.theta).map_err(|e| anyhow::anyhow!("--theta: {e}"))?)
    };
    let settings = GenerateSettings {
        name: a.name,
        vortices: a.vortices,
        seed: a.seed,
        strength: a.strength,
        radius: a.radius,
        width: a.width,
        height: a.height,
        cell_size_m: a.cell_size_m,
        speed_mps: a.speed,
        start: a.start,
        goal: a.goal,
        control_points: a.control_points,
        knots: a.knots,
        degree: a.degree,
        theta_deg,
        obstacles: a.obstacles,
    };
    let raw = generate(&settings);
    let label = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("(generated scenario)"));
    raw.validate(&label)?;
    let mut text = format!(
        "# Written by `asdplan generate` (MODEL.md §13). Vortex centres are stored, not\n\
         # regenerated, so every evaluator sees the same field.\n{}",
        raw.to_toml()
    );
    if !text.ends_with('\n') {
        text.push('\n');
    }
    emit(a.out.as_deref(), &text)
}

fn bench_cmd(a: BenchArgs) -> Result<()> {
    let scenario = Scenario::load(&a.scenario)?;
    if a.pop.is_empty() || a.pop.contains(&0) {
        bail!("--pop: expected positive population sizes, e.g. 200,2000,20000");
    }
    let mut results = Vec::new();
    for &b in &a.backend {
        let mut ev = make_evaluator(b, &scenario)?;
        for &p in &a.pop {
            results.push(bench::measure(&scenario, ev.as_mut(), p, a.reps)?);
        }
    }
    let text = if a.json {
        let mut t = serde_json::to_string_pretty(&serde_json::json!({ "results": results }))?;
        t.push('\n');
        t
    } else {
        let mut t = format!(
            "scenario {} ({} segments x {} vortices per path), cpu threads {}, median of {} reps\n",
            scenario.name,
            scenario.path.segments(),
            scenario.current.vortices.len(),
            rayon::current_num_threads(),
            a.reps
        );
        let w = results
            .iter()
            .map(|r| r.adapter.as_deref().unwrap_or("-").len())
            .max()
            .unwrap_or(1)
            .max(7);
        t += &format!(
            "{:<8} {:<w$} {:>11} {:>13} {:>15} {:>16} {:>8}\n",
            "backend", "adapter", "population", "paths/s", "ms/generation", "segments/s", "host ms"
        );
        for r in &results {
            t += &format!(
                "{:<8} {:<w$} {:>11} {:>13.0} {:>15.2} {:>16.3e} {:>8}\n",
                r.backend,
                r.adapter.as_deref().unwrap_or("-"),
                r.population,
                r.paths_per_s,
                r.ms_per_generation,
                r.segments_per_s,
                r.host_ms_per_generation
                    .map_or("-".into(), |h| format!("{h:.2}"))
            );
        }
        t
    };
    emit(None, &text)
}
