//! Scenario files (MODEL.md §13): TOML in, a validated [`Scenario`] out.
//!
//! Parsing happens in two stages, as ripgrep does with its flags: serde reads the text into
//! [`RawScenario`] (unknown keys rejected, types checked), then [`RawScenario::validate`]
//! checks every value and resolves defaults. Everything downstream takes a [`Scenario`] and
//! never re-checks it.

use crate::model::endurance::{Endurance, Power};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::model::field::netcdf::StartTime;
use crate::model::field::{CurrentSource, Vortex};

/// A scenario that failed to load. Every variant names the file; value errors also name the
/// key (dotted, with array indices: `obstacles[1].sigma`) and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The I/O error is printed in the message, not chained as a source, so that `{:#}`
    /// prints it once.
    #[error("{}: cannot read the file: {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{}: key `{key}`: {message}", path.display())]
    Parse {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("{}: key `{key}`: expected {expected}, got {got}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        expected: String,
        got: String,
    },
    /// A `[current.grid]` that cannot be used; `key` is a scenario key or a NetCDF variable
    /// of `files`, the grid files it reads (named where the key is a variable, which is in
    /// one of them; a scenario key's message names what it is about).
    #[error(
        "{}: {}{cause}",
        path.display(),
        if cause.key.starts_with("current.") || cause.key.starts_with("domain.")
            || cause.key.starts_with("mission.") {
            String::new()
        } else {
            format!(
                "reading {}: ",
                files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
            )
        }
    )]
    Grid {
        path: PathBuf,
        files: Vec<PathBuf>,
        cause: crate::model::field::netcdf::GridError,
    },
}

/// The file as written, before any value is checked. Field names are the TOML keys.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub domain: RawDomain,
    pub vehicle: RawVehicle,
    pub mission: RawMission,
    pub path: RawPath,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<RawCurrent>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<RawObstacle>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDomain {
    pub width: f64,
    pub height: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size_m: Option<f64>,
    /// `[lon, lat]` degrees of cell (0, 0) (MODEL.md §15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_lonlat: Option<[f64; 2]>,
    /// `[X, Y]` metres of cell (0, 0) on a projected grid's own axes (MODEL.md §17).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_xy: Option<[f64; 2]>,
    /// `Z`, metres: the scenario is 3-D, depths in `[0, Z]` positive down (MODEL.md §19).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVehicle {
    pub speed_mps: f64,
    /// The steepest a 3-D path may climb or dive, degrees (default 30; MODEL.md §19).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pitch_deg: Option<f64>,
    /// `[vehicle.power]`: the power model energy is measured by (MODEL.md §21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power: Option<RawPower>,
    /// The energy a path may spend, Wh (needs `[vehicle.power]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_wh: Option<f64>,
    /// `[V_min, V_max]`, m/s: speed as a decision, a gene per control point (MODEL.md §21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_range_mps: Option<[f64; 2]>,
}

/// `[vehicle.power]`: `P(V) = hotel_w + k V^3` with `propulsion_w` at `vehicle.speed_mps`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPower {
    pub hotel_w: f64,
    pub propulsion_w: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMission {
    /// Cells; or `start_lonlat` (exactly one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<[f64; 2]>,
    /// `[lon, lat]` degrees, converted by the projection about `domain.origin_lonlat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_lonlat: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_lonlat: Option<[f64; 2]>,
    /// UTC, ISO 8601, or seconds on a time axis with no date; only with `[current.grid]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_time: Option<RawStartTime>,
    /// Depths of S and D, metres (default 0; 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_depth_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_depth_m: Option<f64>,
    /// The latest arrival, seconds after the start (MODEL.md §21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline_s: Option<f64>,
}

/// `mission.start_time`: a date (`"2026-12-13T06:00:00Z"`), or a number, seconds on a grid
/// time axis in plain seconds with no date (MODEL.md §17).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RawStartTime {
    Date(String),
    Seconds(f64),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPath {
    pub control_points: i64,
    pub knots: i64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degree: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<[f64; 2]>,
    /// The depth genes' bounds, metres (default `[0, Z]`; 3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_bounds_m: Option<[f64; 2]>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCurrent {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub background_mps: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub vortices: Vec<RawVortex>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<RawGrid>,
    /// `H`, metres: vortices and background scaled by `exp(-z / H)` (3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decay_depth_m: Option<f64>,
}

/// `[current.grid]` (MODEL.md §15).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGrid {
    /// Relative to the scenario file's folder; or `members`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<GridFiles>,
    /// An ensemble (MODEL.md §20): each member's file (or files, as `file`), on the same
    /// grid and time axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub members: Option<Vec<GridFiles>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_index: Option<i64>,
}

/// `current.grid.file`: one NetCDF file, or a forecast in several, read as one time series
/// in the order given (MODEL.md §17).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GridFiles {
    One(String),
    Many(Vec<String>),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVortex {
    pub center: [f64; 2],
    pub strength: f64,
    pub radius: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    /// Cells; or `center_lonlat` (exactly one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_lonlat: Option<[f64; 2]>,
    pub sigma: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub growth_mps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_mps: Option<[f64; 2]>,
    /// `[z_top, z_bottom]`, metres: the obstacle only between these depths (3-D only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<[f64; 2]>,
}

/// The rectangle `[0, width] x [0, height]` in cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    pub width: f64,
    pub height: f64,
    pub cell_size_m: f64,
}

/// The longest domain diagonal a scenario may have, metres.
pub const MAX_DIAGONAL_M: f64 = 1e8;

impl Domain {
    /// The closed rectangle: a point on the edge is inside (MODEL.md §6).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= 0.0 && p[0] <= self.width && p[1] >= 0.0 && p[1] <= self.height
    }
}

/// The B-spline family every candidate path belongs to (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSpec {
    /// `m`, the free control points between S and D.
    pub control_points: usize,
    /// `N`, the internal knots the spline is sampled at.
    pub knots: usize,
    /// The degree asked for; the spline uses `min(degree, m + 1)`.
    pub degree: usize,
    /// Bearing bounds from north, clockwise, in degrees (resolved default applied).
    pub theta_deg: [f64; 2],
}

impl PathSpec {
    /// The degree actually used, `k = min(degree, m + 1)`.
    pub fn effective_degree(&self) -> usize {
        self.degree.min(self.control_points + 1)
    }
    /// Path points `K_0..K_{N+1}`.
    pub fn points(&self) -> usize {
        self.knots + 2
    }
    /// Straight segments between path points.
    pub fn segments(&self) -> usize {
        self.knots + 1
    }
}

