//! Tables I–II from a study's runs: statistics per algorithm and scheme, with their gaps to
//! the graph baseline and to the level set's `T*` where the study has them, and the files
//! that show them.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{RunRecord, StudyError};
use crate::output::Artifact;
use crate::planning::graph::{Gap, Reference};
use crate::planning::levelset::Optimum;

/// What a study's gaps are measured against: the graph baseline (`baseline.json`) and the
/// level set's least time (`levelset.json`), where the study folder holds them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct References {
    pub graph: Option<Reference>,
    pub levelset: Option<Optimum>,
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
    /// Gap of the best costs to the level set's `T*`, percent (mean, std).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap_levelset_mean_pct: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap_levelset_std_pct: Option<f64>,
    /// Runs whose best cost beats `T*` by more than its error estimate: each a defect of the
    /// planner or of the level set, to report.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub below_levelset_runs: Option<usize>,
}

/// Rows in a fixed order (algorithm, then scheme: fs, cc, asd), whatever the line order,
/// so shards merged in any order give the same summary. Duplicate runs (same algorithm,
/// scheme and seed) count once: the first seen. Every row carries its gap to each reference.
pub fn summarize(records: &[RunRecord], references: &References) -> Vec<SummaryRow> {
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
            let gaps: Vec<Gap> = references
                .graph
                .map(|b| costs.iter().filter_map(|&c| b.gap(c)).collect())
                .unwrap_or_default();
            let to_optimum = references.levelset.map(|l| {
                let g: Vec<f64> = costs.iter().filter_map(|&c| l.gap_pct(c)).collect();
                let below = costs.iter().filter(|&&c| l.beaten_by(c)).count();
                (mean_std(&g), g.is_empty(), below)
            });
            let levelset = |pick: fn((f64, f64)) -> f64| {
                to_optimum.and_then(|(ms, empty, _)| (!empty).then(|| pick(ms)))
            };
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
                gap_levelset_mean_pct: levelset(|ms| ms.0),
                gap_levelset_std_pct: levelset(|ms| ms.1),
                below_levelset_runs: to_optimum.map(|t| t.2),
            }
        })
        .collect()
}

pub const CSV_HEADER: &str = "algorithm,scheme,runs,best_mean_s,best_std_s,best_min_s,best_max_s,conv_gen_mean,conv_gen_std,time_mean_s,time_std_s,gap_mean_pct,gap_std_pct,family_gap_pct,optimizer_gap_mean_pct,gap_levelset_mean_pct,gap_levelset_std_pct";

pub fn summary_csv(rows: &[SummaryRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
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
            opt(r.optimizer_gap_mean_pct),
            opt(r.gap_levelset_mean_pct),
            opt(r.gap_levelset_std_pct)
        );
    }
    s
}

/// The summary as a terminal prints it: one aligned row per optimizer and scheme, times to
/// 0.1 s and gaps to 0.001 % (summary.csv keeps every digit); the gap to `T*` where the
/// study has it.
pub fn summary_text(rows: &[SummaryRow]) -> String {
    let to_optimum = rows.iter().any(|r| r.below_levelset_runs.is_some());
    let pm = |m: f64, sd: f64, p: usize| format!("{m:.p$} ± {sd:.p$}");
    let gap = |m: Option<f64>, sd: Option<f64>| match (m, sd) {
        (Some(m), Some(sd)) => format!("{m:+.3} ± {sd:.3}"),
        (Some(m), None) => format!("{m:+.3}"),
        _ => "-".into(),
    };
    let mut s = format!(
        "{:<12} {:>5} {:>22} {:>10} {:>10} {:>11} {:>16} {:>18}\n",
        "run",
        "runs",
        "best time (s)",
        "best (s)",
        "worst (s)",
        "conv. gen.",
        "time (s)",
        "gap % to baseline"
    );
    if to_optimum {
        s.insert_str(s.len() - 1, &format!(" {:>18}", "gap % to T*"));
    }
    for r in rows {
        s += &format!(
            "{:<12} {:>5} {:>22} {:>10.1} {:>10.1} {:>11.1} {:>16} {:>18}\n",
            format!("{}-{}", r.algorithm.to_uppercase(), r.scheme.to_uppercase()),
            r.runs,
            pm(r.best_mean_s, r.best_std_s, 1),
            r.best_min_s,
            r.best_max_s,
            r.conv_gen_mean,
            pm(r.time_mean_s, r.time_std_s, 3),
            gap(r.gap_mean_pct, r.gap_std_pct),
        );
        if to_optimum {
            let g = gap(r.gap_levelset_mean_pct, r.gap_levelset_std_pct);
            s.insert_str(s.len() - 1, &format!(" {g:>18}"));
        }
    }
    s
}

