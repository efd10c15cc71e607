//! The raw flags: clap structs, parsed but not yet checked. Flags that several commands take
//! are one struct flattened into each, so a flag means the same wherever it appears.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use asdplan::PlanOptions;
use asdplan::model::scenario::RawObstacle;
use asdplan::planning::graph::GraphSettings;
use asdplan::planning::opt::{Algorithm, CmaesParams, GaParams, QpsoParams, Selection, StopRule};

/// The flags of every command that plans (`plan`, `compare`, `montecarlo`): the planner's
/// settings (MODEL.md §7–10, the paper's values as defaults), the stopping rule, the
/// backend, progress and the output folder.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Random seed (`montecarlo`: the first; run r uses seed + r).
    #[arg(help_heading = "Search", long, default_value_t = 0)]
    pub seed: u64,
    /// Stop early by the rule of Eq. 39: `--stop` or `--stop=true` on, `--stop=false` off.
    /// Default: off for `plan` and `compare`, on for `montecarlo` (the paper's Section V-D).
    #[arg(
        help_heading = "Stopping rule (Eq. 39)",
        long,
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "true",
        value_name = "BOOL"
    )]
    pub stop: Option<bool>,
    /// Which evaluator runs the work.
    #[arg(
        help_heading = "Backend and output",
        long,
        value_enum,
        default_value = "auto"
    )]
    pub backend: BackendArg,
    /// No progress bar.
    #[arg(long, help_heading = "Backend and output")]
    pub quiet: bool,
    /// Folder for the command's files (`plan`: optional, and without it nothing is written,
    /// only the summary printed; `compare`, `montecarlo`: required).
    #[arg(help_heading = "Backend and output", long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The planner's own settings.
#[derive(Args, Debug, Clone)]
pub struct PlannerArgs {
    /// ASD control points per annulus, `q` (must divide the scenario's control points).
    #[arg(help_heading = "Search", long, default_value_t = PlanOptions::default().per_annulus)]
    pub per_annulus: usize,
    /// Population size `rho` (of each island). Default: the paper's 200 (`plan`'s `auto`
    /// preset: 50).
    #[arg(long, help_heading = "Search")]
    pub pop: Option<usize>,
    /// Iterations `g` after the initial population (per epoch of an island). Default: the
    /// paper's 100 (`plan`'s `auto` preset: 60).
    #[arg(long, help_heading = "Search")]
    pub iters: Option<usize>,
    /// Stopping-rule tolerance.
    #[arg(help_heading = "Stopping rule (Eq. 39)", long, default_value_t = StopRule::default().tol)]
    pub tol: f64,
    /// Stopping-rule window `w`.
    #[arg(help_heading = "Stopping rule (Eq. 39)", long, default_value_t = StopRule::default().window)]
    pub window: usize,
    /// GA: elite fraction.
    #[arg(help_heading = "GA (MODEL.md §8)", long, default_value_t = GaParams::default().elite_fraction)]
    pub elite_fraction: f64,
    /// GA: crossover fraction of the non-elites.
    #[arg(help_heading = "GA (MODEL.md §8)", long, default_value_t = GaParams::default().crossover_fraction)]
    pub crossover_fraction: f64,
    /// GA: heuristic crossover ratio.
    #[arg(help_heading = "GA (MODEL.md §8)", long, default_value_t = GaParams::default().ratio)]
    pub ratio: f64,
    /// GA: per-gene mutation probability.
    #[arg(help_heading = "GA (MODEL.md §8)", long, default_value_t = GaParams::default().mutation_rate)]
    pub mutation_rate: f64,
    /// GA: roulette weights, `inverse-cost` (1/F, MODEL.md) or `rank` (1/sqrt(rank), as
    /// MATLAB's ga scales by default; beyond MODEL.md).
    #[arg(help_heading = "GA (MODEL.md §8)", long, value_enum, default_value_t = SelectionArg::from(GaParams::default().selection))]
    pub selection: SelectionArg,
    /// QPSO: beta at the first iteration.
    #[arg(help_heading = "QPSO (MODEL.md §9)", long, default_value_t = QpsoParams::default().beta_start)]
    pub beta_start: f64,
    /// QPSO: beta at the last iteration.
    #[arg(help_heading = "QPSO (MODEL.md §9)", long, default_value_t = QpsoParams::default().beta_end)]
    pub beta_end: f64,
    /// CMA-ES: the first step size, as a fraction of each gene's range (beyond MODEL.md).
    #[arg(help_heading = "CMA-ES", long, default_value_t = CmaesParams::default().sigma0)]
    pub sigma0: f64,
}