/// An obstacle whose position is uncertain (MODEL.md §5), in scenario units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre at t = 0, cells.
    pub center: [f64; 2],
    /// Standard deviation, cells.
    pub sigma: f64,
    /// Radius growth, m/s.
    pub growth_mps: f64,
    /// Velocity of the centre, m/s east/north.
    pub velocity_mps: [f64; 2],
    /// `[z_top, z_bottom]`, metres, where it holds only between two depths (MODEL.md §19);
    /// `None`: at every depth (a vertical cylinder in 3-D).
    pub depth_m: Option<[f64; 2]>,
}

impl Obstacle {
    /// The obstacle in the units the evaluators use (cells and cells per second).
    pub fn in_cells(&self, cell_size_m: f64) -> MovingDisc {
        MovingDisc {
            center: self.center,
            velocity: [
                self.velocity_mps[0] / cell_size_m,
                self.velocity_mps[1] / cell_size_m,
            ],
            radius0: 2.0 * self.sigma,
            growth: self.growth_mps / cell_size_m,
            depth_m: self.depth_m,
        }
    }

    /// Centre (cells) and radius (cells) of the disc at time `t_s`.
    pub fn disc_at(&self, t_s: f64, cell_size_m: f64) -> ([f64; 2], f64) {
        self.in_cells(cell_size_m).at(t_s)
    }
}

/// An obstacle's disc in evaluation units: cells, and cells per second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingDisc {
    pub center: [f64; 2],
    pub velocity: [f64; 2],
    pub radius0: f64,
    pub growth: f64,
    /// `[z_top, z_bottom]`, metres (3-D only); `None`: every depth.
    pub depth_m: Option<[f64; 2]>,
}

impl MovingDisc {
    /// Centre (cells) and radius (cells) at time `t` (MODEL.md §5).
    #[inline]
    pub fn at(&self, t: f64) -> ([f64; 2], f64) {
        (
            [
                self.center[0] + self.velocity[0] * t,
                self.center[1] + self.velocity[1] * t,
            ],
            self.radius0 + self.growth * t,
        )
    }

    /// The fastest any point of its edge moves, cells/s (`|v| + growth`): how far the
    /// disc can reach in a given time.
    pub fn edge_speed(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1]) + self.growth
    }

    /// Whether depth `z` (metres) is within its depth range (always, without one).
    #[inline]
    pub fn spans(&self, z: f64) -> bool {
        self.depth_m
            .is_none_or(|[top, bottom]| z >= top && z <= bottom)
    }

    /// Whether it moves or grows, so that when the vehicle passes matters.
    pub fn is_dynamic(&self) -> bool {
        self.growth != 0.0 || self.velocity != [0.0, 0.0]
    }
}

/// A 3-D scenario's depths (MODEL.md §19), metres, positive down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Depth {
    /// `Z`: the domain is `[0, width] x [0, height] x [0, Z]`.
    pub depth_m: f64,
    pub start_m: f64,
    pub goal_m: f64,
    /// `vehicle.max_pitch_deg`.
    pub max_pitch_deg: f64,
    /// `current.decay_depth_m`: the analytic current scaled by `exp(-z / H)`.
    pub decay_m: Option<f64>,
    /// `path.depth_bounds_m`: the depth genes' bounds.
    pub bounds_m: [f64; 2],
}

/// MODEL.md §19's default pitch limit, degrees.
pub const DEFAULT_MAX_PITCH_DEG: f64 = 30.0;

impl Depth {
    /// `tan(max_pitch)`: a segment with `|dz| > h tan(max_pitch)` is too steep.
    pub fn tan_pitch(&self) -> f64 {
        self.max_pitch_deg.to_radians().tan()
    }

    /// The factor on the analytic current at depth `z` metres: `exp(-z / H)`, or 1.
    #[inline]
    pub fn decay(&self, z: f64) -> f64 {
        self.decay_m.map_or(1.0, |h| (-z / h).exp())
    }
}

/// A validated scenario. Construct it with [`Scenario::load`] or [`RawScenario::validate`].
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: Option<String>,
    pub domain: Domain,
    pub speed_mps: f64,
    /// Start S, cells.
    pub start: [f64; 2],
    /// Destination D, cells.
    pub goal: [f64; 2],
    pub path: PathSpec,
    pub current: CurrentSource,
    pub obstacles: Vec<Obstacle>,
    /// The third dimension, for a 3-D scenario (`domain.depth_m`, MODEL.md §19).
    pub depth: Option<Depth>,
    /// The power model, battery and deadline (MODEL.md §21); none of them by default.
    pub endurance: Endurance,
    /// `[lon, lat]` of cell (0, 0), where the scenario gives it (MODEL.md §15).
    pub origin_lonlat: Option<[f64; 2]>,
    /// How its cells become lon/lat: §15's frame about the origin, or the grid's mapping
    /// (§17); `None` where neither is known.
    pub georef: Option<crate::model::geo::Georef>,
    /// The mission's start as an absolute time (s since 1970, UTC), where a grid gives one.
    pub start_epoch: Option<f64>,
    /// SHA-256 (hex) of the TOML text it was read from; `None` for one built in code.
    /// Results record it, so a result names the exact file that made it.
    pub source_sha256: Option<String>,
    /// The path it was read from, as given; results name it.
    pub source_file: Option<PathBuf>,
}

/// The scenario a result came from, identified by content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioId {
    pub name: String,
    pub file: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
    /// The NetCDF file of its gridded current and that file's SHA-256 (MODEL.md §15).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_sha256: Option<String>,
    /// What exports need to put a result on the globe (MODEL.md §15): the metres per
    /// cell, `[lon, lat]` of cell (0, 0) and the mission's start (UTC), where known.
    pub cell_size_m: f64,
    pub speed_mps: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin_lonlat: Option<[f64; 2]>,
    /// The grid's map projection as a PROJ definition and where cell (0, 0) is on it
    /// (MODEL.md §17): on such a grid lon/lat go through it, not §15's frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proj: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_xy: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_time: Option<String>,
}