pub fn summary_md(scenario_name: &str, rows: &[SummaryRow], references: &References) -> String {
    let mut s = format!(
        "# Monte Carlo study on `{scenario_name}`\n\n\
         Per algorithm and scheme: mean and sample standard deviation of the best travel \
         time (s), the convergence generation and the computation time (s), as in the \
         paper's Tables I and II, plus the best and the worst run.\n\n"
    );
    if let Some(b) = &references.graph {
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
    let levelset = references.levelset;
    if let Some(l) = levelset {
        s += &format!(
            "Level set (`--algo levelset`, MODEL.md §18, run once): the least time over all \
             paths T* = {:.1} s{}. The last column is percent of T*: no run can be below it \
             by more than its error; {}.\n\n",
            l.t_star_s,
            l.error_estimate_s
                .map_or(String::new(), |e| format!(", known to ±{e:.1} s")),
            match rows
                .iter()
                .filter_map(|r| r.below_levelset_runs)
                .sum::<usize>()
            {
                0 => "none is".to_string(),
                n => format!("**{n} are (a defect: please report it)**"),
            }
        );
    }
    let pct = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:+.3}"));
    let to_optimum = |cost: f64| levelset.map(|l| pct(l.gap_pct(cost)));
    let mut algos: Vec<&str> = rows.iter().map(|r| r.algorithm.as_str()).collect();
    algos.dedup();
    for (k, a) in algos.iter().enumerate() {
        s += &format!(
            "## Table {}: {}\n\n| scheme | runs | best mean | best std | conv. gen. mean | conv. gen. std | time mean | time std | best run (seed) | worst run (seed) | gap % (mean ± std) | optimizer gap % |{}\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|{}\n",
            roman(k + 1),
            a.to_uppercase(),
            if levelset.is_some() {
                " gap % to T* (mean ± std) |"
            } else {
                ""
            },
            if levelset.is_some() { "---:|" } else { "" },
        );
        let last = |cell: Option<String>| cell.map_or(String::new(), |c| format!(" {c} |"));
        for r in rows.iter().filter(|r| r.algorithm == *a) {
            s += &format!(
                "| {}-{} | {}{} | {:.1} | {:.1} | {:.2} | {:.2} | {:.3} | {:.3} | {:.1} ({}) | {:.1} ({}) | {} ± {} | {} |{}\n",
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
                last(levelset.map(|_| format!(
                    "{} ± {}",
                    pct(r.gap_levelset_mean_pct),
                    r.gap_levelset_std_pct.map_or("-".into(), |v| format!("{v:.3}"))
                ))),
            );
        }
        if let Some(b) = &references.graph {
            s += &format!(
                "| GRAPH (refined, deterministic) | 1 | {:.1} | 0.0 | - | - | - | - | - | - | +0.000 | - |{}\n",
                b.refined_time_s,
                last(to_optimum(b.refined_time_s)),
            );
            if let Some(f) = b.spline_family_time_s {
                s += &format!(
                    "| GRAPH (spline family, deterministic) | 1 | {f:.1} | 0.0 | - | - | - | - | - | - | {} | - |{}\n",
                    pct(b.gap(f).map(|g| g.total_pct)),
                    last(to_optimum(f)),
                );
            }
        }
        if let Some(l) = levelset {
            s += &format!(
                "| LEVEL SET (T*, deterministic) | 1 | {:.1} | 0.0 | - | - | - | - | - | - | {} | - | +0.000 ± {} |\n",
                l.t_star_s,
                pct(references
                    .graph
                    .and_then(|b| b.gap(l.t_star_s))
                    .map(|g| g.total_pct)),
                l.error_estimate_s
                    .map_or("-".into(), |e| format!("{:.3}", 100.0 * e / l.t_star_s)),
            );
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
    #[derive(Deserialize, Default)]
    struct Settings {
        #[serde(default)]
        layers_m: Option<Vec<f64>>,
    }
    #[derive(Deserialize)]
    struct File {
        #[serde(default)]
        settings: Settings,
        best_cost_s: Option<f64>,
        spline_family: Family,
    }
    let path = dir.join(BASELINE_FILE);
    let Some(text) = super::read_if_present(&path)? else {
        return Ok(None);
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
        layered: f.settings.layers_m.is_some(),
    }))
}

