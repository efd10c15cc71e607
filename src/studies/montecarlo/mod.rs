//! Monte Carlo studies (MODEL.md §11, the paper's Section V-D): many seeded runs per
//! algorithm and scheme, each saved the moment it finishes, summarised as Tables I–II.
//!
//! A study is a list of jobs `(algorithm, scheme, seed)`. Every finished job is one line of
//! `runs.jsonl`, appended and flushed at once, so an interrupted study loses only the runs
//! in flight and `--resume` skips what is there. `--shard i/n` takes every n-th job, and
//! merging the shards' `runs.jsonl` gives the same summary as the whole study, because the
//! summary is a function of the set of lines only.

mod members;
mod merge;
mod spec;
mod summary;

pub use members::{MemberRow, member_rows, members_csv, members_text};
pub use merge::{LEVELSET_AGREEMENT, Merged, merge};
pub use spec::{SPEC_FILE, SPEC_VERSION, StudySpec};
pub use summary::{
    BASELINE_FILE, CSV_HEADER, LEVELSET_FILE, LevelSetRecord, References, SummaryRow, mean_std,
    read_baseline, read_levelset, summarize, summary_artifacts, summary_csv, summary_md,
    summary_text,
};

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::evaluation::Evaluator;
use crate::model::scenario::Scenario;
use crate::model::schemes::Scheme;
use crate::planning::opt::{Algorithm, PlanError, PlanSettings, RunResult, plan_lockstep_with};

/// A study file's text, or `None` where the folder has none: what every study file's reader
/// (`study.json`, `baseline.json`, `levelset.json`) starts with.
pub(crate) fn read_if_present(path: &Path) -> Result<Option<String>, StudyError> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(cause) => Err(StudyError::Io {
            path: path.to_owned(),
            cause,
        }),
    }
}

/// The log of finished runs in a study folder.
pub const RUNS_FILE: &str = "runs.jsonl";

/// One finished run: a line of `runs.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub algorithm: String,
    pub scheme: String,
    pub seed: u64,
    /// `None` when the run found no feasible path.
    pub best_cost_s: Option<f64>,
    pub convergence_generation: usize,
    /// Compute time attributed to this run (its share of the batched evaluations).
    pub wall_s: f64,
    pub evaluations: u64,
    /// `B_t` per iteration (`None` while infinite), for the convergence figure.
    pub best_curve: Vec<Option<f64>>,
    /// On an ensemble (MODEL.md §20, `montecarlo --over-members`): the run's best path
    /// flown in each member in turn, its arrival there (`None` where it fails in it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub members_s: Option<Vec<Option<f64>>>,
}

impl RunRecord {
    pub fn from_result(r: &RunResult) -> RunRecord {
        RunRecord {
            algorithm: r.settings.algorithm.name().into(),
            scheme: r.settings.scheme.name().into(),
            seed: r.settings.seed,
            best_cost_s: r.best.cost_s.is_finite().then_some(r.best.cost_s),
            convergence_generation: r.convergence_generation,
            wall_s: r.compute_s,
            evaluations: r.evaluations,
            best_curve: r
                .best_curve()
                .iter()
                .map(|&b| b.is_finite().then_some(b))
                .collect(),
            members_s: None,
        }
    }

    /// [`RunRecord::from_result`], on an ensemble with the best path flown in each member
    /// (the f64 CPU reference).
    pub fn of_run(scenario: &Scenario, r: &RunResult) -> RunRecord {
        let mut rec = RunRecord::from_result(r);
        rec.members_s = crate::evaluation::ensemble::trace_members(scenario, &r.best_points).map(
            |(_, each)| {
                (each.iter())
                    .map(|e| e.feasible().then_some(e.travel_time_s).flatten())
                    .collect()
            },
        );
        rec
    }