impl ScenarioId {
    /// The id of `scenario` (its file and hash as they were when it was read).
    pub fn of(scenario: &Scenario) -> ScenarioId {
        ScenarioId {
            name: scenario.name.clone(),
            file: (scenario.source_file.as_ref())
                .map_or(String::new(), |p| p.display().to_string()),
            sha256: scenario.source_sha256.clone().unwrap_or_default(),
            grid_file: (scenario.current.grid.as_ref()).map(|g| {
                let names: Vec<String> = g
                    .origin
                    .files
                    .iter()
                    .map(|f| f.display().to_string())
                    .collect();
                names.join(", ")
            }),
            grid_sha256: scenario.grid_sha256(),
            cell_size_m: scenario.domain.cell_size_m,
            speed_mps: scenario.speed_mps,
            origin_lonlat: scenario.origin_lonlat,
            proj: (scenario.georef.as_ref())
                .and_then(|g| g.proj_definition())
                .map(str::to_owned),
            origin_xy: match &scenario.georef {
                Some(crate::model::geo::Georef::Mapped { origin_xy, .. }) => Some(*origin_xy),
                _ => None,
            },
            start_time: scenario
                .start_epoch
                .map(crate::model::field::cftime::format),
        }
    }
}

/// Sanity ceilings that keep a typo from asking for terabytes.
const MAX_KNOTS: i64 = 10_000_000;
const MAX_CONTROL_POINTS: i64 = 10_000;

/// Which frames of a time-varying grid to read (MODEL.md §17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frames {
    /// From the start to the last: whatever paths are timed.
    #[default]
    All,
    /// From the start through the first frame past the bound on the planner's paths
    /// ([`crate::model::reach::arrival_bound_m`]): a long forecast costs no memory beyond the
    /// mission. A path the bound does not cover (the graph baseline's) is told by
    /// [`Scenario::passed_frames_read`].
    ToArrivalBound,
}

