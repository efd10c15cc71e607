//! `study.json`: what every run of a study shares, typed and versioned, so that `--resume`
//! and `montecarlo-merge` refuse runs made under other settings whatever the CLI's flags are
//! called.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Study, StudyError};
use crate::model::scenario::Scenario;
use crate::model::schemes::Scheme;
use crate::output::Artifact;
use crate::planning::opt::{Algorithm, StopRule};

/// The study description's file in a study folder.
pub const SPEC_FILE: &str = "study.json";

/// Bumped whenever [`StudySpec`]'s meaning changes; a file of another version is refused.
pub const SPEC_VERSION: u32 = 1;

/// The settings every run of a study shares. Seeds, run counts and the list of schemes are
/// not part of it: a study may be extended with more runs or schemes and stays one study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    pub version: u32,
    /// SHA-256 of the scenario file (`None` for a scenario built in code).
    pub scenario_sha256: Option<String>,
    /// SHA-256 of the scenario's NetCDF current (MODEL.md §15): a new forecast is another
    /// study even when the TOML is unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid_sha256: Option<String>,
    /// The optimizers of the study, with their parameters.
    pub algorithms: Vec<Algorithm>,
    pub population: usize,
    pub iterations: usize,
    pub stop: bool,
    pub stop_rule: StopRule,
    /// ASD's control points per annulus, when the study has an ASD scheme.
    pub per_annulus: Option<usize>,
}

impl StudySpec {
    /// The spec of `study` on `scenario`. An optimizer from outside the crate has no serde
    /// form, so its study cannot be recorded (nor resumed).
    pub fn of(study: &Study, scenario: &Scenario) -> Result<StudySpec, StudyError> {
        if let Some(a) = study
            .algorithms
            .iter()
            .find(|a| matches!(a, Algorithm::Custom(_)))
        {
            return Err(StudyError::NotRecordable(a.name().to_string()));
        }
        Ok(StudySpec {
            version: SPEC_VERSION,
            scenario_sha256: scenario.source_sha256.clone(),
            grid_sha256: scenario.grid_sha256(),
            algorithms: study.algorithms.clone(),
            population: study.base.population,
            iterations: study.base.iterations,
            stop: study.base.stop,
            stop_rule: study.base.stop_rule,
            per_annulus: study.schemes.iter().find_map(|s| match s {
                Scheme::Asd { per_annulus } => Some(*per_annulus),
                _ => None,
            }),
        })
    }

    /// The spec in `dir`, `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<StudySpec>, StudyError> {
        let path = dir.join(SPEC_FILE);
        let Some(text) = super::read_if_present(&path)? else {
            return Ok(None);
        };
        let bad = |why: String| StudyError::BadSpec {
            path: path.clone(),
            why,
        };
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        match v.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == SPEC_VERSION as u64 => {}
            Some(v) => {
                return Err(bad(format!(
                    "version {v}; this asdplan reads version {SPEC_VERSION}"
                )));
            }
            None => {
                return Err(bad(
                    "no `version`: written by an older asdplan; start the study afresh".into(),
                ));
            }
        }
        serde_json::from_value(v)
            .map(Some)
            .map_err(|e| bad(e.to_string()))
    }

    /// The first setting in which runs made under `other` differ from runs made under
    /// `self`, described for a message with `labels` saying where each side's value is from
    /// (`("in the study", "asked now")`); `None` when they can be one study. Optimizers only
    /// one of the two has are no conflict.
    pub fn conflict(&self, other: &StudySpec, labels: (&str, &str)) -> Option<String> {
        let differ = |what: &str, a: String, b: String| {
            Some(format!("{what}: {a} {}, {b} {}", labels.0, labels.1))
        };
        let hash = |h: &Option<String>| h.clone().unwrap_or_else(|| "none".into());
        if self.scenario_sha256 != other.scenario_sha256 {
            return differ(
                "scenario file (SHA-256)",
                hash(&self.scenario_sha256),
                hash(&other.scenario_sha256),
            );
        }
        if self.grid_sha256 != other.grid_sha256 {
            return differ(
                "gridded current file (SHA-256)",
                hash(&self.grid_sha256),
                hash(&other.grid_sha256),
            );
        }
        if self.population != other.population {
            let n = |p: usize| p.to_string();
            return differ("population", n(self.population), n(other.population));
        }
        if self.iterations != other.iterations {
            let n = |p: usize| p.to_string();
            return differ("iterations", n(self.iterations), n(other.iterations));
        }
        if self.stop != other.stop {
            let on = |b: bool| if b { "on" } else { "off" }.to_string();
            return differ("stopping rule", on(self.stop), on(other.stop));
        }
        if self.stop_rule != other.stop_rule {
            let rule = |r: &StopRule| format!("window {}, tolerance {}", r.window, r.tol);
            return differ(
                "stopping rule",
                rule(&self.stop_rule),
                rule(&other.stop_rule),
            );
        }
        if let (Some(a), Some(b)) = (self.per_annulus, other.per_annulus)
            && a != b
        {
            return differ("per-annulus", a.to_string(), b.to_string());
        }
        for a in &self.algorithms {
            if let Some(b) = other.algorithms.iter().find(|b| b.name() == a.name())
                && a != b
            {
                let params = |x: &Algorithm| serde_json::Value::Object(x.parameters()).to_string();
                return differ(a.name(), params(a), params(b));
            }
        }
        None
    }

    /// One spec for both: `self` with the optimizers (and ASD's `q`) only `other` has.
    pub fn union(&self, other: &StudySpec) -> StudySpec {
        let mut u = self.clone();
        for b in &other.algorithms {
            if !u.algorithms.iter().any(|a| a.name() == b.name()) {
                u.algorithms.push(b.clone());
            }
        }
        u.per_annulus = u.per_annulus.or(other.per_annulus);
        u
    }

    /// For a study continued in `dir` (`--resume`): the spec to write there, or an error
    /// when the runs already there were made under other settings.
    pub fn resume(&self, dir: &Path) -> Result<StudySpec, StudyError> {
        let Some(old) = StudySpec::read(dir)? else {
            return Ok(self.clone());
        };
        match old.conflict(self, ("in the study", "asked now")) {
            Some(why) => Err(StudyError::OtherSettings {
                path: dir.join(SPEC_FILE),
                why,
            }),
            None => Ok(old.union(self)),
        }
    }

    pub fn artifact(&self) -> Artifact {
        Artifact::json(SPEC_FILE, self)
    }
}
