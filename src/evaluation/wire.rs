//! The `eval` interface's files (MODEL.md §14): candidate paths in, one result per path out;
//! and `current`'s: points in, the current at each out (what a user checks a forecast's
//! reading with, and what the tests compare with independent readers).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::Evaluation;

/// `{"paths": [[[x1, y1], ..., [xm, ym]], ...]}`: the free control points of each path, cells
/// (`[x, y, z]`, z in metres, in a 3-D scenario: MODEL.md §19).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathsFile {
    pub paths: Vec<Vec<Vec<f64>>>,
    /// Where speed is a gene (MODEL.md §21): each path's `m` speeds, m/s, one per control
    /// point.
    #[serde(default)]
    pub speeds_mps: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, thiserror::Error)]
pub enum PathsError {
    #[error("{}: cannot read the file: {cause}", path.display())]
    Read {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{}: key `{key}`: expected {expected}: {message}", path.display())]
    Parse {
        path: PathBuf,
        key: String,
        /// The file's shape, as the user writes it.
        expected: &'static str,
        message: String,
    },
    #[error(
        "{}: key `paths[{index}]`: expected {m} control points (the scenario's \
         path.control_points), got {got}", path.display()
    )]
    Count {
        path: PathBuf,
        index: usize,
        m: usize,
        got: usize,
    },
    #[error(
        "{}: key `paths[{index}][{point}]`: expected {}, got {got} numbers", path.display(),
        if *dims == 3 { "[x, y, z] (cells, cells, metres down: the scenario is 3-D)" }
        else { "[x, y] (cells)" }
    )]
    Coordinates {
        path: PathBuf,
        index: usize,
        point: usize,
        dims: usize,
        got: usize,
    },
    #[error("{}: key `{key}`: expected {expected}", path.display())]
    Speeds {
        path: PathBuf,
        key: String,
        expected: String,
    },
    #[error(
        "{}: key `points[{index}]`: expected [x, y, t] (cells, cells, seconds after the \
         mission's start), finite numbers, got {got:?}", path.display()
    )]
    Point {
        path: PathBuf,
        index: usize,
        got: Vec<f64>,
    },
}

/// `text` as a `T`, an error naming `path`, the key at fault and the file's `expected` shape.
fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
    expected: &'static str,
) -> Result<T, PathsError> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let key = e.path().to_string();
        PathsError::Parse {
            path: path.to_owned(),
            key: if key == "." {
                "(top level)".into()
            } else {
                key
            },
            expected,
            message: e.into_inner().to_string(),
        }
    })
}

/// Reads a paths file and flattens it into the evaluator's buffer, checking each path has
/// the scenario's `m` control points of `dims` coordinates (2, or 3 in a 3-D scenario).
pub fn read_paths(path: &Path, m: usize, dims: usize) -> Result<Vec<f64>, PathsError> {
    let text = std::fs::read_to_string(path).map_err(|cause| PathsError::Read {
        path: path.to_owned(),
        cause,
    })?;
    parse_paths(&text, path, m, dims)
}