impl Scenario {
    /// Read and validate a scenario file, every frame of its grid.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::load_with(path, Frames::All)
    }

    /// Read and validate a scenario file, the frames of its grid that `frames` asks for.
    pub fn load_with(path: &Path, frames: Frames) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|cause| ScenarioError::Io {
            path: path.to_owned(),
            cause,
        })?;
        Scenario::from_toml_with(&text, path, frames)
    }

    /// Parse and validate scenario text; `path` only labels the errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_with(text, path, Frames::All)
    }

    /// [`Scenario::from_toml`], reading the frames `frames` asks for.
    pub fn from_toml_with(
        text: &str,
        path: &Path,
        frames: Frames,
    ) -> Result<Scenario, ScenarioError> {
        use sha2::{Digest, Sha256};
        let mut s = RawScenario::from_toml(text, path)?.validate_with(path, frames)?;
        // S and D at sea: checked on the scenario whole (its current read), after the rest.
        let (zs, zg) = s.depth.map_or((0.0, 0.0), |d| (d.start_m, d.goal_m));
        for (key, p, z) in [("mission.start", s.start, zs), ("mission.goal", s.goal, zg)] {
            if let Some((expected, got)) = crate::model::water::refusal(&s, p, z) {
                return Err(Validator { path }.invalid(key, expected, got));
            }
        }
        let digest = Sha256::digest(text.as_bytes());
        s.source_sha256 = Some(crate::model::field::netcdf::hex(&digest));
        s.source_file = Some(path.to_owned());
        Ok(s)
    }

    /// Coordinates per control point: `[x, y]`, with `z` (metres) in a 3-D scenario, with
    /// `v` (m/s) last where speed is a gene (`vehicle.speed_range_mps`, MODEL.md §21).
    pub fn dims(&self) -> usize {
        2 + usize::from(self.depth.is_some())
            + usize::from(self.endurance.speed_range_mps.is_some())
    }

    /// This scenario at its top speed: where speed is a gene (MODEL.md §21), flown at
    /// `V_max` with no speed genes, battery or deadline (the time-optimal references'
    /// problem); else itself.
    pub fn at_top_speed(&self) -> Scenario {
        let mut s = self.clone();
        if let Some([_, top]) = self.endurance.speed_range_mps {
            s.speed_mps = top;
            s.endurance = Endurance {
                power: self.endurance.power,
                ..Endurance::default()
            };
        }
        s
    }

    /// Straight-line distance S to D, metres (`l` of MODEL.md §1; horizontal in 3-D, as
    /// the schemes' `s` is).
    pub fn straight_distance_m(&self) -> f64 {
        let dx = self.goal[0] - self.start[0];
        let dy = self.goal[1] - self.start[1];
        (dx * dx + dy * dy).sqrt() * self.domain.cell_size_m
    }

    /// The obstacles whose disc holds D at the time a vehicle going straight at full speed
    /// would arrive (`l / V`): a path can only end there when the obstacle has moved or
    /// shrunk by its real arrival, so planners warn before they start.
    pub fn obstacles_on_goal(&self) -> Vec<usize> {
        let t = self.straight_distance_m() / self.speed_mps;
        let c = self.domain.cell_size_m;
        self.obstacles
            .iter()
            .enumerate()
            .filter(|(_, o)| {
                let (mu, r) = o.in_cells(c).at(t);
                (self.goal[0] - mu[0]).hypot(self.goal[1] - mu[1]) <= r
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// Whether a path was timed after the last frame read while later frames were left
    /// unread ([`Frames::ToArrivalBound`]): its time may differ from one on every frame, and
    /// the work should be done again on [`Frames::All`].
    pub fn passed_frames_read(&self) -> bool {
        let c = &self.current;
        let members = c.members.as_ref().map_or(&[][..], |m| m.as_slice());
        (c.grid.iter().chain(members)).any(|g| g.passed_frames_read())
    }

    /// SHA-256 of the NetCDF file of a gridded current, where there is one.
    pub fn grid_sha256(&self) -> Option<String> {
        self.current.grid.as_ref().map(|g| g.origin.sha256.clone())
    }

    /// Whether anything changes with time: the current's frames, or an obstacle that moves
    /// or grows.
    pub fn is_time_varying(&self) -> bool {
        !self.current.is_steady()
            || (self.obstacles.iter()).any(|o| o.growth_mps != 0.0 || o.velocity_mps != [0.0, 0.0])
    }

    /// Bearing of D from S, degrees from north, clockwise.
    pub fn goal_bearing_deg(&self) -> f64 {
        bearing_deg(self.start, self.goal)
    }
}

impl Domain {
    /// The diagonal, metres.
    pub fn diagonal_m(&self) -> f64 {
        self.width.hypot(self.height) * self.cell_size_m
    }
}

fn bearing_deg(from: [f64; 2], to: [f64; 2]) -> f64 {
    (to[0] - from[0]).atan2(to[1] - from[1]).to_degrees()
}

impl RawScenario {
    /// Deserialize TOML text, naming the offending key on a type error or unknown key.
    pub fn from_toml(text: &str, path: &Path) -> Result<RawScenario, ScenarioError> {
        let parse_err = |key: String, message: String| ScenarioError::Parse {
            path: path.to_owned(),
            key,
            message,
        };
        let de = toml::Deserializer::parse(text)
            .map_err(|e| parse_err("(syntax)".into(), describe_toml_error(text, &e)))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let key = if key == "." {
                "(top level)".into()
            } else {
                key
            };
            parse_err(key, describe_toml_error(text, &e.into_inner()))
        })
    }

    /// The third dimension (MODEL.md §19) where `domain.depth_m` is given; without it, an
    /// error for any key that only a 3-D scenario has.
    fn depth(&self, v: &Validator) -> Result<Option<Depth>, ScenarioError> {
        let current = self.current.as_ref();
        let Some(z) = self.domain.depth_m else {
            let mut three_d = vec![
                (
                    "vehicle.max_pitch_deg",
                    self.vehicle.max_pitch_deg.is_some(),
                ),
                (
                    "mission.start_depth_m",
                    self.mission.start_depth_m.is_some(),
                ),
                ("mission.goal_depth_m", self.mission.goal_depth_m.is_some()),
                ("path.depth_bounds_m", self.path.depth_bounds_m.is_some()),
                (
                    "current.decay_depth_m",
                    current.is_some_and(|c| c.decay_depth_m.is_some()),
                ),
            ];
            let obstacle_keys: Vec<String> = (0..self.obstacles.len())
                .map(|i| format!("obstacles[{i}].depth_m"))
                .collect();
            for (k, o) in obstacle_keys.iter().zip(&self.obstacles) {
                three_d.push((k, o.depth_m.is_some()));
            }
            if let Some((key, _)) = three_d.iter().find(|k| k.1) {
                return Err(v.invalid(
                    key,
                    "domain.depth_m beside it: the key belongs to a 3-D scenario (MODEL.md §19)",
                    "a 2-D scenario (no domain.depth_m)".into(),
                ));
            }
            return Ok(None);
        };
        let z = v.positive("domain.depth_m", z)?;
        if let Some(g) = current.and_then(|c| c.grid.as_ref())
            && g.depth_index.is_some()
        {
            return Err(v.invalid(
                "current.grid.depth_index",
                "no depth_index in a 3-D scenario: the path's own depth picks the levels \
                 (MODEL.md §19)",
                format!("{:?}", g.depth_index),
            ));
        }
        let within = |key: &str, x: f64| -> Result<f64, ScenarioError> {
            let x = v.finite(key, x)?;
            if (0.0..=z).contains(&x) {
                Ok(x)
            } else {
                Err(v.invalid(
                    key,
                    format!("a depth in [0, domain.depth_m = {z}] metres"),
                    x.to_string(),
                ))
            }
        };
        let start_m = within(
            "mission.start_depth_m",
            self.mission.start_depth_m.unwrap_or(0.0),
        )?;
        let goal_m = within(
            "mission.goal_depth_m",
            self.mission.goal_depth_m.unwrap_or(0.0),
        )?;
        let max_pitch_deg = match self.vehicle.max_pitch_deg {
            Some(p) => {
                let p = v.finite("vehicle.max_pitch_deg", p)?;
                if !(p > 0.0 && p < 90.0) {
                    return Err(v.invalid(
                        "vehicle.max_pitch_deg",
                        "degrees in (0, 90)",
                        p.to_string(),
                    ));
                }
                p
            }
            None => DEFAULT_MAX_PITCH_DEG,
        };
        let decay_m = match current.and_then(|c| c.decay_depth_m) {
            Some(h) => Some(v.positive("current.decay_depth_m", h)?),
            None => None,
        };
        let bounds_m = match self.path.depth_bounds_m {
            Some([lo, hi]) => {
                let lo = within("path.depth_bounds_m[0]", lo)?;
                let hi = within("path.depth_bounds_m[1]", hi)?;
                if lo > hi {
                    return Err(v.invalid(
                        "path.depth_bounds_m",
                        "[lower, upper] metres with lower <= upper",
                        format!("{:?}", [lo, hi]),
                    ));
                }
                [lo, hi]
            }
            None => [0.0, z],
        };
        Ok(Some(Depth {
            depth_m: z,
            start_m,
            goal_m,
            max_pitch_deg,
            decay_m,
            bounds_m,
        }))
    }

    /// `[vehicle.power]`, `vehicle.battery_wh` and `mission.deadline_s` (MODEL.md §21).
    fn endurance(&self, v: &Validator, speed_mps: f64) -> Result<Endurance, ScenarioError> {
        let power = match &self.vehicle.power {
            Some(p) => {
                let hotel_w = v.non_negative("vehicle.power.hotel_w", p.hotel_w)?;
                let propulsion_w = v.positive("vehicle.power.propulsion_w", p.propulsion_w)?;
                Some(Power::new(hotel_w, propulsion_w, speed_mps))
            }
            None => None,
        };
        let battery_wh = match self.vehicle.battery_wh {
            Some(_) if power.is_none() => {
                return Err(v.invalid(
                    "vehicle.battery_wh",
                    "[vehicle.power] beside it: a battery is spent by the power model \
                     (MODEL.md §21)",
                    "no [vehicle.power]".into(),
                ));
            }
            Some(b) => Some(v.positive("vehicle.battery_wh", b)?),
            None => None,
        };
        let deadline_s = match self.mission.deadline_s {
            Some(d) => Some(v.positive("mission.deadline_s", d)?),
            None => None,
        };
        let speed_range_mps = match self.vehicle.speed_range_mps {
            Some([lo, hi]) => {
                let lo = v.positive("vehicle.speed_range_mps[0]", lo)?;
                let hi = v.positive("vehicle.speed_range_mps[1]", hi)?;
                if lo > hi {
                    return Err(v.invalid(
                        "vehicle.speed_range_mps",
                        "[V_min, V_max] m/s with 0 < V_min <= V_max",
                        format!("{:?}", [lo, hi]),
                    ));
                }
                Some([lo, hi])
            }
            None => None,
        };
        Ok(Endurance {
            power,
            battery_wh,
            deadline_s,
            speed_range_mps,
        })
    }

    /// TOML text of this scenario, in the §13 layout.
    pub fn to_toml(&self) -> String {
        // Strings, numbers, arrays and tables with string keys: TOML can hold all of them.
        toml::to_string(self).expect("a RawScenario always serializes")
    }

    /// Check every value (MODEL.md §13) and resolve the defaults.
    pub fn validate(&self, path: &Path) -> Result<Scenario, ScenarioError> {
        self.validate_with(path, Frames::All)
    }

    /// [`RawScenario::validate`], reading the frames `frames` asks for.
    pub fn validate_with(&self, path: &Path, frames: Frames) -> Result<Scenario, ScenarioError> {
        let v = Validator { path };
        let (domain, origin_lonlat) = self.domain_section(&v)?;
        let speed_mps = v.positive("vehicle.speed_mps", self.vehicle.speed_mps)?;
        let (m, knots, degree) = self.path_section(&v)?;
        let mut current = self.analytic_current(&v)?;
        let start_time = self.start_time(&v)?;
        let origin_xy = self.origin_xy(&v)?;
        // Before the grid is read: a 3-D scenario refuses one (for now) without opening it.
        let depth = self.depth(&v)?;
        let endurance = self.endurance(&v, speed_mps)?;
        // The slowest the vehicle may fly bounds how late it arrives, so how many frames
        // a plan may read.
        let slowest_mps = endurance
            .speed_range_mps
            .map_or(speed_mps, |r| r[0].min(speed_mps));
        let placed = Placement {
            domain: &domain,
            origin_lonlat,
            origin_xy,
            start_time,
            bound: (frames == Frames::ToArrivalBound).then(|| {
                crate::model::field::netcdf::ArrivalBound {
                    length_m: crate::model::reach::arrival_bound_m(m, domain.diagonal_m()),
                    speed_mps: slowest_mps - current.speed_bound_mps(),
                }
            }),
        };
        let start_epoch = self.read_grid(&v, &placed, depth.is_some(), &mut current)?;
        let georef = georef_of(&current, origin_lonlat, domain.cell_size_m);
        let mission = &self.mission;
        let start = v.endpoint(
            "mission.start",
            mission.start,
            mission.start_lonlat,
            georef.as_ref(),
            &domain,
        )?;
        let goal = v.endpoint(
            "mission.goal",
            mission.goal,
            mission.goal_lonlat,
            georef.as_ref(),
            &domain,
        )?;
        if start == goal {
            return Err(v.invalid(
                "mission.goal",
                "a point distinct from mission.start",
                format!("{goal:?}"),
            ));
        }
        let theta_deg = self.bearings(&v, start, goal)?;
        let start_z = depth.map_or(0.0, |d| d.start_m);
        let obstacles = (self.obstacles.iter().enumerate())
            .map(|(i, o)| o.validated(&v, i, georef.as_ref(), domain.cell_size_m, start, start_z))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Scenario {
            name: self.name.clone(),
            description: self.description.clone(),
            domain,
            speed_mps,
            start,
            goal,
            path: PathSpec {
                control_points: m,
                knots,
                degree,
                theta_deg,
            },
            current,
            obstacles,
            depth,
            endurance,
            origin_lonlat,
            georef,
            start_epoch,
            source_sha256: None,
            source_file: None,
        })
    }

    /// `[domain]` without its `origin_xy` (which needs the grid): the domain and its
    /// `origin_lonlat`.
    fn domain_section(&self, v: &Validator) -> Result<(Domain, Option<[f64; 2]>), ScenarioError> {
        let width = v.positive("domain.width", self.domain.width)?;
        let height = v.positive("domain.height", self.domain.height)?;
        let cell_size_m = match self.domain.cell_size_m {
            Some(c) => v.positive("domain.cell_size_m", c)?,
            None => 1000.0,
        };
        let domain = Domain {
            width,
            height,
            cell_size_m,
        };
        // Larger than the Earth is a typo, and no time along it may overflow to infinity
        // (the width, height and cell size are finite, so the diagonal is not NaN).
        if domain.diagonal_m() > MAX_DIAGONAL_M {
            return Err(v.invalid(
                "domain.cell_size_m",
                "a domain at most 100,000 km across (its width and height times cell_size_m)",
                format!("{width} x {height} cells of {cell_size_m} m"),
            ));
        }
        let origin_lonlat = match self.domain.origin_lonlat {
            Some(o) => {
                let lon = v.finite("domain.origin_lonlat[0]", o[0])?;
                let lat = v.finite("domain.origin_lonlat[1]", o[1])?;
                if !(-180.0..=360.0).contains(&lon) || lat.abs() >= 89.0 {
                    return Err(v.invalid(
                        "domain.origin_lonlat",
                        "[lon, lat] degrees with lon in -180..360 and |lat| < 89",
                        format!("{o:?}"),
                    ));
                }
                Some([lon, lat])
            }
            None => None,
        };
        Ok((domain, origin_lonlat))
    }

    /// `[path]`'s sizes: control points, knots, degree.
    fn path_section(&self, v: &Validator) -> Result<(usize, usize, usize), ScenarioError> {
        let m = v.int_range(
            "path.control_points",
            self.path.control_points,
            1,
            MAX_CONTROL_POINTS,
        )?;
        let knots = v.int_range("path.knots", self.path.knots, 1, MAX_KNOTS)?;
        let degree = match self.path.degree {
            Some(d) => v.int_range("path.degree", d, 1, 5)?,
            None => 3,
        };
        Ok((m, knots, degree))
    }

    /// `[current]`'s background and vortices (its grid is read by [`RawScenario::read_grid`]).
    fn analytic_current(&self, v: &Validator) -> Result<CurrentSource, ScenarioError> {
        let mut current = CurrentSource::default();
        if let Some(c) = &self.current {
            if let Some(bg) = c.background_mps {
                current.background_mps = [
                    v.finite("current.background_mps[0]", bg[0])?,
                    v.finite("current.background_mps[1]", bg[1])?,
                ];
            }
            for (i, vx) in c.vortices.iter().enumerate() {
                let key = |f: &str| format!("current.vortices[{i}].{f}");
                current.vortices.push(Vortex {
                    center: [
                        v.finite(&key("center[0]"), vx.center[0])?,
                        v.finite(&key("center[1]"), vx.center[1])?,
                    ],
                    strength: v.finite(&key("strength"), vx.strength)?,
                    radius: v.positive(&key("radius"), vx.radius)?,
                });
            }
        }
        Ok(current)
    }

    /// `mission.start_time`, which only a grid's frames give a meaning.
    fn start_time(&self, v: &Validator) -> Result<Option<StartTime>, ScenarioError> {
        Ok(match &self.mission.start_time {
            Some(given) => {
                if self.current.as_ref().is_none_or(|c| c.grid.is_none()) {
                    return Err(v.invalid(
                        "mission.start_time",
                        "a [current.grid] whose frames the start time refers to",
                        format!("{given:?} with no grid"),
                    ));
                }
                Some(match given {
                    RawStartTime::Date(text) if !names_its_zone(text) => {
                        return Err(v.invalid(
                            "mission.start_time",
                            "a date and time with its zone, ISO 8601 (e.g. \
                             \"2015-11-16T06:00:00Z\", or an offset such as +01:00): without \
                             one the instant is ambiguous, and it is never guessed",
                            format!("{text:?}"),
                        ));
                    }
                    RawStartTime::Date(text) => {
                        StartTime::Date(crate::model::field::cftime::parse_date(text).map_err(
                            |m| v.invalid("mission.start_time", "a UTC date and time, ISO 8601", m),
                        )?)
                    }
                    RawStartTime::Seconds(x) => {
                        StartTime::Seconds(v.finite("mission.start_time", *x)?)
                    }
                })
            }
            None => None,
        })
    }

    /// `domain.origin_xy`, which only a projected grid gives a meaning.
    fn origin_xy(&self, v: &Validator) -> Result<Option<[f64; 2]>, ScenarioError> {
        Ok(match self.domain.origin_xy {
            Some(o) => {
                if self.current.as_ref().is_none_or(|c| c.grid.is_none()) {
                    return Err(v.invalid(
                        "domain.origin_xy",
                        "a projected [current.grid] whose axes it places the domain on",
                        format!("{o:?} with no grid"),
                    ));
                }
                Some([
                    v.finite("domain.origin_xy[0]", o[0])?,
                    v.finite("domain.origin_xy[1]", o[1])?,
                ])
            }
            None => None,
        })
    }

    /// `[current.grid]` read into `current` (every level of a 3-D scenario, each frame it
    /// needs): the mission's absolute start, where the grid's time axis has a date.
    fn read_grid(
        &self,
        v: &Validator,
        placed: &Placement,
        three_d: bool,
        current: &mut CurrentSource,
    ) -> Result<Option<f64>, ScenarioError> {
        let Some(g) = self.current.as_ref().and_then(|c| c.grid.as_ref()) else {
            return Ok(None);
        };
        let path = v.path;
        let depth_index = match g.depth_index {
            Some(d) => v.int_range("current.grid.depth_index", d, 0, 1 << 20)?,
            None => 0,
        };
        let folder = path.parent().unwrap_or(Path::new("."));
        let domain = placed.domain;
        let paths = |f: &GridFiles| match f {
            GridFiles::One(f) => vec![folder.join(f)],
            GridFiles::Many(fs) => fs.iter().map(|f| folder.join(f)).collect(),
        };
        let members: Vec<Vec<PathBuf>> = match (&g.file, &g.members) {
            (Some(f), None) => vec![paths(f)],
            (None, Some(m)) if !m.is_empty() => m.iter().map(paths).collect(),
            _ => {
                return Err(v.invalid(
                    "current.grid",
                    "exactly one of `file` and a non-empty `members` (MODEL.md §20)",
                    "both or neither".into(),
                ));
            }
        };
        let mut request = crate::model::field::netcdf::GridRequest {
            files: members[0].clone(),
            u: g.u.clone(),
            v: g.v.clone(),
            depth_index,
            origin_lonlat: placed.origin_lonlat,
            origin_xy: placed.origin_xy,
            cell_size_m: domain.cell_size_m,
            extent: [domain.width, domain.height],
            start_time: placed.start_time,
            arrival_bound: placed.bound,
            member: None,
        };
        let files = request.files.clone();
        let grid_error = |cause| ScenarioError::Grid {
            path: path.to_owned(),
            files: files.clone(),
            cause,
        };
        let in_file = crate::model::field::reader::member_axis(&request).map_err(grid_error)?;
        if let Some((name, _)) = &in_file
            && g.members.is_some()
        {
            return Err(v.invalid(
                "current.grid.members",
                "files without a member dimension of their own (one file with it is \
                 `current.grid.file`)",
                format!("a member dimension `{name}` in {}", files[0].display()),
            ));
        }
        // A 3-D scenario reads every level (MODEL.md §19) and every frame.
        if three_d {
            request.arrival_bound = None;
            current.levels = Some(std::sync::Arc::new(
                read_levels(&mut request).map_err(grid_error)?,
            ));
        }
        // A 3-D grid's first level stands for the grid (origin, frames, files): read once.
        let grid = match current.levels.as_ref().and_then(|l| l.grids.first()) {
            Some(first) => first.clone(),
            None => std::sync::Arc::new(
                crate::model::field::reader::read(&request).map_err(grid_error)?,
            ),
        };
        // On an axis with no date the mission has no absolute start: outputs give times
        // from it.
        let start_epoch = grid.origin.dated.then_some(grid.origin.start_epoch);
        // Members from a list of files, or from the first file's member dimension.
        let rest: Vec<Member> = match in_file {
            Some((_, count)) => (1..count)
                .map(|k| Member {
                    key: "current.grid.file".into(),
                    files: members[0].clone(),
                    index: Some(k),
                })
                .collect(),
            None => (members.iter().enumerate().skip(1))
                .map(|(k, files)| Member {
                    key: format!("current.grid.members[{k}]"),
                    files: files.clone(),
                    index: None,
                })
                .collect(),
        };
        if g.members.is_some() || in_file.is_some() {
            read_ensemble(v, &mut request, grid, &rest, current)?;
        } else {
            current.grid = Some(grid);
        }
        Ok(start_epoch)
    }

    /// `path.theta_deg`, or the goal's bearing +/- 45 deg.
    fn bearings(
        &self,
        v: &Validator,
        start: [f64; 2],
        goal: [f64; 2],
    ) -> Result<[f64; 2], ScenarioError> {
        Ok(match self.path.theta_deg {
            Some(t) => {
                v.finite("path.theta_deg[0]", t[0])?;
                v.finite("path.theta_deg[1]", t[1])?;
                if t[0] >= t[1] || t[1] - t[0] > 360.0 {
                    return Err(v.invalid(
                        "path.theta_deg",
                        "[lower, upper] with lower < upper and at most 360 degrees wide",
                        format!("{t:?}"),
                    ));
                }
                t
            }
            None => {
                let b = bearing_deg(start, goal);
                [b - 45.0, b + 45.0]
            }
        })
    }
}