/// The graph baseline's result file in a study folder.
pub const BASELINE_FILE: &str = "baseline.json";

/// The level set's result file in a study folder (`plan --algo levelset --json`'s).
pub const LEVELSET_FILE: &str = "levelset.json";

/// What a study keeps of the level set's answer: `T*`, its error, the resolution it was
/// solved at (a resumed study must ask for the same).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSetRecord {
    pub optimum: Optimum,
    pub resolution_cells: f64,
}

/// The level set's answer in a study folder (`levelset.json`, written by `montecarlo
/// --reference levelset`), or `None` when the folder has none.
pub fn read_levelset(dir: &Path) -> Result<Option<LevelSetRecord>, StudyError> {
    #[derive(Deserialize)]
    struct File {
        best_cost_s: f64,
        error_estimate_s: Option<f64>,
        resolution: f64,
    }
    let path = dir.join(LEVELSET_FILE);
    let Some(text) = super::read_if_present(&path)? else {
        return Ok(None);
    };
    let bad = |why: String| StudyError::BadLevelSet {
        path: path.clone(),
        why,
    };
    let f: File = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let finite = f.best_cost_s.is_finite() && f.best_cost_s > 0.0;
    if !finite
        || f.error_estimate_s
            .is_some_and(|e| !(e >= 0.0 && e.is_finite()))
    {
        return Err(bad(format!(
            "best_cost_s {} and error_estimate_s {:?}: expected a positive time and a \
             finite, non-negative error",
            f.best_cost_s, f.error_estimate_s
        )));
    }
    Ok(Some(LevelSetRecord {
        optimum: Optimum {
            t_star_s: f.best_cost_s,
            error_estimate_s: f.error_estimate_s,
        },
        resolution_cells: f.resolution,
    }))
}

/// `summary.json`: the rows and the references they were measured against. Fields in
/// alphabetical order, as the file has always had them.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryFile<'a> {
    pub baseline: Option<&'a Reference>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levelset: Option<&'a Optimum>,
    pub rows: &'a [SummaryRow],
    pub scenario: &'a str,
}