/// Reads the paths of `scenario` from a paths file: its control points and, where speed is
/// a gene (MODEL.md §21), `speeds_mps` beside them, each within `vehicle.speed_range_mps`,
/// into the evaluator's buffer (`[x, y, (z,) v]` per point).
pub fn read_scenario_paths(
    path: &Path,
    scenario: &crate::Scenario,
) -> Result<Vec<f64>, PathsError> {
    let text = std::fs::read_to_string(path).map_err(|cause| PathsError::Read {
        path: path.to_owned(),
        cause,
    })?;
    let (m, dims) = (scenario.path.control_points, scenario.dims());
    let Some([lo, hi]) = scenario.endurance.speed_range_mps else {
        return parse_paths(&text, path, m, dims);
    };
    let file: PathsFile = parse_json(&text, path, r#"{"paths": [...], "speeds_mps": [...]}"#)?;
    let points = flatten(&file, path, m, dims - 1)?;
    let speeds = file.speeds_mps.as_deref().unwrap_or_default();
    let bad = |key: String, expected: String| PathsError::Speeds {
        path: path.to_owned(),
        key,
        expected,
    };
    if file.speeds_mps.is_none() || speeds.len() != file.paths.len() {
        return Err(bad(
            "speeds_mps".into(),
            format!(
                "one list of {m} speeds (m/s) per path, {} lists: the scenario's \
                 vehicle.speed_range_mps makes speed a gene",
                file.paths.len()
            ),
        ));
    }
    let mut flat = Vec::with_capacity(points.len() / (dims - 1) * dims);
    for (i, (p, v)) in points.chunks(m * (dims - 1)).zip(speeds).enumerate() {
        if v.len() != m {
            return Err(bad(
                format!("speeds_mps[{i}]"),
                format!("{m} speeds, got {}", v.len()),
            ));
        }
        for (j, (c, &v)) in p.chunks(dims - 1).zip(v).enumerate() {
            if !(lo..=hi).contains(&v) {
                return Err(bad(
                    format!("speeds_mps[{i}][{j}]"),
                    format!("a speed in vehicle.speed_range_mps = [{lo}, {hi}] m/s, got {v}"),
                ));
            }
            flat.extend(c);
            flat.push(v);
        }
    }
    Ok(flat)
}

/// [`read_paths`] on text already read; `path` labels the errors.
pub fn parse_paths(text: &str, path: &Path, m: usize, dims: usize) -> Result<Vec<f64>, PathsError> {
    let file: PathsFile = parse_json(text, path, r#"{"paths": [[[x, y], ...], ...]}"#)?;
    if file.speeds_mps.is_some() {
        // Only a scenario with speed genes reads them ([`read_scenario_paths`]).
        return Err(PathsError::Speeds {
            path: path.to_owned(),
            key: "speeds_mps".into(),
            expected: "no speeds: the scenario has no vehicle.speed_range_mps (MODEL.md §21)"
                .into(),
        });
    }
    flatten(&file, path, m, dims)
}

/// The control points of `file`'s paths, `m` of `dims` coordinates each, in one buffer.
fn flatten(file: &PathsFile, path: &Path, m: usize, dims: usize) -> Result<Vec<f64>, PathsError> {
    let mut flat = Vec::with_capacity(file.paths.len() * dims * m);
    for (index, p) in file.paths.iter().enumerate() {
        if p.len() != m {
            return Err(PathsError::Count {
                path: path.to_owned(),
                index,
                m,
                got: p.len(),
            });
        }
        for (point, c) in p.iter().enumerate() {
            if c.len() != dims {
                return Err(PathsError::Coordinates {
                    path: path.to_owned(),
                    index,
                    point,
                    dims,
                    got: c.len(),
                });
            }
            flat.extend(c);
        }
    }
    Ok(flat)
}

/// One path's entry in `{"results": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalResult {
    pub cost_s: Option<f64>,
    pub feasible: bool,
    pub reason: Option<&'static str>,
    pub travel_time_s: Option<f64>,
    /// The energy spent over the travel time (MODEL.md §21), where the scenario has a power
    /// model and the path a travel time; absent without `[vehicle.power]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_wh: Option<f64>,
    /// An ensemble's (MODEL.md §20): the index of the first member the path fails in (null
    /// where it is feasible in all), and each member's arrival time (null where undefined).
    /// Absent without members.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub member: Option<Option<usize>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub members_s: Option<Vec<Option<f64>>>,
}

impl From<&Evaluation> for EvalResult {
    fn from(e: &Evaluation) -> EvalResult {
        EvalResult {
            cost_s: e.cost_s.is_finite().then_some(e.cost_s),
            feasible: e.feasible(),
            reason: e.failure.map(|f| f.as_str()),
            travel_time_s: e.travel_time_s,
            energy_wh: e.energy_wh,
            member: None,
            members_s: None,
        }
    }
}

impl EvalResult {
    /// An ensemble's entry: `e` over the members, and each member's evaluation in order.
    pub fn of_members<'a>(e: &Evaluation, members: impl Iterator<Item = &'a Evaluation>) -> Self {
        let members: Vec<&Evaluation> = members.collect();
        EvalResult {
            member: Some(members.iter().position(|m| !m.feasible())),
            members_s: Some(members.iter().map(|m| m.travel_time_s).collect()),
            ..EvalResult::from(e)
        }
    }
}

/// What `eval` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalOutput {
    pub results: Vec<EvalResult>,
}

impl EvalOutput {
    pub fn new(evaluations: &[Evaluation]) -> EvalOutput {
        EvalOutput {
            results: evaluations.iter().map(EvalResult::from).collect(),
        }
    }
}

/// `{"points": [[x, y, t], ...]}`: where and when to take the current, cells and seconds
/// after the mission's start.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsFile {
    pub points: Vec<Vec<f64>>,
}

/// Reads a points file, each point three finite numbers.
pub fn read_points(path: &Path) -> Result<Vec<[f64; 3]>, PathsError> {
    let text = std::fs::read_to_string(path).map_err(|cause| PathsError::Read {
        path: path.to_owned(),
        cause,
    })?;
    parse_points(&text, path)
}