/// `; the domain spans lon a..b, lat c..d` (its corners' extremes), or nothing where the
/// frame cannot map a corner.
fn lonlat_extent(g: &crate::model::geo::Georef, d: &Domain) -> String {
    let corners = [
        [0.0, 0.0],
        [d.width, 0.0],
        [0.0, d.height],
        [d.width, d.height],
    ];
    let Ok(ll) = corners
        .iter()
        .map(|&p| g.to_lonlat(p))
        .collect::<Result<Vec<[f64; 2]>, String>>()
    else {
        return String::new();
    };
    let Some([[x0, x1], [y0, y1]]) = crate::model::geo::lonlat_range(&ll) else {
        return String::new();
    };
    format!(" (the domain spans lon {x0:.4}..{x1:.4}, lat {y0:.4}..{y1:.4})")
}

/// Whether a start time says which zone it is in: `Z` (or `UTC`) at its end, or a UTC
/// offset after its time of day (`T06:00+02:00`, `06:00 -0330`).
fn names_its_zone(text: &str) -> bool {
    let t = text.trim();
    if t.ends_with(['Z', 'z']) || t.ends_with("UTC") {
        return true;
    }
    t.find(['T', ' '])
        .is_some_and(|i| t[i..].contains(['+', '-']))
}

/// toml's own rendering spans several lines with a source excerpt; ours is one line:
/// the message and where it points.
fn describe_toml_error(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("{msg} (line {line}, column {col})")
        }
        None => msg,
    }
}

