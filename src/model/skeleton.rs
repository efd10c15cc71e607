//! A scenario skeleton for a forecast file (`asdplan grid-info FILE --scenario`): the domain
//! placed on the grid, a start and a goal inside it, the file's first frame as the start
//! time; what a user edits rather than writes from nothing.
//!
//! The skeleton is checked by loading it as any scenario is (MODEL.md §13, §15, §17); on a
//! curvilinear grid the domain is shrunk about the grid's centre until the grid covers it.

use std::fmt::Write as _;
use std::path::Path;

use crate::model::field::netcdf::GridInfo;
use crate::model::geo::EARTH_RADIUS_M;
use crate::model::scenario::{Scenario, ScenarioError};

/// The skeleton's TOML, `file` written as given (a path relative to where the skeleton will
/// be saved, `folder`, in which it is checked).
pub fn skeleton(info: &GridInfo, file: &str, folder: &Path) -> Result<String, ScenarioError> {
    let check = folder.join("skeleton.toml");
    let mut last = None;
    // Insets of the grid's extent, per side: one node on a rectilinear grid, more on a
    // curvilinear one until the domain lies inside it.
    let insets: &[f64] = if info.curvilinear {
        &[0.1, 0.2, 0.3, 0.4]
    } else {
        &[0.0]
    };
    for &inset in insets {
        let text = draft(info, file, inset);
        match Scenario::from_toml(&text, &check) {
            Ok(_) => return Ok(text),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| ScenarioError::Invalid {
        path: check,
        key: "domain".into(),
        expected: "a domain on the grid".into(),
        got: "none".into(),
    }))
}

fn draft(info: &GridInfo, file: &str, inset: f64) -> String {
    let [x0, x1] = info.x_range;
    let [y0, y1] = info.y_range;
    let (nx, ny) = (info.nodes[0].max(2) as f64, info.nodes[1].max(2) as f64);
    // One node in from every edge, then `inset` of the extent.
    let (dx, dy) = ((x1 - x0) / (nx - 1.0), (y1 - y0) / (ny - 1.0));
    let lo = [x0 + dx + inset * (x1 - x0), y0 + dy + inset * (y1 - y0)];
    let hi = [x1 - dx - inset * (x1 - x0), y1 - dy - inset * (y1 - y0)];
    let mut t = String::new();
    let stem = Path::new(file)
        .file_stem()
        .map_or("forecast".into(), |s| s.to_string_lossy().into_owned());
    let _ = writeln!(t, "name = {stem:?}");
    let _ = writeln!(
        t,
        "description = \"A skeleton from `asdplan grid-info --scenario`: set the vehicle, the \
         start and the goal.\"\n"
    );
    let _ = writeln!(t, "[domain]");
    let (cell, width, height, place) = if info.geographic {
        let k = EARTH_RADIUS_M * std::f64::consts::PI / 180.0;
        let lat0: f64 = lo[1];
        let cell = round_to(dy * k, 10.0).max(10.0);
        let w = ((hi[0] - lo[0]) * k * lat0.to_radians().cos() / cell).floor();
        let h = ((hi[1] - lo[1]) * k / cell).floor();
        let place = format!(
            "origin_lonlat = [{:.6}, {:.6}]  # lon, lat of cell (0, 0)",
            lo[0], lo[1]
        );
        (cell, w, h, place)
    } else {
        let m = if info.axis_units[0] == "km" {
            1000.0
        } else {
            1.0
        };
        let cell = round_to(dx * m, 1.0).max(1.0);
        let w = ((hi[0] - lo[0]) * m / cell).floor();
        let h = ((hi[1] - lo[1]) * m / cell).floor();
        let place = format!(
            "origin_xy = [{:.1}, {:.1}]  # the grid's X, Y (m) of cell (0, 0)",
            lo[0] * m,
            lo[1] * m
        );
        (cell, w, h, place)
    };
    let (w, h) = (width.max(2.0), height.max(2.0));
    let _ = writeln!(
        t,
        "width = {w:.1}\nheight = {h:.1}\ncell_size_m = {cell:.1}\n{place}\n"
    );
    let _ = writeln!(t, "[vehicle]\nspeed_mps = 1.0\n");
    let _ = writeln!(t, "[mission]");
    let _ = writeln!(
        t,
        "start = [{:.1}, {:.1}]\ngoal = [{:.1}, {:.1}]",
        (0.1 * w).round(),
        (0.1 * h).round(),
        (0.9 * w).round(),
        (0.9 * h).round()
    );
    if let Some([first, _]) = &info.time_range {
        match first.split_once(" s (plain seconds") {
            Some((secs, _)) => {
                let _ = writeln!(t, "start_time = {secs}  # seconds on the file's time axis");
            }
            None => {
                let _ = writeln!(t, "start_time = {first:?}  # the first frame");
            }
        }
    }
    let _ = writeln!(t, "\n[path]\ncontrol_points = 6\nknots = 600\n");
    let _ = writeln!(t, "[current.grid]\nfile = {file:?}");
    if info.depth_levels.is_some() {
        let _ = writeln!(
            t,
            "depth_index = 0  # the first depth level (the surface on s-levels)"
        );
    }
    t
}

fn round_to(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}
