//! `asdplan current`: the scenario's current at given points and times.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use asdplan::evaluation::wire::{read_points, sample_current};

use super::{emit, settings::load_any as load};

#[derive(Args, Debug)]
pub struct CurrentArgs {
    /// Scenario file (TOML, 2-D).
    pub scenario: PathBuf,
    /// JSON file `{"points": [[x, y, t], ...]}`: cells, cells, seconds after the mission's
    /// start. Prints `{"samples": [{"u_mps", "v_mps", "reason"}, ...]}`, one per point
    /// (east and north in m/s, or `land` / `out_of_domain`).
    pub points: PathBuf,
    /// Write the samples here (atomically) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: CurrentArgs) -> Result<()> {
    let scenario = load(&a.scenario)?;
    if scenario.depth.is_some() {
        bail!(
            "{}: domain.depth_m: `current` takes 2-D scenarios (points [x, y, t]); this one is 3-D",
            a.scenario.display()
        );
    }
    let points = read_points(&a.points)?;
    let text = asdplan::output::json_text(&sample_current(&scenario, &points));
    emit(a.out.as_deref(), &text)
}
