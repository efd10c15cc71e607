//! Monte Carlo studies (MODEL.md §11, the paper's Section V-D): many seeded runs per
//! algorithm and scheme, each saved the moment it finishes, summarised as Tables I–II.
//!
//! A study is a list of jobs `(algorithm, scheme, seed)`. Every finished job is one line of
//! `runs.jsonl`, appended and flushed at once, so an interrupted study loses only the runs
//! in flight and `--resume` skips what is there. `--shard i/n` takes every n-th job, and
//! merging the shards' `runs.jsonl` gives the same summary as the whole study, because the
//! summary is a function of the set of lines only.

use std::collections::BTreeMap;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::evaluate::Evaluator;
use crate::graph::{Gap, Reference};
use crate::opt::{Algorithm, PlanError, PlanResult, PlanSettings, plan_lockstep_with};
use crate::scenario::Scenario;
use crate::schemes::Scheme;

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
}

impl RunRecord {
    pub fn from_result(r: &PlanResult) -> RunRecord {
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
        }
    }

    pub fn key(&self) -> (String, String, u64) {
        (self.algorithm.clone(), self.scheme.clone(), self.seed)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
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
        Err(source) => {
            return Err(StudyError::Io {
                path: path.to_owned(),
                source,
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
        let err = |source| StudyError::Io {
            path: path.to_owned(),
            source,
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
        let mut line = serde_json::to_string(r).expect("a record serializes");
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(|source| StudyError::Io {
                path: self.path.clone(),
                source,
            })
    }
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
                        && let Err(e) = on_done(RunRecord::from_result(&r))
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

/// Mean and sample standard deviation (0 for fewer than two values).
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    (mean, var.sqrt())
}

/// One row of Tables I–II.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    pub algorithm: String,
    pub scheme: String,
    pub runs: usize,
    /// Runs with no feasible path (left out of the fitness statistics).
    pub infeasible_runs: usize,
    pub best_mean_s: f64,
    pub best_std_s: f64,
    pub best_min_s: f64,
    pub best_max_s: f64,
    pub best_run_seed: Option<u64>,
    pub worst_run_seed: Option<u64>,
    pub conv_gen_mean: f64,
    pub conv_gen_std: f64,
    pub time_mean_s: f64,
    pub time_std_s: f64,
    /// Gap of the best costs to the graph baseline's refined time, percent (mean, std).
    pub gap_mean_pct: Option<f64>,
    pub gap_std_pct: Option<f64>,
    /// What the spline family itself costs over the refined path, percent (one value: the
    /// baseline is deterministic).
    pub family_gap_pct: Option<f64>,
    /// The mean gap left to the optimizer (`gap_mean_pct - family_gap_pct`), percent.
    pub optimizer_gap_mean_pct: Option<f64>,
}

/// Rows in a fixed order (algorithm, then scheme: fs, cc, asd), whatever the line order,
/// so shards merged in any order give the same summary. Duplicate runs (same algorithm,
/// scheme and seed) count once: the first seen. With a baseline, every row carries its gap.
pub fn summarize(records: &[RunRecord], baseline: Option<&Reference>) -> Vec<SummaryRow> {
    let rank = |s: &str| match s {
        "fs" => 0,
        "cc" => 1,
        "asd" => 2,
        _ => 3,
    };
    let mut seen = std::collections::HashSet::new();
    let mut groups: BTreeMap<(String, u8, String), Vec<&RunRecord>> = BTreeMap::new();
    for r in records {
        if seen.insert(r.key()) {
            groups
                .entry((r.algorithm.clone(), rank(&r.scheme), r.scheme.clone()))
                .or_default()
                .push(r);
        }
    }
    groups
        .into_iter()
        .map(|((algorithm, _, scheme), mut rs)| {
            rs.sort_by_key(|r| r.seed);
            let best: Vec<(f64, u64)> = rs
                .iter()
                .filter_map(|r| r.best_cost_s.map(|b| (b, r.seed)))
                .collect();
            let costs: Vec<f64> = best.iter().map(|b| b.0).collect();
            let (best_mean_s, best_std_s) = mean_std(&costs);
            let min = best.iter().copied().min_by(|a, b| a.0.total_cmp(&b.0));
            let max = best.iter().copied().max_by(|a, b| a.0.total_cmp(&b.0));
            let conv: Vec<f64> = rs.iter().map(|r| r.convergence_generation as f64).collect();
            let time: Vec<f64> = rs.iter().map(|r| r.wall_s).collect();
            let (conv_gen_mean, conv_gen_std) = mean_std(&conv);
            let (time_mean_s, time_std_s) = mean_std(&time);
            let gaps: Vec<Gap> = baseline
                .map(|b| costs.iter().filter_map(|&c| b.gap(c)).collect())
                .unwrap_or_default();
            let (gap_mean, gap_std) =
                mean_std(&gaps.iter().map(|g| g.total_pct).collect::<Vec<_>>());
            let some = |x: f64| (!gaps.is_empty()).then_some(x);
            let family = gaps.first().and_then(|g| g.family_pct);
            SummaryRow {
                algorithm,
                scheme,
                runs: rs.len(),
                infeasible_runs: rs.len() - best.len(),
                best_mean_s,
                best_std_s,
                best_min_s: min.map_or(f64::NAN, |m| m.0),
                best_max_s: max.map_or(f64::NAN, |m| m.0),
                best_run_seed: min.map(|m| m.1),
                worst_run_seed: max.map(|m| m.1),
                conv_gen_mean,
                conv_gen_std,
                time_mean_s,
                time_std_s,
                gap_mean_pct: some(gap_mean),
                gap_std_pct: some(gap_std),
                family_gap_pct: family,
                optimizer_gap_mean_pct: family.and_then(|f| some(gap_mean - f)),
            }
        })
        .collect()
}

pub const CSV_HEADER: &str = "algorithm,scheme,runs,best_mean_s,best_std_s,best_min_s,best_max_s,conv_gen_mean,conv_gen_std,time_mean_s,time_std_s,gap_mean_pct,gap_std_pct,family_gap_pct,optimizer_gap_mean_pct";

pub fn summary_csv(rows: &[SummaryRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.algorithm,
            r.scheme,
            r.runs,
            r.best_mean_s,
            r.best_std_s,
            r.best_min_s,
            r.best_max_s,
            r.conv_gen_mean,
            r.conv_gen_std,
            r.time_mean_s,
            r.time_std_s,
            opt(r.gap_mean_pct),
            opt(r.gap_std_pct),
            opt(r.family_gap_pct),
            opt(r.optimizer_gap_mean_pct)
        );
    }
    s
}

pub fn summary_md(
    scenario_name: &str,
    rows: &[SummaryRow],
    baseline: Option<&Reference>,
) -> String {
    let mut s = format!(
        "# Monte Carlo study on `{scenario_name}`\n\n\
         Per algorithm and scheme: mean and sample standard deviation of the best travel \
         time (s), the convergence generation and the computation time (s), as in the \
         paper's Tables I and II, plus the best and the worst run.\n\n"
    );
    if let Some(b) = baseline {
        s += &format!(
            "Graph baseline (`--algo graph`, run once: it is deterministic): refined path \
             {:.1} s, the scenario's spline family {}. The gap columns are percent of the \
             refined time: the mean gap of the best costs (± std), and the part of it left \
             to the optimizer (the rest is what the spline family itself costs).\n\n",
            b.refined_time_s,
            b.spline_family_time_s
                .map_or("(no feasible fit)".into(), |f| format!("{f:.1} s"))
        );
    }
    let pct = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:+.3}"));
    let mut algos: Vec<&str> = rows.iter().map(|r| r.algorithm.as_str()).collect();
    algos.dedup();
    for (k, a) in algos.iter().enumerate() {
        s += &format!(
            "## Table {}: {}\n\n| scheme | runs | best mean | best std | conv. gen. mean | conv. gen. std | time mean | time std | best run (seed) | worst run (seed) | gap % (mean ± std) | optimizer gap % |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
            roman(k + 1),
            a.to_uppercase()
        );
        for r in rows.iter().filter(|r| r.algorithm == *a) {
            s += &format!(
                "| {}-{} | {}{} | {:.1} | {:.1} | {:.2} | {:.2} | {:.3} | {:.3} | {:.1} ({}) | {:.1} ({}) | {} ± {} | {} |\n",
                r.algorithm.to_uppercase(),
                r.scheme.to_uppercase(),
                r.runs,
                if r.infeasible_runs > 0 {
                    format!(" ({} infeasible)", r.infeasible_runs)
                } else {
                    String::new()
                },
                r.best_mean_s,
                r.best_std_s,
                r.conv_gen_mean,
                r.conv_gen_std,
                r.time_mean_s,
                r.time_std_s,
                r.best_min_s,
                r.best_run_seed.map_or("-".into(), |x| x.to_string()),
                r.best_max_s,
                r.worst_run_seed.map_or("-".into(), |x| x.to_string()),
                pct(r.gap_mean_pct),
                r.gap_std_pct.map_or("-".into(), |v| format!("{v:.3}")),
                pct(r.optimizer_gap_mean_pct),
            );
        }
        if let Some(b) = baseline {
            s += &format!(
                "| GRAPH (refined, deterministic) | 1 | {:.1} | 0.0 | - | - | - | - | - | - | +0.000 | - |\n",
                b.refined_time_s
            );
            if let Some(f) = b.spline_family_time_s {
                s += &format!(
                    "| GRAPH (spline family, deterministic) | 1 | {f:.1} | 0.0 | - | - | - | - | - | - | {} | - |\n",
                    pct(b.gap(f).map(|g| g.total_pct))
                );
            }
        }
        s.push('\n');
    }
    s
}