/// The graph baseline's settings, shared by `plan`, `compare` and `montecarlo`.
#[derive(Args, Debug, Clone)]
#[command(next_help_heading = "Graph baseline")]
pub struct GraphArgs {
    /// Graph baseline: lattice spacing, cells [default: 0.5; in 3-D the domain's longer side
    /// over 40].
    #[arg(long)]
    pub spacing: Option<f64>,
    /// Graph baseline: lattice neighbours, 8, 16 or 32.
    #[arg(long, default_value_t = GraphSettings::default().neighbourhood.count())]
    pub neighbours: usize,
    /// Graph baseline: straight legs of the refined polyline [default: 256; 64 in 3-D].
    #[arg(long)]
    pub legs: Option<usize>,
    /// Graph baseline: L-BFGS iterations per refinement stage.
    #[arg(long, default_value_t = GraphSettings::default().iterations)]
    pub refine_iters: usize,
    /// Graph baseline: refine only the route of `--neighbours` (by default the 8-, 16- and
    /// 32-neighbour routes all go through the coarse levels and the best is kept).
    #[arg(long)]
    pub single_route: bool,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SelectionArg {
    InverseCost,
    Rank,
}

impl From<Selection> for SelectionArg {
    fn from(s: Selection) -> Self {
        match s {
            Selection::InverseCost => SelectionArg::InverseCost,
            Selection::Rank => SelectionArg::Rank,
        }
    }
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SchemeArg {
    Fs,
    Cc,
    Asd,
    /// FS with control points up to 1.5 l from S (beyond MODEL.md; the `auto` preset's).
    Open,
}

impl SchemeArg {
    pub const ALL: [SchemeArg; 3] = [SchemeArg::Fs, SchemeArg::Cc, SchemeArg::Asd];
}

/// Which evaluator runs the work.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendArg {
    /// A hardware GPU when one is present (never a software adapter), else the CPU.
    Auto,
    /// The multi-threaded f64 reference evaluator.
    Cpu,
    /// Any GPU adapter, software ones included; an error when there is none.
    Gpu,
}

/// The optimizer names `--algo`/`--algos` accept: the registry's, so a new optimizer is a
/// new value without touching the CLI.
pub fn algorithm_names() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(Algorithm::builtin_names())
}

/// `--algo` of `plan`: the registry's optimizers, the graph baseline and the level set.
pub fn plan_algorithm_names() -> clap::builder::PossibleValuesParser {
    let mut names = Algorithm::builtin_names();
    names.push("graph");
    names.push("levelset");
    clap::builder::PossibleValuesParser::new(names)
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

pub fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    match parse_numbers(s)?.as_slice() {
        &[x, y] => Ok([x, y]),
        _ => Err(format!("expected `x,y`, got `{s}`")),
    }
}

pub fn parse_obstacle(s: &str) -> Result<RawObstacle, String> {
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
        center: Some([v[0], v[1]]),
        center_lonlat: None,
        sigma: v[2],
        growth_mps: growth,
        velocity_mps: vel,
        depth_m: None,
    })
}