/// Where and from when the grid is read: what [`RawScenario::read_grid`] takes of the
/// sections validated before it.
struct Placement<'a> {
    domain: &'a Domain,
    origin_lonlat: Option<[f64; 2]>,
    origin_xy: Option<[f64; 2]>,
    start_time: Option<StartTime>,
    bound: Option<crate::model::field::netcdf::ArrivalBound>,
}

/// An ensemble's member after the first: its files and, in a file with a member dimension,
/// its index there; `key` names it in errors.
struct Member {
    key: String,
    files: Vec<PathBuf>,
    index: Option<usize>,
}

/// An ensemble's members into `current` (MODEL.md §20): the first's `grid` (and, in 3-D,
/// its `current.levels`) read already, the others `rest`; `current` then holds their mean
/// as its grid (and levels) for what sees one current.
fn read_ensemble(
    v: &Validator,
    request: &mut crate::model::field::netcdf::GridRequest,
    grid: std::sync::Arc<crate::model::field::grid::Grid>,
    rest: &[Member],
    current: &mut CurrentSource,
) -> Result<(), ScenarioError> {
    use crate::model::field::ensemble::{check_member, check_member_levels, mean, mean_levels};
    use std::sync::Arc;
    let Some(first) = current.levels.clone() else {
        let read = |r: &mut _| crate::model::field::reader::read(r);
        let each = read_members(v, request, grid, rest, read, check_member)?;
        current.grid = Some(Arc::new(mean(&each)));
        current.members = Some(Arc::new(each));
        return Ok(());
    };
    let each = read_members(v, request, first, rest, read_levels, check_member_levels)?;
    let m = mean_levels(&each);
    current.members = Some(Arc::new(each.iter().map(|l| l.grids[0].clone()).collect()));
    current.grid = Some(m.grids[0].clone());
    current.levels = Some(Arc::new(m));
    current.member_levels = Some(Arc::new(each));
    Ok(())
}

