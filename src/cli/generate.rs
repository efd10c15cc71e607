//! `asdplan generate`: a scenario file with random vortex centres.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use asdplan::model::scenario::RawObstacle;
use asdplan::studies::generate::{GenerateSettings, generate};

use super::args::{parse_obstacle, parse_pair};
use super::emit;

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

pub fn run(a: GenerateArgs) -> Result<()> {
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