    pub fn key(&self) -> (String, String, u64) {
        (self.algorithm.clone(), self.scheme.clone(), self.seed)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The I/O error is printed in the message, not chained as a source, so that `{:#}`
    /// shows it once.
    #[error("{}: {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{}: line {line}: {message}", path.display())]
    BadLine {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("--shard: expected i/n with 0 <= i < n, got {0}")]
    Shard(String),
    #[error("{}: expected a graph baseline result (asdplan plan --algo graph --json): {why}", path.display())]
    BadBaseline { path: PathBuf, why: String },
    #[error("{}: expected a level set result (asdplan plan --algo levelset --json): {why}", path.display())]
    BadLevelSet { path: PathBuf, why: String },
    #[error("{}: not a study description (study.json): {why}", path.display())]
    BadSpec { path: PathBuf, why: String },
    #[error(
        "{}: this study was run with other settings ({why}); resume it with the same \
         scenario file and planner flags, or choose another --out",
        path.display()
    )]
    OtherSettings { path: PathBuf, why: String },
    #[error("{}: no runs.jsonl there", .0.display())]
    NoRuns(PathBuf),
    #[error(
        "{}: its {what} differ from {}'s ({why}): not shards of one study",
        dir.display(),
        first.display()
    )]
    NotShards {
        dir: PathBuf,
        what: &'static str,
        why: String,
        first: PathBuf,
    },
    #[error(
        "the optimizer `{0}` comes from outside asdplan and has no record form, so its study \
         cannot be written to study.json"
    )]
    NotRecordable(String),
}

/// Which part of a study this process runs: jobs `k` with `k % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub fn parse(s: &str) -> Result<Shard, StudyError> {
        let bad = || StudyError::Shard(s.to_owned());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// A study: `runs` seeds `seed0 + r` of every algorithm and scheme, on top of `base`.
#[derive(Debug, Clone)]
pub struct Study {
    pub algorithms: Vec<Algorithm>,
    pub schemes: Vec<Scheme>,
    pub runs: usize,
    pub seed0: u64,
    pub base: PlanSettings,
    pub shard: Shard,
}

impl Study {
    /// Every job of this shard, in study order.
    pub fn jobs(&self) -> Vec<PlanSettings> {
        let mut jobs = Vec::new();
        let mut k = 0;
        for algorithm in &self.algorithms {
            for &scheme in &self.schemes {
                for r in 0..self.runs {
                    if k % self.shard.count == self.shard.index {
                        jobs.push(PlanSettings {
                            algorithm: algorithm.clone(),
                            scheme,
                            seed: self.seed0 + r as u64,
                            ..self.base.clone()
                        });
                    }
                    k += 1;
                }
            }
        }
        jobs
    }
}

/// Reads `runs.jsonl` (missing file: no runs). A torn last line, left by an interrupted
/// write, is ignored; a bad line elsewhere is an error.
pub fn read_runs(path: &Path) -> Result<Vec<RunRecord>, StudyError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(cause) => {
            return Err(StudyError::Io {
                path: path.to_owned(),
                cause,
            });
        }
    };
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::with_capacity(lines.len());
    for (i, l) in lines.iter().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str(l) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {}
            Err(e) => {
                return Err(StudyError::BadLine {
                    path: path.to_owned(),
                    line: i + 1,
                    message: e.to_string(),
                });
            }
        }
    }
    Ok(out)
}

/// Appends finished runs to `runs.jsonl`, one flushed line each.
pub struct RunLog {
    path: PathBuf,
    file: std::fs::File,
}

impl RunLog {
    pub fn open(path: &Path) -> Result<RunLog, StudyError> {
        let err = |cause| StudyError::Io {
            path: path.to_owned(),
            cause,
        };
        // A torn last line from an interrupted write is cut off before appending.
        if let Ok(text) = std::fs::read_to_string(path)
            && !text.is_empty()
            && !text.ends_with('\n')
        {
            let keep = text.rfind('\n').map_or(0, |i| i + 1);
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(err)?;
            f.set_len(keep as u64).map_err(err)?;
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(err)?;
        Ok(RunLog {
            path: path.to_owned(),
            file,
        })
    }

    pub fn append(&mut self, r: &RunRecord) -> Result<(), StudyError> {
        let line = record_line(r);
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(|cause| StudyError::Io {
                path: self.path.clone(),
                cause,
            })
    }
}

/// A run as one line of `runs.jsonl`, newline included.
pub fn record_line(r: &RunRecord) -> String {
    // A RunRecord is strings, numbers and options: serialising it cannot fail.
    let mut line = serde_json::to_string(r).unwrap_or_default();
    line.push('\n');
    line
}

/// The jobs with no record in `done`, in study order.
pub fn pending<'a>(jobs: &'a [PlanSettings], done: &[RunRecord]) -> Vec<&'a PlanSettings> {
    let finished: std::collections::HashSet<_> = done.iter().map(RunRecord::key).collect();
    jobs.iter()
        .filter(|j| {
            !finished.contains(&(
                j.algorithm.name().to_string(),
                j.scheme.name().to_string(),
                j.seed,
            ))
        })
        .collect()
}