/// `I`, `II`, ... for table numbers (one table per optimizer, as the paper's I and II).
fn roman(mut n: usize) -> String {
    const DIGITS: [(usize, &str); 13] = [
        (1000, "M"),
        (900, "CM"),
        (500, "D"),
        (400, "CD"),
        (100, "C"),
        (90, "XC"),
        (50, "L"),
        (40, "XL"),
        (10, "X"),
        (9, "IX"),
        (5, "V"),
        (4, "IV"),
        (1, "I"),
    ];
    let mut s = String::new();
    for (v, d) in DIGITS {
        while n >= v {
            s += d;
            n -= v;
        }
    }
    s
}

/// The baseline of a study folder: `baseline.json` (the graph baseline's `result.json`,
/// written by `montecarlo` as a study's first step), or `None` when the folder has none.
pub fn read_baseline(dir: &Path) -> Result<Option<Reference>, StudyError> {
    #[derive(Deserialize)]
    struct Family {
        time_s: Option<f64>,
    }
    #[derive(Deserialize)]
    struct File {
        best_cost_s: Option<f64>,
        spline_family: Family,
    }
    let path = dir.join(BASELINE_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(StudyError::Io { path, source }),
    };
    let bad = |why: String| StudyError::BadBaseline {
        path: path.clone(),
        why,
    };
    let f: File = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let refined_time_s = f
        .best_cost_s
        .ok_or_else(|| bad("best_cost_s is null: the baseline found no feasible path".into()))?;
    Ok(Some(Reference {
        refined_time_s,
        spline_family_time_s: f.spline_family.time_s,
    }))
}

