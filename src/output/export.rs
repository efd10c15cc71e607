//! Exports of a planned path or a flown track for vehicles and GIS tools: GeoJSON (RFC 7946),
//! GPX 1.1, a ROS `nav_msgs/Path` in YAML, a MOOS-IvP waypoint behaviour, and CSV waypoints.
//! Geographic formats use MODEL.md §15's projection about `domain.origin_lonlat`, or on a
//! grid with a CF grid mapping that projection's inverse (§17); ROS and MOOS stay in local
//! metres from cell (0, 0) along the domain's axes (ENU at the origin in §15's frame, the
//! grid's X/Y on a projected grid).
//!
//! A path arrives as [`Waypoints`] (metres and arrival times) read from a `plan` result or a
//! mission's track; [`Waypoints::thin`] keeps the vehicle's list short while staying within
//! a stated distance of the full path. A 3-D path (MODEL.md §19) keeps its depths: altitude
//! `-z` as GeoJSON's third coordinate, GPX's `ele` and ROS's pose z, and a `depth_m` column
//! in CSV; MOOS's waypoint behaviour holds x and y only, so a 3-D path goes there leg by
//! leg, each leg's waypoint beside a constant-depth behaviour. A path whose speed is a gene
//! (MODEL.md §21) keeps its through-water speeds: GeoJSON's `speeds_mps`, a GPX extension,
//! a `speed_mps` column in CSV, a comment beside each ROS pose (`nav_msgs/Path` has no
//! field for it), and MOOS legs, each at its own speed.

use std::fmt::Write as _;

use crate::model::field::cftime;
use crate::model::geo::Georef;
use crate::model::scenario::ScenarioId;
use crate::planning::mission::MissionResult;
use crate::planning::{PathPointRecord, PlanResult};

/// The namespace of GPX's speed extension (a through-water speed has no GPX element).
pub const GPX_NAMESPACE: &str = "urn:asdplan:gpx:1";

/// The export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    GeoJson,
    Gpx,
    Ros,
    Moos,
    Csv,
}

impl Format {
    /// Whether the format is in lon/lat and so needs `domain.origin_lonlat` (CSV carries
    /// lon/lat where there is an origin, local metres always).
    pub fn geographic(self) -> bool {
        matches!(self, Format::GeoJson | Format::Gpx)
    }
}

/// Why a file could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(
        "key `domain.origin_lonlat`: the {format} export is in lon/lat and the scenario has no \
         origin; add `origin_lonlat = [lon, lat]` to its [domain]"
    )]
    NoOrigin { format: &'static str },
    #[error("{0}")]
    Input(String),
}

/// A path as a vehicle follows it: points in metres (east, north of cell (0, 0)) with their
/// arrival times, and what places it on the globe and in time.
#[derive(Debug, Clone)]
pub struct Waypoints {
    pub name: String,
    pub points_m: Vec<[f64; 2]>,
    pub times_s: Vec<f64>,
    pub cell_size_m: f64,
    /// How the metres become lon/lat, where the scenario knows.
    pub georef: Option<Georef>,
    /// The mission's start (s since 1970, UTC), when the scenario knows it.
    pub start_epoch: Option<f64>,
    pub speed_mps: Option<f64>,
    /// Each point's depth, metres down, for a 3-D path; thinned with the points.
    pub depths_m: Option<Vec<f64>>,
    /// Where speed is a gene, the through-water speed from each point to the next (the last
    /// point repeats the last leg's), m/s; thinned to each kept leg's through-water distance
    /// over its time.
    pub speeds_mps: Option<Vec<f64>>,
}

/// What an export reads of the graph baseline's `result.json` (`plan --algo graph`): the
/// scenario and the refined path; the rest is left unread.
#[derive(serde::Deserialize)]
struct GraphView {
    settings: GraphSettingsView,
    refined: RefinedView,
}

#[derive(serde::Deserialize)]
struct GraphSettingsView {
    scenario: ScenarioId,
}

#[derive(serde::Deserialize)]
struct RefinedView {
    path: Vec<PathPointRecord>,
}