/// `plan`'s budgeted search (beyond MODEL.md; see `asdplan::planning::opt::search`). Every flag left
/// out takes the `--preset`'s value.
#[derive(Args, Debug, Clone)]
#[command(next_help_heading = "Search")]
pub struct SearchArgs {
    /// `auto`: the planner's choice for a good path in a few seconds (printed); `paper`:
    /// the paper's settings exactly (GA, ASD, 200 x 100, random init, one population).
    #[arg(long, value_enum, default_value = "auto")]
    pub preset: Preset,
    /// Evaluations in all: every island, restart and polish step counts.
    #[arg(long)]
    pub budget: Option<u64>,
    /// Independent populations of `--pop` each, evaluated together every generation.
    #[arg(long)]
    pub islands: Option<usize>,
    /// Generations between migrations of each island's best to the next (0: none).
    #[arg(long, value_name = "G")]
    pub migrate_every: Option<usize>,
    /// Restart an island from a fresh population (keeping the best) when it stalls.
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true", value_name = "BOOL")]
    pub restarts: Option<bool>,
    /// Polish at the end: each epoch's best, then up to the best few distinct candidates,
    /// by L-BFGS then CMA-ES over their genes.
    #[arg(long, num_args = 0..=1, require_equals = true, default_missing_value = "true", value_name = "BOOL")]
    pub polish: Option<bool>,
    /// First population: `random` (MODEL.md §7) or `baseline` (seeded with the graph
    /// baseline's spline-family fit).
    #[arg(long, value_enum)]
    pub init: Option<InitArg>,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    Auto,
    Paper,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitArg {
    Random,
    Baseline,
}

/// What a plan or a study measures its gaps against and starts from: the same flags, with
/// the same meaning, in `plan` (and `mission`'s plans), `compare` and `montecarlo`.
#[derive(Args, Debug, Clone)]
pub struct ReferenceArgs {
    /// Skip every reference: no graph baseline (no seeds from it: the `auto` preset then
    /// starts from random populations; a study gets no GRAPH row or baseline columns), no
    /// level set, no gap. `--no-gap` is accepted too.
    #[arg(long, visible_alias = "no-gap", help_heading = "Graph baseline")]
    pub no_baseline: bool,
    #[command(flatten)]
    pub graph: GraphArgs,
    /// What the gaps are measured against: `graph`, the graph baseline's refined path (its
    /// spline fit seeds a plan's search); `levelset`, the level set's least time `T*` with
    /// its error estimate (MODEL.md §18), its confirmed path seeding beside the baseline's
    /// and, in a study, a gap column to it beside the baseline's; `auto`, the level set on
    /// a time-varying 2-D scenario (a plan's in the baseline's place) and the graph
    /// baseline elsewhere; `none`, no gap.
    #[arg(
        long,
        value_enum,
        default_value = "auto",
        help_heading = "Backend and output"
    )]
    pub reference: ReferenceArg,
    #[command(flatten)]
    pub levelset: LevelSetArgs,
}

/// What `plan` measures its gap against.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceArg {
    /// The level set on a time-varying 2-D scenario (the current's frames change, or an
    /// obstacle moves or grows), the graph baseline elsewhere.
    Auto,
    /// The graph baseline's refined path (the near-optimal path on a lattice, refined).
    Graph,
    /// The level set's least time `T*` (MODEL.md §18), with its error estimate.
    Levelset,
    /// No gap.
    None,
}

impl ReferenceArg {
    /// `auto` decided on `scenario`: `levelset` where it is time-varying and 2-D, else
    /// `graph` (as the planner's `ReferenceKind::Auto` decides).
    pub fn resolved(self, scenario: &asdplan::Scenario) -> ReferenceArg {
        match self {
            ReferenceArg::Auto if scenario.depth.is_none() && scenario.is_time_varying() => {
                ReferenceArg::Levelset
            }
            ReferenceArg::Auto => ReferenceArg::Graph,
            r => r,
        }
    }
}

/// The level set's settings (`plan --algo levelset`, `plan --reference levelset`, `bench
/// --algo levelset`).
#[derive(Args, Debug, Clone)]
#[command(next_help_heading = "Level set (MODEL.md §18)")]
pub struct LevelSetArgs {
    /// The level set's node spacing, cells (default: the domain's longer side over 200).
    #[arg(long, value_name = "CELLS")]
    pub resolution: Option<f64>,
    /// The level set gives up when no front has reached the goal by this time, seconds
    /// (exit 3; default: ten domain diagonals at the vehicle's speed).
    #[arg(long, value_name = "SECONDS")]
    pub max_time: Option<f64>,
}

impl LevelSetArgs {
    pub fn given(&self) -> bool {
        self.resolution.is_some() || self.max_time.is_some()
    }

    pub fn settings(
        &self,
        backend: asdplan::evaluation::backend::Backend,
    ) -> asdplan::planning::levelset::LevelSetSettings {
        asdplan::planning::levelset::LevelSetSettings {
            resolution_cells: self.resolution,
            max_time_s: self.max_time,
            backend,
            ..Default::default()
        }
    }
}