/// The graph baseline's result file in a study folder.
pub const BASELINE_FILE: &str = "baseline.json";

/// Writes `summary.{md,csv,json}`, `fitness.svg` and `convergence.svg` for `records`.
pub fn write_summary(
    dir: &Path,
    scenario_name: &str,
    records: &[RunRecord],
    baseline: Option<&Reference>,
) -> Result<Vec<SummaryRow>, crate::output::WriteError> {
    use crate::output::write_atomic;
    let rows = summarize(records, baseline);
    write_atomic(&dir.join("summary.csv"), summary_csv(&rows).as_bytes())?;
    write_atomic(
        &dir.join("summary.md"),
        summary_md(scenario_name, &rows, baseline).as_bytes(),
    )?;
    let json = serde_json::json!({
        "scenario": scenario_name,
        "baseline": baseline,
        "rows": rows,
    });
    crate::report::write_json(&dir.join("summary.json"), &json)?;
    let label =
        |r: &SummaryRow| format!("{}-{}", r.algorithm.to_uppercase(), r.scheme.to_uppercase());
    let of = |r: &SummaryRow| -> Vec<&RunRecord> {
        records
            .iter()
            .filter(|x| x.algorithm == r.algorithm && x.scheme == r.scheme)
            .collect()
    };
    let fitness: Vec<(String, Vec<f64>)> = rows
        .iter()
        .map(|r| {
            (
                label(r),
                of(r).iter().filter_map(|x| x.best_cost_s).collect(),
            )
        })
        .collect();
    write_atomic(
        &dir.join("fitness.svg"),
        crate::plot::fitness_svg(&fitness).as_bytes(),
    )?;
    let curves: Vec<(String, Vec<Vec<f64>>)> = rows
        .iter()
        .map(|r| {
            let cs = of(r)
                .iter()
                .map(|x| {
                    x.best_curve
                        .iter()
                        .map(|b| b.unwrap_or(f64::INFINITY))
                        .collect()
                })
                .collect();
            (label(r), cs)
        })
        .collect();
    write_atomic(
        &dir.join("convergence.svg"),
        crate::plot::study_convergence_svg(&curves).as_bytes(),
    )?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(a: &str, s: &str, seed: u64, best: Option<f64>, conv: usize, t: f64) -> RunRecord {
        RunRecord {
            algorithm: a.into(),
            scheme: s.into(),
            seed,
            best_cost_s: best,
            convergence_generation: conv,
            wall_s: t,
            evaluations: 100,
            best_curve: vec![best],
        }
    }

    #[test]
    fn statistics_against_hand_computation() {
        // GA-ASD: best 10, 12, 14 -> mean 12, sample std sqrt(((4 + 0 + 4) / 2)) = 2;
        // conv 5, 7, 9 -> 7, 2; time 1, 2, 6 -> 3, sqrt((4 + 1 + 9) / 2) = sqrt(7).
        let rs = vec![
            rec("ga", "asd", 2, Some(14.0), 9, 6.0),
            rec("ga", "asd", 0, Some(10.0), 5, 1.0),
            rec("ga", "asd", 1, Some(12.0), 7, 2.0),
            rec("ga", "fs", 0, None, 100, 1.0),
            rec("ga", "fs", 1, Some(20.0), 50, 3.0),
            rec("ga", "asd", 1, Some(99.0), 1, 1.0), // a duplicate: ignored
        ];
        let rows = summarize(&rs, None);
        assert_eq!(rows.len(), 2);
        let (fs, asd) = (&rows[0], &rows[1]);
        assert_eq!((fs.scheme.as_str(), asd.scheme.as_str()), ("fs", "asd"));
        assert_eq!(asd.runs, 3);
        assert_eq!((asd.best_mean_s, asd.best_std_s), (12.0, 2.0));
        assert_eq!((asd.best_min_s, asd.best_max_s), (10.0, 14.0));
        assert_eq!((asd.best_run_seed, asd.worst_run_seed), (Some(0), Some(2)));
        assert_eq!((asd.conv_gen_mean, asd.conv_gen_std), (7.0, 2.0));
        assert_eq!(asd.time_mean_s, 3.0);
        assert!((asd.time_std_s - 7f64.sqrt()).abs() < 1e-15);
        assert_eq!((fs.runs, fs.infeasible_runs), (2, 1));
        assert_eq!((fs.best_mean_s, fs.best_std_s), (20.0, 0.0));
        let csv = summary_csv(&rows);
        assert!(csv.starts_with(CSV_HEADER));
        assert!(csv.contains("\nga,asd,3,12,2,10,14,7,2,3,"), "{csv}");
    }

    #[test]
    fn tables_are_numbered_in_roman() {
        let got: Vec<String> = [1, 2, 3, 4, 9, 14].into_iter().map(roman).collect();
        assert_eq!(got, ["I", "II", "III", "IV", "IX", "XIV"]);
    }

    #[test]
    fn shards_partition_the_jobs() {
        let study = |shard| Study {
            algorithms: Algorithm::builtin(),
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