/// An ensemble's members after the first (`first`, read already) by `read` (a grid, or a
/// 3-D member's every level), each checked to share its grid and time axis by `check`: an
/// error naming the member's key otherwise.
fn read_members<T>(
    v: &Validator,
    request: &mut crate::model::field::netcdf::GridRequest,
    first: std::sync::Arc<T>,
    rest: &[Member],
    read: impl Fn(
        &mut crate::model::field::netcdf::GridRequest,
    ) -> Result<T, crate::model::field::netcdf::GridError>,
    check: impl Fn(&T, &T) -> Result<(), String>,
) -> Result<Vec<std::sync::Arc<T>>, ScenarioError> {
    let mut out = vec![first];
    for Member { key, files, index } in rest {
        request.files = files.clone();
        request.member = *index;
        let member = read(request).map_err(|cause| ScenarioError::Grid {
            path: v.path.to_owned(),
            files: files.clone(),
            cause,
        })?;
        let mut named: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        if let Some(k) = index {
            named = vec![format!("member {k} of {}", named.join(", "))];
        }
        check(&out[0], &member).map_err(|expected| v.invalid(key, expected, named.join(", ")))?;
        out.push(std::sync::Arc::new(member));
    }
    Ok(out)
}

/// Every level of a 3-D scenario's grid (MODEL.md §19): z-levels as they are, s-levels
/// resampled onto fixed depths (an s-level's depth follows the floor).
fn read_levels(
    request: &mut crate::model::field::netcdf::GridRequest,
) -> Result<crate::model::field::levels::Levels, crate::model::field::netcdf::GridError> {
    use crate::model::field::netcdf::{self, Vertical};
    let vertical = netcdf::depth_levels(request)?;
    let count = match &vertical {
        Vertical::Z(d) => d.len(),
        Vertical::S(s) => s.depths_m.len(),
    };
    let mut grids = Vec::with_capacity(count);
    for k in 0..count {
        request.depth_index = k;
        grids.push(std::sync::Arc::new(crate::model::field::reader::read(
            request,
        )?));
    }
    Ok(match vertical {
        Vertical::Z(depths_m) => crate::model::field::levels::Levels { depths_m, grids },
        Vertical::S(s) => {
            crate::model::field::sigma::onto_depths(&s, &grids).map_err(|message| {
                netcdf::GridError {
                    key: "current.grid".into(),
                    message,
                }
            })?
        }
    })
}

/// Where the cells are on the globe: the grid's own projection where it has one (MODEL.md
/// §17), else §15's frame about the origin.
fn georef_of(
    current: &CurrentSource,
    origin_lonlat: Option<[f64; 2]>,
    cell_size_m: f64,
) -> Option<crate::model::geo::Georef> {
    match current.grid.as_ref().map(|g| &g.origin) {
        Some(crate::model::field::grid::GridOrigin {
            mapping: Some(mapping),
            origin_xy,
            ..
        }) => Some(crate::model::geo::Georef::Mapped {
            mapping: mapping.clone(),
            origin_xy: *origin_xy,
            cell_size_m,
        }),
        _ => origin_lonlat.map(|o| crate::model::geo::Georef::local(o, cell_size_m)),
    }
}