/// Runs the jobs not yet in `done`, grouped by algorithm and scheme, each group's runs in
/// lockstep on `evaluator` (one batched evaluation per generation), calling `on_done` as
/// each finishes.
pub fn run_study(
    scenario: &Scenario,
    jobs: &[PlanSettings],
    done: &[RunRecord],
    evaluator: &mut dyn Evaluator,
    batch: usize,
    on_done: &mut dyn FnMut(RunRecord) -> Result<(), StudyError>,
) -> Result<(), StudyError> {
    let pending = pending(jobs, done);
    let mut first_error = None;
    for group in pending.chunk_by(|a, b| a.algorithm == b.algorithm && a.scheme == b.scheme) {
        for part in group.chunks(batch.max(1)) {
            let sets: Vec<PlanSettings> = part.iter().map(|s| (*s).clone()).collect();
            plan_lockstep_with(
                scenario,
                &sets,
                evaluator,
                &mut |_, _| ControlFlow::Continue(()),
                &mut |_, r| {
                    if first_error.is_none()
                        && let Err(e) = on_done(RunRecord::of_run(scenario, &r))
                    {
                        first_error = Some(e);
                    }
                },
            )?;
            if let Some(e) = first_error.take() {
                return Err(e);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record for the tests of this module and its children.
    pub(crate) fn rec(
        a: &str,
        s: &str,
        seed: u64,
        best: Option<f64>,
        conv: usize,
        t: f64,
    ) -> RunRecord {
        RunRecord {
            algorithm: a.into(),
            scheme: s.into(),
            seed,
            best_cost_s: best,
            convergence_generation: conv,
            wall_s: t,
            evaluations: 100,
            best_curve: vec![best],
            members_s: None,
        }
    }

    #[test]
    fn shards_partition_the_jobs() {
        let study = |shard| Study {
            algorithms: Algorithm::paper(),
            schemes: vec![Scheme::Fs, Scheme::Asd { per_annulus: 1 }],
            runs: 5,
            seed0: 10,
            base: PlanSettings::default(),
            shard,
        };
        let whole = study(Shard::WHOLE).jobs();
        assert_eq!(whole.len(), 20);
        let mut parts: Vec<PlanSettings> = (0..3)
            .flat_map(|i| study(Shard { index: i, count: 3 }).jobs())
            .collect();
        assert_eq!(parts.len(), 20);
        let key = |p: &PlanSettings| (p.algorithm.name().to_string(), p.scheme.name(), p.seed);
        parts.sort_by_key(key);
        let mut w = whole.clone();
        w.sort_by_key(key);
        assert_eq!(parts, w);
        assert!(Shard::parse("3/3").is_err() && Shard::parse("x").is_err());
        assert_eq!(Shard::parse("1/4").unwrap(), Shard { index: 1, count: 4 });
    }

    #[test]
    fn a_torn_last_line_is_ignored_and_cut_before_appending() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("runs.jsonl");
        let r = rec("qpso", "cc", 3, Some(5.0), 4, 0.5);
        let line = serde_json::to_string(&r).unwrap();
        std::fs::write(&p, format!("{line}\n{}", &line[..20])).unwrap();
        assert_eq!(read_runs(&p).unwrap(), vec![r.clone()]);
        let mut log = RunLog::open(&p).unwrap();
        log.append(&r).unwrap();
        assert_eq!(read_runs(&p).unwrap(), vec![r.clone(), r]);
        std::fs::write(&p, "garbage\n{}\n").unwrap();
        assert!(matches!(
            read_runs(&p),
            Err(StudyError::BadLine { line: 1, .. })
        ));
    }
}