/// [`read_points`] on text already read; `path` labels the errors.
pub fn parse_points(text: &str, path: &Path) -> Result<Vec<[f64; 3]>, PathsError> {
    let file: PointsFile = parse_json(text, path, r#"{"points": [[x, y, t], ...]}"#)?;
    file.points
        .iter()
        .enumerate()
        .map(|(index, p)| match p.as_slice() {
            &[x, y, t] if p.iter().all(|v| v.is_finite()) => Ok([x, y, t]),
            _ => Err(PathsError::Point {
                path: path.to_owned(),
                index,
                got: p.clone(),
            }),
        })
        .collect()
}

/// The current at one point of `current`'s output: m/s east and north (along the domain's
/// x and y), or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    pub u_mps: Option<f64>,
    pub v_mps: Option<f64>,
    /// `land` (MODEL.md §15: a corner of the point's cell is land) or `out_of_domain`.
    pub reason: Option<&'static str>,
}

/// What `current` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleOutput {
    pub samples: Vec<Sample>,
}

/// The scenario's whole current (background, vortices and grid, MODEL.md §2 and §15) at
/// each point, as the CPU evaluator takes it.
pub fn sample_current(scenario: &crate::Scenario, points: &[[f64; 3]]) -> SampleOutput {
    let field = scenario.current.field();
    let d = &scenario.domain;
    let samples = points
        .iter()
        .map(|&[x, y, t]| {
            let none = |reason| Sample {
                u_mps: None,
                v_mps: None,
                reason: Some(reason),
            };
            if !(0.0..=d.width).contains(&x) || !(0.0..=d.height).contains(&y) {
                return none("out_of_domain");
            }
            let [u, v] = field.velocity(t, [x, y]);
            if u.is_nan() || v.is_nan() {
                return none("land");
            }
            Sample {
                u_mps: Some(u),
                v_mps: Some(v),
                reason: None,
            }
        })
        .collect();
    SampleOutput { samples }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::Failure;

    #[test]
    fn paths_are_flattened_and_counted() {
        let p = Path::new("p.json");
        let flat = parse_paths(
            r#"{"paths": [[[1, 2], [3, 4]], [[5, 6], [7, 8]]]}"#,
            p,
            2,
            2,
        );
        assert_eq!(flat.unwrap(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let e = parse_paths(r#"{"paths": [[[1, 2]]]}"#, p, 2, 2).unwrap_err();
        assert!(e.to_string().contains("paths[0]") && e.to_string().contains("got 1"));
        let e = parse_paths(r#"{"path": []}"#, p, 2, 2).unwrap_err();
        assert!(e.to_string().starts_with("p.json: key `"), "{e}");
        // 3-D: three numbers a point, and a 2-D point named where it is.
        let flat = parse_paths(r#"{"paths": [[[1, 2, 30], [3, 4, 50]]]}"#, p, 2, 3);
        assert_eq!(flat.unwrap(), [1.0, 2.0, 30.0, 3.0, 4.0, 50.0]);
        let e = parse_paths(r#"{"paths": [[[1, 2, 30], [3, 4]]]}"#, p, 2, 3).unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("paths[0][1]") && e.contains("[x, y, z]") && e.contains("got 2"),
            "{e}"
        );
        let e = parse_paths(r#"{"paths": [[[1, 2, 3], [3, 4]]]}"#, p, 2, 2).unwrap_err();
        assert!(
            e.to_string()
                .contains("paths[0][0]`: expected [x, y] (cells)"),
            "{e}"
        );
    }

    #[test]
    fn points_are_three_finite_numbers_and_a_bad_file_names_its_own_shape() {
        let p = Path::new("q.json");
        let got = parse_points(r#"{"points": [[1, 2, 3.5]]}"#, p).unwrap();
        assert_eq!(got, vec![[1.0, 2.0, 3.5]]);
        let e = parse_points(r#"{"pts": []}"#, p).unwrap_err().to_string();
        assert!(
            e.contains(r#"expected {"points": [[x, y, t], ...]}"#) && !e.contains("paths"),
            "{e}"
        );
        let e = parse_points(r#"{"points": [[1, 2]]}"#, p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("points[0]") && e.contains("[x, y, t]"), "{e}");
    }

    #[test]
    fn a_colliding_path_keeps_its_travel_time_and_no_cost() {
        let e = Evaluation {
            cost_s: f64::INFINITY,
            travel_time_s: Some(12.5),
            failure: Some(Failure::Collision),
            energy_wh: None,
        };
        let r = EvalResult::from(&e);
        assert_eq!(
            serde_json::to_string(&r).unwrap(),
            r#"{"cost_s":null,"feasible":false,"reason":"collision","travel_time_s":12.5}"#
        );
        // With a power model the energy rides along.
        let r = EvalResult::from(&Evaluation {
            energy_wh: Some(0.5),
            ..e
        });
        assert!(
            serde_json::to_string(&r)
                .unwrap()
                .ends_with(r#""energy_wh":0.5}"#)
        );
    }
}