/// The rows of `records`, and the files that show them: `summary.{csv,md,json}`,
/// `fitness.svg` and `convergence.svg`.
pub fn summary_artifacts(
    scenario_name: &str,
    records: &[RunRecord],
    references: &References,
) -> (Vec<SummaryRow>, Vec<Artifact>) {
    let rows = summarize(records, references);
    let study = crate::output::plot::Study {
        scenario: scenario_name,
        baseline_s: references.graph.map(|b| b.refined_time_s),
        optimum_s: references.levelset.map(|l| l.t_star_s),
    };
    let file = SummaryFile {
        baseline: references.graph.as_ref(),
        levelset: references.levelset.as_ref(),
        rows: &rows,
        scenario: scenario_name,
    };
    let mut files = vec![
        Artifact::new("summary.csv", summary_csv(&rows)),
        Artifact::new("summary.md", summary_md(scenario_name, &rows, references)),
        Artifact::json("summary.json", &file),
    ];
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
    files.push(Artifact::new(
        "fitness.svg",
        crate::output::plot::fitness_svg(&study, &fitness),
    ));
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
    files.push(Artifact::new(
        "convergence.svg",
        crate::output::plot::study_convergence_svg(&study, &curves),
    ));
    let members = super::member_rows(records);
    if !members.is_empty() {
        files.push(Artifact::new("members.csv", super::members_csv(&members)));
    }
    (rows, crate::output::plot::with_pngs(files))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::montecarlo::tests::rec;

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
        let rows = summarize(&rs, &References::default());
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
    fn gaps_to_the_level_set_against_hand_computation() {
        // T* = 10 s known to 0.5 s. GA-ASD: 10, 12, 14 -> gaps 0, 20, 40 %: mean 20, sample
        // std 20; none below T* - 0.5. GA-FS: 9.6 (within the error) and 9.0 (1 s below: a
        // defect to count) -> gaps -4, -10: mean -7, sample std sqrt(9 + 9) = 4.2426.
        let rs = vec![
            rec("ga", "asd", 0, Some(10.0), 5, 1.0),
            rec("ga", "asd", 1, Some(12.0), 7, 2.0),
            rec("ga", "asd", 2, Some(14.0), 9, 6.0),
            rec("ga", "fs", 0, Some(9.6), 5, 1.0),
            rec("ga", "fs", 1, Some(9.0), 5, 1.0),
            rec("ga", "fs", 2, None, 5, 1.0),
        ];
        let references = References {
            graph: None,
            levelset: Some(Optimum {
                t_star_s: 10.0,
                error_estimate_s: Some(0.5),
            }),
        };
        let rows = summarize(&rs, &references);
        let (fs, asd) = (&rows[0], &rows[1]);
        assert_eq!(asd.gap_levelset_mean_pct, Some(20.0));
        assert_eq!(asd.gap_levelset_std_pct, Some(20.0));
        assert_eq!(asd.below_levelset_runs, Some(0));
        assert!((fs.gap_levelset_mean_pct.unwrap() + 7.0).abs() < 1e-12);
        assert!((fs.gap_levelset_std_pct.unwrap() - 18f64.sqrt()).abs() < 1e-12);
        assert_eq!(fs.below_levelset_runs, Some(1));
        assert_eq!((asd.gap_mean_pct, fs.gap_mean_pct), (None, None));
        let csv = summary_csv(&rows);
        assert!(csv.contains("\nga,asd,3,12,2,10,14,7,2,3,"), "{csv}");
        assert!(csv.lines().nth(2).unwrap().ends_with(",,,,,20,20"), "{csv}");
        let md = summary_md("t", &rows, &references);
        assert!(md.contains("gap % to T*") && md.contains("**1 are"), "{md}");
        assert!(
            md.contains("| LEVEL SET (T*, deterministic) | 1 | 10.0 |"),
            "{md}"
        );
        let text = summary_text(&rows);
        assert!(
            text.lines().next().unwrap().ends_with("gap % to T*"),
            "{text}"
        );
        assert!(text.contains("+20.000 ± 20.000"), "{text}");
        // Without the level set the rows say nothing of it.
        let plain = summarize(&rs, &References::default());
        assert_eq!(plain[0].below_levelset_runs, None);
        assert!(!summary_text(&plain).contains("T*"));
    }

    #[test]
    fn tables_are_numbered_in_roman() {
        let got: Vec<String> = [1, 2, 3, 4, 9, 14].into_iter().map(roman).collect();
        assert_eq!(got, ["I", "II", "III", "IV", "IX", "XIV"]);
    }
}
