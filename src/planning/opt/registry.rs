//! The optimizer registry: one enum variant per algorithm, holding its parameters.
//!
//! Everything that lists or names optimizers (the CLI's `--algo`/`--algos`, `result.json`'s
//! settings, a study's jobs and tables, the tests) iterates over [`Algorithm::builtin`] or
//! asks a value for its [`Algorithm::name`], [`Algorithm::parameters`] and
//! [`Algorithm::build`]. Adding an optimizer is one file (its [`Solver`]) plus one variant
//! here; an optimizer defined outside the crate (a test's random search, a user's
//! experiment) comes in through [`Algorithm::Custom`] without touching any file.

use std::fmt;
use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Cmaes, CmaesParams, Ga, GaParams, PlanError, Qpso, QpsoParams, Solver};
use crate::model::schemes::Encoding;

/// An optimizer and its parameters. Serialised with its name as the tag
/// (`{"algorithm": "ga", "elite_fraction": 0.05, ...}`), which is what study files hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "algorithm", rename_all = "snake_case")]
pub enum Algorithm {
    /// MODEL.md §8.
    Ga(GaParams),
    /// MODEL.md §9.
    Qpso(QpsoParams),
    /// CMA-ES (beyond MODEL.md; [`super::cmaes`]): the population is its `lambda`.
    Cmaes(CmaesParams),
    /// An optimizer from outside the crate; it has no serde form, so a study of one cannot
    /// be written to `study.json`.
    #[serde(skip)]
    Custom(Custom),
}

impl Algorithm {
    /// Every built-in optimizer with its default parameters, in table order.
    pub fn builtin() -> Vec<Algorithm> {
        vec![
            Algorithm::Ga(GaParams::default()),
            Algorithm::Qpso(QpsoParams::default()),
            Algorithm::Cmaes(CmaesParams::default()),
        ]
    }

    /// The names of [`Algorithm::builtin`], as the CLI spells them.
    pub fn builtin_names() -> Vec<&'static str> {
        vec!["ga", "qpso", "cmaes"]
    }

    /// The paper's two optimizers (MODEL.md §8-9), with its parameters: what `compare` and
    /// `montecarlo` run by default, so their tables stay the paper's.
    pub fn paper() -> Vec<Algorithm> {
        Algorithm::builtin().into_iter().take(2).collect()
    }

    /// The names of [`Algorithm::paper`].
    pub fn paper_names() -> Vec<&'static str> {
        vec!["ga", "qpso"]
    }

    /// The built-in optimizer called `name`, with default parameters.
    pub fn by_name(name: &str) -> Option<Algorithm> {
        Algorithm::builtin().into_iter().find(|a| a.name() == name)
    }

    /// `ga`, `qpso`, or a custom optimizer's name.
    pub fn name(&self) -> &str {
        match self {
            Algorithm::Ga(_) => "ga",
            Algorithm::Qpso(_) => "qpso",
            Algorithm::Cmaes(_) => "cmaes",
            Algorithm::Custom(c) => c.0.name(),
        }
    }

    /// Checks the parameters (errors name the CLI flag).
    pub fn validate(&self) -> Result<(), PlanError> {
        match self {
            Algorithm::Ga(p) => p.validate(),
            Algorithm::Qpso(p) => p.validate(),
            Algorithm::Cmaes(p) => p.validate(),
            Algorithm::Custom(c) => c.0.validate(),
        }
    }

    /// The parameters as a JSON object of `key: value` (no name), for `result.json`.
    pub fn parameters(&self) -> serde_json::Map<String, serde_json::Value> {
        let v = match self {
            Algorithm::Ga(p) => serde_json::to_value(p),
            Algorithm::Qpso(p) => serde_json::to_value(p),
            Algorithm::Cmaes(p) => serde_json::to_value(p),
            Algorithm::Custom(c) => Ok(c.0.parameters()),
        };
        match v {
            Ok(serde_json::Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        }
    }

    /// A solver over `enc` with a population of `population`, drawing from `rng`.
    pub fn build(
        &self,
        enc: Encoding,
        population: usize,
        rng: ChaCha8Rng,
    ) -> Box<dyn Solver + Send> {
        match self {
            Algorithm::Ga(p) => Box::new(Ga::new(enc, population, *p, rng)),
            Algorithm::Qpso(p) => Box::new(Qpso::new(enc, population, *p, rng)),
            Algorithm::Cmaes(p) => Box::new(Cmaes::new(enc, population, *p, rng)),
            Algorithm::Custom(c) => c.0.build(enc, population, rng),
        }
    }
}

/// What an optimizer from outside the crate provides to be run like GA and QPSO.
pub trait SolverFactory: Send + Sync {
    /// Its name in records and tables (lower case, like `ga`).
    fn name(&self) -> &str;
    /// Its parameters as a JSON object, for records.
    fn parameters(&self) -> serde_json::Value {
        serde_json::Value::Object(Default::default())
    }
    fn validate(&self) -> Result<(), PlanError> {
        Ok(())
    }
    fn build(&self, enc: Encoding, population: usize, rng: ChaCha8Rng) -> Box<dyn Solver + Send>;
}

/// A [`SolverFactory`] as a value of [`Algorithm`]: equal when name and parameters are.
#[derive(Clone)]
pub struct Custom(pub Arc<dyn SolverFactory>);

impl fmt::Debug for Custom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Custom({}, {})", self.0.name(), self.0.parameters())
    }
}

impl PartialEq for Custom {
    fn eq(&self, other: &Custom) -> bool {
        self.0.name() == other.0.name() && self.0.parameters() == other.0.parameters()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_names_match_the_variants_and_round_trip_through_serde() {
        let names: Vec<String> = Algorithm::builtin()
            .iter()
            .map(|a| a.name().to_string())
            .collect();
        assert_eq!(names, Algorithm::builtin_names());
        let paper: Vec<String> = Algorithm::paper()
            .iter()
            .map(|a| a.name().to_string())
            .collect();
        assert_eq!(paper, Algorithm::paper_names());
        for a in Algorithm::builtin() {
            let json = serde_json::to_string(&a).unwrap();
            assert!(
                json.contains(&format!("\"algorithm\":\"{}\"", a.name())),
                "{json}"
            );
            let back: Algorithm = serde_json::from_str(&json).unwrap();
            assert_eq!(back, a);
        }
        assert!(serde_json::from_str::<Algorithm>(r#"{"algorithm":"ga","bogus":1}"#).is_err());
    }
}
