//! `asdplan grid-info`: what a NetCDF current file holds, checked by the rules a scenario's
//! `[current.grid]` will be read by (MODEL.md §15), before a scenario is written for it.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use asdplan::model::field::reader::inspect;

use super::emit;

#[derive(Args, Debug)]
pub struct GridInfoArgs {
    /// NetCDF file (classic or NetCDF-4) with eastward/northward velocity.
    pub file: PathBuf,
    /// Depth level to report land and speeds at (for variables with a depth axis).
    #[arg(long, default_value_t = 0)]
    pub depth_index: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Print a scenario skeleton for the file instead (TOML: the domain placed on the grid,
    /// a start and a goal inside it, the first frame's time), checked by loading it; save
    /// it beside the file, or edit `current.grid.file`.
    #[arg(long, conflicts_with = "json")]
    pub scenario: bool,
}

pub fn run(a: GridInfoArgs) -> Result<()> {
    let info = inspect(&a.file, a.depth_index).with_context(|| a.file.display().to_string())?;
    if a.json {
        return emit(None, &asdplan::output::json_text(&info));
    }
    if a.scenario {
        // The skeleton names the file as given and is checked beside it.
        let folder = a.file.parent().unwrap_or(std::path::Path::new("."));
        let name = a.file.file_name().map_or_else(
            || a.file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let text = asdplan::model::skeleton::skeleton(&info, &name, folder)
            .context("the skeleton for this file does not load")?;
        return emit(None, &text);
    }
    let mut t = String::new();
    let axis = |name: &str, r: [f64; 2], n: usize, unit: &str| {
        format!("`{name}`: {:.4} .. {:.4} {unit} ({n} nodes)", r[0], r[1])
    };
    let _ = writeln!(t, "{} ({})", info.file, info.format);
    let _ = writeln!(t, "velocity: u = `{}`, v = `{}`", info.u, info.v);
    let _ = writeln!(t, "dimensions: {}", info.dimensions.join(", "));
    let _ = writeln!(t, "layout: {}", info.layout);
    if let Some([source, definition]) = &info.mapping {
        let _ = writeln!(t, "grid mapping: {source}: {definition}");
    }
    let _ = writeln!(t, "components: {}", info.components);
    let [ux, uy] = &info.axis_units;
    let _ = writeln!(
        t,
        "  x {}",
        axis(&info.x_axis, info.x_range, info.nodes[0], ux)
    );
    let _ = writeln!(
        t,
        "  y {}",
        axis(&info.y_axis, info.y_range, info.nodes[1], uy)
    );
    if let Some(d) = info.depth_levels {
        let _ = writeln!(
            t,
            "depth levels: {d} (reported at depth_index {})",
            a.depth_index
        );
    }
    if let Some((name, count)) = &info.members {
        let _ = writeln!(
            t,
            "ensemble: {count} members along `{name}` (MODEL.md §20; land and speed are the \
             first member's): a scenario naming this file as current.grid.file plans on all"
        );
    }
    match &info.time_range {
        Some([a0, a1]) => {
            let _ = writeln!(t, "time: {} frames, {a0} .. {a1}", info.frames);
        }
        None => {
            let _ = writeln!(t, "time: none (steady)");
        }
    }
    if let Some([[lo0, lo1], [la0, la1]]) = info.lonlat_extent {
        let _ = writeln!(
            t,
            "lon/lat extent: lon {lo0:.4} .. {lo1:.4}, lat {la0:.4} .. {la1:.4}"
        );
    }
    if !info.sea_lonlat.is_empty() {
        let points: Vec<String> = (info.sea_lonlat.iter())
            .map(|[lon, lat]| format!("[{lon:.4}, {lat:.4}]"))
            .collect();
        let _ = writeln!(
            t,
            "at sea, for mission.start_lonlat / goal_lonlat: {}",
            points.join(", ")
        );
    }
    let _ = writeln!(t, "land: {:.1} % of nodes", 100.0 * info.land_fraction);
    let _ = writeln!(t, "peak speed: {:.3} m/s", info.peak_speed_mps);
    let _ = writeln!(t, "other variables: {}", info.variables.join("; "));
    emit(None, &t)
}
