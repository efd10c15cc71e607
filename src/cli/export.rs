//! `asdplan export`: a plan's path or a mission's track as GeoJSON, GPX, ROS, MOOS-IvP or
//! CSV waypoints, thinned within a stated distance of the path.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use clap::{Args, ValueEnum};

use asdplan::output::export::{Format, Waypoints};

use super::emit;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FormatArg {
    /// RFC 7946 FeatureCollection: the path as a LineString in [lon, lat], S and D as Points.
    Geojson,
    /// GPX 1.1 track, with times when the scenario has a start time.
    Gpx,
    /// ROS nav_msgs/Path as YAML, metres in the local ENU frame at the origin.
    Ros,
    /// MOOS-IvP BHV_Waypoint block, `points = x,y:x,y:...` in local metres.
    Moos,
    /// lon,lat,x_m,y_m,eta_s,heading_deg (lon, lat empty without `domain.origin_lonlat`),
    /// then depth_m in 3-D and speed_mps where speed is a gene.
    Csv,
}

impl FormatArg {
    fn lib(self) -> Format {
        match self {
            FormatArg::Geojson => Format::GeoJson,
            FormatArg::Gpx => Format::Gpx,
            FormatArg::Ros => Format::Ros,
            FormatArg::Moos => Format::Moos,
            FormatArg::Csv => Format::Csv,
        }
    }
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// A `plan` result.json (`--algo graph`'s too) or a `mission` mission.json.
    pub result: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: FormatArg,
    /// Keep a waypoint at least every this many metres along the path.
    #[arg(long, value_name = "METRES")]
    pub every_m: Option<f64>,
    /// Drop waypoints while the path stays within this distance of the full one (metres;
    /// 0 keeps every point).
    #[arg(long, value_name = "METRES", default_value_t = 1.0)]
    pub tolerance_m: f64,
    /// Write here (atomically) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: ExportArgs) -> Result<()> {
    for (flag, v) in [
        ("--every-m", a.every_m.unwrap_or(1.0)),
        ("--tolerance-m", a.tolerance_m),
    ] {
        if !(v.is_finite() && v >= 0.0) || (flag == "--every-m" && v <= 0.0) {
            anyhow::bail!("{flag}: expected a positive number of metres, got {v}");
        }
    }
    let name = a.result.display().to_string();
    let text =
        std::fs::read_to_string(&a.result).with_context(|| format!("{name}: cannot read"))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{name}: not JSON"))?;
    let mut w = Waypoints::from_value(v).with_context(|| name.clone())?;
    let n = w.points_m.len();
    let worst = w.thin(a.every_m, a.tolerance_m);
    let out = w.render(a.format.lib()).with_context(|| name.clone())?;
    emit(a.out.as_deref(), &out)?;
    if let Some(p) = &a.out {
        eprintln!(
            "wrote {}: {} of {n} points, within {worst:.3} m of the path",
            p.display(),
            w.points_m.len()
        );
    }
    Ok(())
}