/// Distance from `p` to the segment `a b`, in the plane (`D` = 2, the last step `hypot`) or
/// in 3-D.
fn to_segment<const D: usize>(p: [f64; D], a: [f64; D], b: [f64; D]) -> f64 {
    let d: [f64; D] = std::array::from_fn(|k| b[k] - a[k]);
    let dot = |u: &[f64; D], v: &[f64; D]| (1..D).fold(u[0] * v[0], |s, k| s + u[k] * v[k]);
    let l2 = dot(&d, &d);
    let ap: [f64; D] = std::array::from_fn(|k| p[k] - a[k]);
    let f = if l2 > 0.0 {
        (dot(&ap, &d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let e: [f64; D] = std::array::from_fn(|k| a[k] + f * d[k] - p[k]);
    if D == 2 {
        e[0].hypot(e[1])
    } else {
        dot(&e, &e).sqrt()
    }
}

impl Waypoints {
    /// Reads a `plan` result.json (it has `path`) or a `mission` mission.json (it has
    /// `track`), as the library's own types.
    pub fn from_value(v: serde_json::Value) -> Result<Waypoints, ExportError> {
        if v.get("track").is_some() {
            let m: MissionResult = serde_json::from_value(v)
                .map_err(|e| ExportError::Input(format!("not a mission file: {e}")))?;
            Waypoints::from_mission(&m)
        } else if v.get("path").is_some() {
            let r: PlanResult = serde_json::from_value(v)
                .map_err(|e| ExportError::Input(format!("not a plan result: {e}")))?;
            Waypoints::from_plan(&r)
        } else if v.get("refined").is_some() {
            let g: GraphView = serde_json::from_value(v)
                .map_err(|e| ExportError::Input(format!("not a graph baseline's result: {e}")))?;
            Waypoints::timed(&g.settings.scenario, &g.refined.path)
        } else {
            Err(ExportError::Input(
                "neither a plan result (`path`), a graph baseline's (`refined`) nor a mission \
                 (`track`)"
                    .into(),
            ))
        }
    }

    /// The timed path of a `plan` result (an infeasible one has none).
    pub fn from_plan(r: &PlanResult) -> Result<Waypoints, ExportError> {
        Waypoints::timed(&r.settings.scenario, &r.path)
    }

    /// A path's points with their arrival times, all of which it must have.
    fn timed(id: &ScenarioId, path: &[PathPointRecord]) -> Result<Waypoints, ExportError> {
        let mut times = Vec::with_capacity(path.len());
        for p in path {
            times.push(p.t_s.ok_or_else(|| {
                ExportError::Input(
                    "`path[].t_s` is not a finite number: an infeasible path has no timed \
                     path to export"
                        .into(),
                )
            })?);
        }
        let points = path.iter().map(|p| [p.x_m, p.y_m]).collect();
        let mut w = Waypoints::new(id, points, times)?;
        if path.iter().any(|p| p.z_m.is_some()) {
            let depths: Option<Vec<f64>> = path.iter().map(|p| p.z_m).collect();
            w.depths_m = Some(depths.ok_or_else(|| {
                ExportError::Input("`path[].z_m`: some points of a 3-D path lack a depth".into())
            })?);
        }
        if path.iter().any(|p| p.speed_mps.is_some()) {
            let speeds: Option<Vec<f64>> = path.iter().map(|p| p.speed_mps).collect();
            w.speeds_mps = Some(speeds.ok_or_else(|| {
                ExportError::Input("`path[].speed_mps`: some points lack a speed".into())
            })?);
        }
        Ok(w)
    }

    /// The executed track of a mission, with its truth arrival times.
    pub fn from_mission(m: &MissionResult) -> Result<Waypoints, ExportError> {
        let cell = m.forecast.cell_size_m;
        let points = m.flown.track.iter().map(|p| [p[0] * cell, p[1] * cell]);
        let times = m.flown.track.iter().map(|p| p[2]).collect();
        let mut w = Waypoints::new(&m.forecast, points.collect(), times)?;
        w.depths_m = m.flown.track_depths_m.clone();
        Ok(w)
    }

    fn new(
        id: &ScenarioId,
        points_m: Vec<[f64; 2]>,
        times_s: Vec<f64>,
    ) -> Result<Waypoints, ExportError> {
        if points_m.len() < 2 {
            return Err(ExportError::Input(
                "the path has fewer than 2 points".into(),
            ));
        }
        let start_epoch = match &id.start_time {
            Some(s) => Some(
                cftime::parse_date(s)
                    .map_err(|e| ExportError::Input(format!("start_time: {e}")))?,
            ),
            None => None,
        };
        Ok(Waypoints {
            name: id.name.clone(),
            points_m,
            times_s,
            cell_size_m: id.cell_size_m,
            georef: Georef::from_record(
                id.proj.as_deref(),
                id.origin_xy,
                id.origin_lonlat,
                id.cell_size_m,
            )
            .map_err(ExportError::Input)?,
            start_epoch,
            speed_mps: Some(id.speed_mps),
            depths_m: None,
            speeds_mps: None,
        })
    }

    /// Keeps the first and last points, a point at least every `every_m` metres along the path
    /// (when given), and what Douglas-Peucker needs to stay within `tolerance_m` of the full
    /// path; a tolerance of 0 keeps every point. Returns the largest distance of a dropped
    /// point from the thinned path, metres.
    pub fn thin(&mut self, every_m: Option<f64>, tolerance_m: f64) -> f64 {
        let n = self.points_m.len();
        if tolerance_m <= 0.0 {
            return 0.0;
        }
        let mut keep = vec![false; n];
        keep[0] = true;
        keep[n - 1] = true;
        // Douglas-Peucker, iteratively.
        // In 3-D the distance to the thinned path is in 3-D (depth in metres, as x and y).
        let dist = |i: usize, a: usize, b: usize| match &self.depths_m {
            None => to_segment(self.points_m[i], self.points_m[a], self.points_m[b]),
            Some(z) => {
                let p = |k: usize| [self.points_m[k][0], self.points_m[k][1], z[k]];
                to_segment(p(i), p(a), p(b))
            }
        };
        let mut stack = vec![(0, n - 1)];
        while let Some((a, b)) = stack.pop() {
            let mut worst = (0.0, 0);
            for i in a + 1..b {
                let d = dist(i, a, b);
                if d > worst.0 {
                    worst = (d, i);
                }
            }
            if worst.0 > tolerance_m {
                keep[worst.1] = true;
                stack.push((a, worst.1));
                stack.push((worst.1, b));
            }
        }
        if let Some(step) = every_m {
            let mut since = 0.0;
            for (w, k) in self.points_m.windows(2).zip(keep.iter_mut().skip(1)) {
                since += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                if since >= step {
                    *k = true;
                }
                if *k {
                    since = 0.0;
                }
            }
        }
        let kept: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
        let mut worst: f64 = 0.0;
        for w in kept.windows(2) {
            for i in w[0] + 1..w[1] {
                worst = worst.max(dist(i, w[0], w[1]));
            }
        }
        if let Some(v) = &mut self.speeds_mps {
            *v = leg_speeds(v, &self.times_s, &kept);
        }
        self.points_m = kept.iter().map(|&i| self.points_m[i]).collect();
        self.times_s = kept.iter().map(|&i| self.times_s[i]).collect();
        if let Some(z) = &mut self.depths_m {
            *z = kept.iter().map(|&i| z[i]).collect();
        }
        worst
    }

    fn georef(&self, format: &'static str) -> Result<&Georef, ExportError> {
        self.georef.as_ref().ok_or(ExportError::NoOrigin { format })
    }

    fn cells(&self, q: [f64; 2]) -> [f64; 2] {
        [q[0] / self.cell_size_m, q[1] / self.cell_size_m]
    }

    /// `[lon, lat]` of each point.
    fn lonlat(&self, format: &'static str) -> Result<Vec<[f64; 2]>, ExportError> {
        let g = self.georef(format)?;
        self.points_m
            .iter()
            .map(|&q| g.to_lonlat(self.cells(q)).map_err(ExportError::Input))
            .collect()
    }

    /// True bearings (degrees from north, clockwise) of [`Waypoints::headings`]: on a
    /// projected grid the grid's +Y is not north.
    fn bearings(&self) -> Result<Vec<f64>, ExportError> {
        let h = self.headings();
        let Some(g) = &self.georef else { return Ok(h) };
        h.iter()
            .zip(&self.points_m)
            .map(|(h, &q)| {
                let north = g.north_deg(self.cells(q)).map_err(ExportError::Input)?;
                Ok((h - north).rem_euclid(360.0))
            })
            .collect()
    }

    /// Heading (degrees from the domain's +y, clockwise) from each point to the next; the last point
    /// keeps the last segment's.
    fn headings(&self) -> Vec<f64> {
        let n = self.points_m.len();
        (0..n)
            .map(|i| {
                let (a, b) = if i + 1 < n { (i, i + 1) } else { (i - 1, i) };
                let (p, q) = (self.points_m[a], self.points_m[b]);
                (q[0] - p[0])
                    .atan2(q[1] - p[1])
                    .to_degrees()
                    .rem_euclid(360.0)
            })
            .collect()
    }

    pub fn render(&self, format: Format) -> Result<String, ExportError> {
        match format {
            Format::GeoJson => self.geojson(),
            Format::Gpx => self.gpx(),
            Format::Ros => Ok(self.ros()),
            Format::Moos => Ok(self.moos()),
            Format::Csv => self.csv(),
        }
    }

    /// RFC 7946: the path as a LineString in `[lon, lat]` with `arrival_times_s` (and, where
    /// speed is a gene, the through-water `speeds_mps` from each point on) of the same
    /// length, and S and D as Points.
    pub fn geojson(&self) -> Result<String, ExportError> {
        let ll = self.lonlat("geojson")?;
        // RFC 7946's third coordinate is the altitude: -z for a 3-D path.
        let coords: Vec<serde_json::Value> = match &self.depths_m {
            None => ll.iter().map(|q| serde_json::json!([q[0], q[1]])).collect(),
            Some(z) => (ll.iter().zip(z))
                .map(|(q, z)| serde_json::json!([q[0], q[1], -z]))
                .collect(),
        };
        let mut props = serde_json::json!({
            "name": self.name,
            "arrival_times_s": self.times_s,
        });
        if let Some(v) = &self.speeds_mps {
            props["speeds_mps"] = serde_json::json!(v);
        }
        if let Some(t) = self.start_epoch {
            props["start_time"] = serde_json::json!(cftime::format(t));
        }
        let point = |q: [f64; 2], role: &str, t: f64| {
            serde_json::json!({
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [q[0], q[1]]},
                "properties": {"role": role, "arrival_time_s": t},
            })
        };
        let n = ll.len();
        let fc = serde_json::json!({
            "type": "FeatureCollection",
            "features": [
                {"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords}, "properties": props},
                point(ll[0], "start", self.times_s[0]),
                point(ll[n - 1], "goal", self.times_s[n - 1]),
            ],
        });
        Ok(crate::output::json_text(&fc))
    }

    /// GPX 1.1: one track, with times where the mission's start is known. Where speed is a
    /// gene, each point's through-water speed from it on is an extension in asdplan's own
    /// namespace (GPX has no such element, and Garmin's `speed` is over the ground).
    pub fn gpx(&self) -> Result<String, ExportError> {
        let ll = self.lonlat("gpx")?;
        let mut s = String::new();
        s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        s.push_str(
            "<gpx version=\"1.1\" creator=\"asdplan\" xmlns=\"http://www.topografix.com/GPX/1/1\"",
        );
        if self.speeds_mps.is_some() {
            let _ = write!(s, " xmlns:asdplan=\"{GPX_NAMESPACE}\"");
        }
        s.push_str(">\n");
        let name = xml_escape(&self.name);
        let _ = writeln!(s, "  <trk>\n    <name>{name}</name>\n    <trkseg>");
        for (i, (q, t)) in ll.iter().zip(&self.times_s).enumerate() {
            let _ = write!(s, "      <trkpt lat=\"{:.9}\" lon=\"{:.9}\">", q[1], q[0]);
            // GPX's elevation comes before its time.
            if let Some(z) = &self.depths_m {
                let _ = write!(s, "<ele>{:.3}</ele>", -z[i]);
            }
            if let Some(e) = self.start_epoch {
                let _ = write!(s, "<time>{}</time>", iso_millis(e + t));
            }
            // Extensions come last in a trkpt.
            if let Some(v) = &self.speeds_mps {
                let _ = write!(
                    s,
                    "<extensions><asdplan:water_speed_mps>{:.4}</asdplan:water_speed_mps></extensions>",
                    v[i]
                );
            }
            s.push_str("</trkpt>\n");
        }
        s.push_str("    </trkseg>\n  </trk>\n</gpx>\n");
        Ok(s)
    }

    /// `nav_msgs/Path` as YAML: poses in metres in the local ENU frame at the origin, yaw
    /// along the path.
    pub fn ros(&self) -> String {
        let mut s = String::new();
        let stamp = |t: f64| {
            let t = self.start_epoch.unwrap_or(0.0) + t;
            let sec = t.floor();
            format!(
                "{{sec: {}, nanosec: {}}}",
                sec as i64,
                ((t - sec) * 1e9).round() as i64
            )
        };
        let _ = writeln!(s, "header:\n  stamp: {}\n  frame_id: map", stamp(0.0));
        s.push_str("poses:\n");
        for (i, ((q, t), h)) in
            (self.points_m.iter().zip(&self.times_s).zip(self.headings())).enumerate()
        {
            // ENU yaw from east, counter-clockwise, from the bearing from north, clockwise.
            let yaw = (90.0 - h).to_radians();
            // ENU's z is up: -depth.
            let z = self
                .depths_m
                .as_ref()
                .map_or("0.0".to_string(), |z| format!("{:.3}", -z[i]));
            // `nav_msgs/Path` has no speed: a comment, which YAML readers skip.
            if let Some(v) = &self.speeds_mps {
                let _ = writeln!(s, "  # through-water speed from here: {:.4} m/s", v[i]);
            }
            let _ = writeln!(
                s,
                "  - header: {{stamp: {}, frame_id: map}}\n    pose:\n      position: {{x: {:.3}, y: {:.3}, z: {z}}}\n      orientation: {{x: 0.0, y: 0.0, z: {:.9}, w: {:.9}}}",
                stamp(*t),
                q[0],
                q[1],
                (yaw / 2.0).sin(),
                (yaw / 2.0).cos()
            );
        }
        s
    }

    /// A MOOS-IvP behaviour file, local metres: one `BHV_Waypoint` through the points at the
    /// scenario's speed, or, for a 3-D path or one whose speed is a gene, one leg per
    /// waypoint (`BHV_Waypoint` holds x and y and one speed): leg `k`'s waypoint behaviour
    /// at its leg's speed, with a `BHV_ConstantDepth` at its waypoint's depth in 3-D, run
    /// while `ASDPLAN_LEG = k`, the waypoint's `endflag` starting the next leg. The legs
    /// follow the vehicle's position, not the plan's clock, so a slower crossing keeps the
    /// depths and speeds where the plan put them.
    pub fn moos(&self) -> String {
        let name = self.name.replace(char::is_whitespace, "_");
        let waypoint =
            |s: &mut String, name: &str, extra: &str, speed: Option<f64>, pts: &[[f64; 2]]| {
                let pts: Vec<String> = pts
                    .iter()
                    .map(|q| format!("{:.2},{:.2}", q[0], q[1]))
                    .collect();
                s.push_str("Behavior = BHV_Waypoint\n{\n");
                let _ = writeln!(s, "  name      = {name}");
                s.push_str("  pwt       = 100\n");
                s.push_str(extra);
                if let Some(v) = speed {
                    let _ = writeln!(s, "  speed     = {v}");
                }
                s.push_str("  lead      = 8\n  capture_radius = 5\n  slip_radius    = 15\n");
                let _ = writeln!(s, "  points    = {}", pts.join(":"));
                s.push_str("}\n");
            };
        let mut s = String::new();
        if self.depths_m.is_none() && self.speeds_mps.is_none() {
            waypoint(&mut s, &name, "", self.speed_mps, &self.points_m);
            return s;
        }
        let legs = self.points_m.len().saturating_sub(1);
        let what = match (&self.depths_m, &self.speeds_mps) {
            (Some(_), Some(_)) => "a 3-D path at varying speed in {legs} legs, each a waypoint at its speed and the depth there",
            (Some(_), None) => "a 3-D path in {legs} legs, each a waypoint and the depth there",
            _ => "a path at varying speed in {legs} legs, each a waypoint at its speed",
        }
        .replace("{legs}", &legs.to_string());
        let _ = writeln!(s, "// {name}: {what}\ninitialize ASDPLAN_LEG = 1\n");
        for k in 1..=legs {
            let flags = format!(
                "  condition = ASDPLAN_LEG = {k}\n  endflag   = ASDPLAN_LEG = {}\n",
                k + 1
            );
            // Leg k runs from point k - 1 to point k, at the speed from point k - 1 on.
            let speed = match &self.speeds_mps {
                Some(v) => Some((v[k - 1] * 1e4).round() / 1e4),
                None => self.speed_mps,
            };
            let leg = format!("{name}_leg{k}");
            waypoint(&mut s, &leg, &flags, speed, &self.points_m[k..=k]);
            if let Some(z) = self.depths_m.as_ref().map(|d| d[k]) {
                s.push('\n');
                s.push_str("Behavior = BHV_ConstantDepth\n{\n");
                let _ = writeln!(s, "  name      = {name}_depth{k}");
                s.push_str("  pwt       = 100\n");
                let _ = writeln!(s, "  condition = ASDPLAN_LEG = {k}");
                let _ = writeln!(s, "  depth     = {z:.2}");
                s.push_str("}\n");
            }
            if k < legs {
                s.push('\n');
            }
        }
        s
    }

    /// `lon,lat,x_m,y_m,eta_s,heading_deg`, `depth_m` for a 3-D path and `speed_mps` (through
    /// the water, from each point on) where speed is a gene.
    pub fn csv(&self) -> Result<String, ExportError> {
        // The local metres need no origin; without one the lon/lat columns stay empty.
        let ll = match self.georef {
            Some(_) => Some(self.lonlat("csv")?),
            None => None,
        };
        let mut s = String::from("lon,lat,x_m,y_m,eta_s,heading_deg");
        if self.depths_m.is_some() {
            s.push_str(",depth_m");
        }
        if self.speeds_mps.is_some() {
            s.push_str(",speed_mps");
        }
        s.push('\n');
        for (i, ((m, t), h)) in self
            .points_m
            .iter()
            .zip(&self.times_s)
            .zip(self.bearings()?)
            .enumerate()
        {
            let lonlat = ll.as_ref().map_or(",".to_string(), |ll| {
                format!("{:.9},{:.9}", ll[i][0], ll[i][1])
            });
            let _ = write!(s, "{lonlat},{:.3},{:.3},{:.3},{:.3}", m[0], m[1], t, h);
            if let Some(z) = &self.depths_m {
                let _ = write!(s, ",{:.3}", z[i]);
            }
            if let Some(v) = &self.speeds_mps {
                let _ = write!(s, ",{:.4}", v[i]);
            }
            s.push('\n');
        }
        Ok(s)
    }
}

/// The through-water speed of each leg between the points `kept` (indices into the full
/// path, the first and last among them): `sum t_i V_i / sum t_i` over its segments, so that
/// a leg flown at it covers the same water in the same time; the last point repeats the last
/// leg's. `speeds[i]` and `times[i + 1] - times[i]` are segment `i`'s.
fn leg_speeds(speeds: &[f64], times: &[f64], kept: &[usize]) -> Vec<f64> {
    let mut out: Vec<f64> = kept
        .windows(2)
        .map(|w| {
            let (mut water, mut time) = (0.0, 0.0);
            for i in w[0]..w[1] {
                let dt = times[i + 1] - times[i];
                water += dt * speeds[i];
                time += dt;
            }
            if time > 0.0 {
                water / time
            } else {
                speeds[w[0]]
            }
        })
        .collect();
    out.push(out.last().copied().unwrap_or(speeds[0]));
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `YYYY-MM-DDThh:mm:ss.sssZ`.
fn iso_millis(t: f64) -> String {
    let whole = cftime::format(t);
    let ms = ((t - t.floor()) * 1000.0).floor() as i64;
    format!("{}.{ms:03}Z", &whole[..whole.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Waypoints {
        // A straight 10 km east, 1 m sideways wiggles every 100 m, then 10 km north.
        let mut pts = Vec::new();
        for i in 0..=100 {
            pts.push([i as f64 * 100.0, if i % 2 == 1 { 1.0 } else { 0.0 }]);
        }
        for i in 1..=100 {
            pts.push([10_000.0, i as f64 * 100.0]);
        }
        let n = pts.len();
        Waypoints {
            name: "sq".into(),
            points_m: pts,
            times_s: (0..n).map(|i| i as f64 * 20.0).collect(),
            cell_size_m: 1000.0,
            georef: Some(Georef::local([-70.0, 40.0], 1000.0)),
            start_epoch: Some(cftime::parse_date("2026-12-13T06:00:00Z").unwrap()),
            speed_mps: Some(5.0),
            depths_m: None,
            speeds_mps: None,
        }
    }

    #[test]
    fn a_3d_path_keeps_its_depth_in_every_format_that_can_hold_it() {
        // Straight east at 100 m, then a 1 m dip every 100 m, then down to 300 m.
        let mut w = square();
        let n = w.points_m.len();
        w.depths_m = Some(
            (0..n)
                .map(|i| match i {
                    0..=100 => 100.0 + if i % 2 == 1 { 1.0 } else { 0.0 },
                    _ => 100.0 + 2.0 * (i - 100) as f64,
                })
                .collect(),
        );
        let worst = w.thin(None, 2.0);
        // The 1 m wiggles sideways and in depth go (1.4 m in 3-D), the corner stays.
        assert_eq!(w.points_m.len(), 3, "{:?}", w.points_m);
        assert_eq!(w.depths_m.as_deref(), Some(&[100.0, 100.0, 300.0][..]));
        assert!((1.0..=2.0).contains(&worst), "{worst}");
        let csv = w.csv().unwrap();
        assert!(
            csv.starts_with("lon,lat,x_m,y_m,eta_s,heading_deg,depth_m\n"),
            "{csv}"
        );
        assert!(csv.lines().last().unwrap().ends_with(",300.000"), "{csv}");
        let g: serde_json::Value = serde_json::from_str(&w.geojson().unwrap()).unwrap();
        let c = &g["features"][0]["geometry"]["coordinates"];
        assert_eq!(c[2][2], -300.0);
        assert!(w.gpx().unwrap().contains("<ele>-300.000</ele><time>"));
        assert!(
            w.ros()
                .contains("position: {x: 10000.000, y: 10000.000, z: -300.000}")
        );
        // MOOS: a leg per waypoint, each with the depth of the point it heads to.
        let moos = w.render(Format::Moos).unwrap();
        assert!(moos.contains("initialize ASDPLAN_LEG = 1\n"), "{moos}");
        assert_eq!(moos.matches("Behavior = BHV_Waypoint").count(), 2, "{moos}");
        assert_eq!(
            moos.matches("Behavior = BHV_ConstantDepth").count(),
            2,
            "{moos}"
        );
        let leg2 = &moos[moos.find("_leg2").unwrap()..];
        assert!(leg2.contains("condition = ASDPLAN_LEG = 2\n  endflag   = ASDPLAN_LEG = 3\n"));
        assert!(leg2.contains("points    = 10000.00,10000.00\n"), "{moos}");
        assert!(
            leg2.contains("condition = ASDPLAN_LEG = 2\n  depth     = 300.00\n"),
            "{moos}"
        );
    }

    #[test]
    fn thinning_stays_within_the_tolerance() {
        let mut w = square();
        let worst = w.thin(None, 2.0);
        // The 1 m wiggles go, the corner stays: 3 points.
        assert_eq!(
            w.points_m,
            vec![[0.0, 0.0], [10_000.0, 0.0], [10_000.0, 10_000.0]]
        );
        assert!((1.0..=2.0).contains(&worst), "{worst}");
        assert_eq!(w.times_s, vec![0.0, 2000.0, 4000.0]);
        let mut w = square();
        w.thin(Some(1000.0), 2.0);
        assert!(
            w.points_m.len() >= 20 && w.points_m.len() <= 24,
            "{}",
            w.points_m.len()
        );
        let mut w = square();
        assert_eq!(w.thin(None, 0.0), 0.0);
        assert_eq!(w.points_m.len(), 201);
    }

    #[test]
    fn csv_headings_and_positions() {
        let mut w = square();
        w.thin(None, 2.0);
        let csv = w.csv().unwrap();
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows[0], "lon,lat,x_m,y_m,eta_s,heading_deg");
        assert!(
            rows[1].starts_with("-70.000000000,40.000000000,0.000,0.000,0.000,90.000"),
            "{}",
            rows[1]
        );
        assert!(rows[2].ends_with(",0.000"), "{}", rows[2]);
        assert!(
            w.moos()
                .contains("points    = 0.00,0.00:10000.00,0.00:10000.00,10000.00")
        );
        // Without an origin the same rows, lon/lat left empty.
        let with = w.csv().unwrap();
        w.georef = None;
        let without = w.csv().unwrap();
        for (a, b) in with.lines().zip(without.lines()).skip(1) {
            let keep = |r: &str| r.splitn(3, ',').nth(2).unwrap_or_default().to_string();
            assert!(b.starts_with(",,") && keep(a) == keep(b), "{a} / {b}");
        }
        assert!(matches!(w.geojson(), Err(ExportError::NoOrigin { .. })));
        assert!(
            w.ros()
                .contains("position: {x: 10000.000, y: 10000.000, z: 0.0}")
        );
    }
}