impl RawObstacle {
    /// `obstacles[i]` checked, its centre in cells, refused where its disc at t = 0 holds
    /// the start (at the start's depth `start_z`, in 3-D).
    fn validated(
        &self,
        v: &Validator,
        i: usize,
        georef: Option<&crate::model::geo::Georef>,
        cell_size_m: f64,
        start: [f64; 2],
        start_z: f64,
    ) -> Result<Obstacle, ScenarioError> {
        let o = self;
        let key = |f: &str| format!("obstacles[{i}].{f}");
        let vel = o.velocity_mps.unwrap_or([0.0, 0.0]);
        let center = match (o.center, o.center_lonlat) {
            (Some(c), None) => [
                v.finite(&key("center[0]"), c[0])?,
                v.finite(&key("center[1]"), c[1])?,
            ],
            (None, Some(q)) => v.lonlat_to_cells(&key("center_lonlat"), q, georef)?,
            (c, _) => {
                return Err(v.invalid(
                    &key("center"),
                    "exactly one of `center` (cells) and `center_lonlat` (degrees)",
                    if c.is_some() { "both" } else { "neither" }.into(),
                ));
            }
        };
        let ob = Obstacle {
            center,
            sigma: v.non_negative(&key("sigma"), o.sigma)?,
            growth_mps: v.non_negative(&key("growth_mps"), o.growth_mps.unwrap_or(0.0))?,
            velocity_mps: [
                v.finite(&key("velocity_mps[0]"), vel[0])?,
                v.finite(&key("velocity_mps[1]"), vel[1])?,
            ],
            depth_m: match o.depth_m {
                Some([top, bottom]) => {
                    let top = v.non_negative(&key("depth_m[0]"), top)?;
                    let bottom = v.finite(&key("depth_m[1]"), bottom)?;
                    if bottom <= top {
                        return Err(v.invalid(
                            &key("depth_m"),
                            "[z_top, z_bottom] metres with z_top < z_bottom",
                            format!("{:?}", [top, bottom]),
                        ));
                    }
                    Some([top, bottom])
                }
                None => None,
            },
        };
        let (c, r) = ob.disc_at(0.0, cell_size_m);
        let d = ((start[0] - c[0]).powi(2) + (start[1] - c[1]).powi(2)).sqrt();
        if d <= r && ob.in_cells(cell_size_m).spans(start_z) {
            return Err(v.invalid(
                &key("center"),
                format!(
                    "an obstacle whose disc at t = 0 (radius 2 sigma = {r} cells) leaves \
                     mission.start free"
                ),
                format!("{:?}, {d:.3} cells from the start", ob.center),
            ));
        }
        Ok(ob)
    }
}

struct Validator<'a> {
    path: &'a Path,
}

impl Validator<'_> {
    fn invalid(&self, key: &str, expected: impl Into<String>, got: String) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_owned(),
            key: key.to_owned(),
            expected: expected.into(),
            got,
        }
    }
    fn finite(&self, key: &str, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.invalid(key, "a finite number", x.to_string()))
        }
    }
    fn positive(&self, key: &str, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(key, "a finite number > 0", x.to_string()))
        }
    }
    fn non_negative(&self, key: &str, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(key, "a finite number >= 0", x.to_string()))
        }
    }
    fn int_range(&self, key: &str, x: i64, lo: i64, hi: i64) -> Result<usize, ScenarioError> {
        if (lo..=hi).contains(&x) {
            Ok(x as usize)
        } else {
            Err(self.invalid(key, format!("an integer in {lo}..={hi}"), x.to_string()))
        }
    }
    /// `mission.start` / `mission.goal`: given in cells or as `*_lonlat`, exactly one.
    fn endpoint(
        &self,
        key: &str,
        cells: Option<[f64; 2]>,
        lonlat: Option<[f64; 2]>,
        georef: Option<&crate::model::geo::Georef>,
        d: &Domain,
    ) -> Result<[f64; 2], ScenarioError> {
        let lkey = format!("{key}_lonlat");
        // Out of the domain, the error says where the domain is in the user's terms too.
        let placed = |e: ScenarioError| match (e, georef) {
            (
                ScenarioError::Invalid {
                    path,
                    key,
                    expected,
                    got,
                },
                Some(g),
            ) => ScenarioError::Invalid {
                path,
                key,
                expected: format!("{expected}{}", lonlat_extent(g, d)),
                got,
            },
            (e, _) => e,
        };
        match (cells, lonlat) {
            (Some(p), None) => self.point_in(key, p, d).map_err(placed),
            (None, Some(q)) => {
                let p = self.lonlat_to_cells(&lkey, q, georef)?;
                self.point_in(&lkey, p, d).map_err(|e| match placed(e) {
                    ScenarioError::Invalid {
                        path,
                        key,
                        expected,
                        got,
                    } => ScenarioError::Invalid {
                        path,
                        key,
                        expected,
                        got: format!(
                            "{q:?} (lon, lat), which is {got} cells{}",
                            match georef.map(|g| g.to_cells([q[1], q[0]])) {
                                Some(Ok(p)) if d.contains(p) => {
                                    "; swapped, [lat, lon] would be inside: the order is [lon, lat]"
                                }
                                _ => "",
                            }
                        ),
                    },
                    e => e,
                })
            }
            (Some(_), Some(_)) => Err(self.invalid(
                key,
                format!("exactly one of `{key}` (cells) and `{lkey}` (degrees)"),
                "both".into(),
            )),
            (None, None) => Err(self.invalid(
                key,
                format!("`{key}` (cells) or `{lkey}` (degrees)"),
                "neither".into(),
            )),
        }
    }
    /// `[lon, lat]` at `key` in cells, through the scenario's frame.
    fn lonlat_to_cells(
        &self,
        key: &str,
        q: [f64; 2],
        georef: Option<&crate::model::geo::Georef>,
    ) -> Result<[f64; 2], ScenarioError> {
        self.finite(&format!("{key}[0]"), q[0])?;
        self.finite(&format!("{key}[1]"), q[1])?;
        if q[1].abs() > 90.0 {
            return Err(self.invalid(key, "[lon, lat] degrees with |lat| <= 90", format!("{q:?}")));
        }
        let Some(g) = georef else {
            return Err(self.invalid(
                key,
                "domain.origin_lonlat (or a grid with a grid_mapping) to convert lon/lat into \
                 cells",
                "no origin".into(),
            ));
        };
        g.to_cells(q)
            .map_err(|e| self.invalid(key, "a point the grid's projection can map", e))
    }
    fn point_in(&self, key: &str, p: [f64; 2], d: &Domain) -> Result<[f64; 2], ScenarioError> {
        self.finite(&format!("{key}[0]"), p[0])?;
        self.finite(&format!("{key}[1]"), p[1])?;
        if d.contains(p) {
            Ok(p)
        } else {
            Err(self.invalid(
                key,
                format!(
                    "a point inside the domain [0, {}] x [0, {}] cells",
                    d.width, d.height
                ),
                format!("{p:?}"),
            ))
        }
    }
}
