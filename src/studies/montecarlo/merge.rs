//! `montecarlo-merge`: the shards of one study, each run by its own process (`--shard i/n`),
//! put back together. The summary is a function of the set of runs only, so the merged
//! summary is the whole study's.

use std::path::{Path, PathBuf};

use super::summary::{
    BASELINE_FILE, LEVELSET_FILE, LevelSetRecord, References, read_baseline, read_levelset,
    summary_artifacts,
};
use super::{RUNS_FILE, RunRecord, StudyError, StudySpec, SummaryRow, read_runs};
use crate::output::Artifact;
use crate::planning::graph::Reference;

/// How far apart two shards' `T*` may lie and still be one study's: the CPU and GPU level
/// sets agree to this (relative), so shards may have run on either.
pub const LEVELSET_AGREEMENT: f64 = 1e-5;

/// The runs of several shards, with the spec and the references they all agree on.
#[derive(Debug, Clone)]
pub struct Merged {
    /// Every run once (the first seen of duplicates), in shard order.
    pub runs: Vec<RunRecord>,
    pub spec: Option<StudySpec>,
    /// The baseline and the file it came from (copied as it is into the merged folder).
    pub baseline: Option<(PathBuf, Reference)>,
    /// The level set's answer and its file (the first shard's), where the shards have one.
    pub levelset: Option<(PathBuf, LevelSetRecord)>,
}

/// Reads the shards in `dirs` and checks that they are parts of one study: the same spec
/// (where shards have one), the same baseline and the same `T*` (to [`LEVELSET_AGREEMENT`],
/// at the same resolution). Nothing is written.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged, StudyError> {
    let mut runs = Vec::new();
    let mut spec: Option<(PathBuf, StudySpec)> = None;
    let mut baseline: Option<(PathBuf, Reference)> = None;
    let mut levelset: Option<(PathBuf, LevelSetRecord)> = None;
    for d in dirs {
        let p = d.join(RUNS_FILE);
        if !p.exists() {
            return Err(StudyError::NoRuns(d.clone()));
        }
        runs.extend(read_runs(&p)?);
        if let Some(s) = StudySpec::read(d)? {
            match &spec {
                None => spec = Some((d.join(super::SPEC_FILE), s)),
                Some((first, f)) => {
                    let labels = (
                        format!("in {}", first.display()),
                        format!("in {}", d.display()),
                    );
                    if let Some(why) = f.conflict(&s, (&labels.0, &labels.1)) {
                        return Err(not_shards(d, "study settings", why, first));
                    }
                    spec = Some((first.clone(), f.union(&s)));
                }
            }
        }
        if let Some(r) = read_baseline(d)? {
            match &baseline {
                None => baseline = Some((d.join(BASELINE_FILE), r)),
                Some((first, f)) if *f != r => {
                    let why = format!(
                        "refined {:.3} s here, {:.3} s there",
                        r.refined_time_s, f.refined_time_s
                    );
                    return Err(not_shards(d, "graph baseline", why, first));
                }
                Some(_) => {}
            }
        }
        if let Some(l) = read_levelset(d)? {
            match &levelset {
                None => levelset = Some((d.join(LEVELSET_FILE), l)),
                Some((first, f)) => {
                    let (a, b) = (l.optimum.t_star_s, f.optimum.t_star_s);
                    let why = if l.resolution_cells != f.resolution_cells {
                        Some(format!(
                            "solved at {} cells here, {} cells there",
                            l.resolution_cells, f.resolution_cells
                        ))
                    } else if (a - b).abs() > LEVELSET_AGREEMENT * b {
                        Some(format!("T* {a:.3} s here, {b:.3} s there"))
                    } else {
                        None
                    };
                    if let Some(why) = why {
                        return Err(not_shards(d, "level set references", why, first));
                    }
                }
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    runs.retain(|r| seen.insert(r.key()));
    Ok(Merged {
        runs,
        spec: spec.map(|(_, s)| s),
        baseline,
        levelset,
    })
}

fn not_shards(dir: &Path, what: &'static str, why: String, first: &Path) -> StudyError {
    StudyError::NotShards {
        dir: dir.to_owned(),
        what,
        why,
        first: first.to_owned(),
    }
}

impl Merged {
    /// The merged folder's files: `runs.jsonl`, and `study.json`, `baseline.json` and
    /// `levelset.json` when the shards have them (the first shard's, as it is), and the
    /// summary's.
    pub fn artifacts(&self) -> Result<(Vec<SummaryRow>, Vec<Artifact>), StudyError> {
        let mut lines = String::new();
        for r in &self.runs {
            lines += &super::record_line(r);
        }
        let mut files = vec![Artifact::new(RUNS_FILE, lines)];
        if let Some(s) = &self.spec {
            files.push(s.artifact());
        }
        let copies = [
            (BASELINE_FILE, self.baseline.as_ref().map(|b| &b.0)),
            (LEVELSET_FILE, self.levelset.as_ref().map(|l| &l.0)),
        ];
        for (name, from) in copies {
            let Some(from) = from else { continue };
            let bytes = std::fs::read(from).map_err(|cause| StudyError::Io {
                path: from.clone(),
                cause,
            })?;
            files.push(Artifact::new(name, bytes));
        }
        let references = References {
            graph: self.baseline.as_ref().map(|(_, r)| *r),
            levelset: self.levelset.as_ref().map(|(_, l)| l.optimum),
        };
        let (rows, summary) = summary_artifacts("merged study", &self.runs, &references);
        files.extend(summary);
        Ok((rows, files))
    }
}
