//! `asdplan bench` (evaluator throughput) and `asdplan devices` (the GPU adapters).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use asdplan::studies::bench;

use super::args::{BackendArg, LevelSetArgs};
use super::{emit, make_evaluator, settings::load_any as load};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Backends to measure, comma separated (`auto`, as everywhere: a hardware GPU when
    /// there is one, else the CPU).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "auto")]
    pub backend: Vec<BackendArg>,
    /// Population sizes, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "200,2000,20000")]
    pub pop: Vec<usize>,
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper-open.toml")]
    pub scenario: PathBuf,
    /// Timed repetitions per population (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// What to time: the population evaluator, or the level set's `T*` (MODEL.md §18; both
    /// resolutions, as `plan --algo levelset` runs them; `--pop` is then unused).
    #[arg(long, value_enum, default_value = "evaluator")]
    pub algo: BenchAlgo,
    #[command(flatten)]
    pub levelset: LevelSetArgs,
    /// Also measure the shader's workgroup-per-path kernel (`evaluate`; on a time-varying
    /// grid invocation 0 walks each tile) on any GPU adapter, as backend `gpu-tile`: the
    /// kernel a hardware GPU runs for steady fields, where a software adapter and every
    /// time-varying grid run an invocation per path.
    #[arg(long)]
    pub tile_walk: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchAlgo {
    Evaluator,
    Levelset,
}

pub fn run(a: BenchArgs) -> Result<()> {
    let scenario = load(&a.scenario)?;
    if a.algo == BenchAlgo::Levelset {
        super::settings::one_current_for(&scenario, &a.scenario, "bench --algo levelset")?;
        return levelset(&a, &scenario);
    }
    if a.levelset.given() {
        bail!("--resolution and --max-time are the level set's: give them with --algo levelset");
    }
    if a.pop.is_empty() || a.pop.contains(&0) {
        bail!("--pop: expected positive population sizes, e.g. 200,2000,20000");
    }
    let mut results = Vec::new();
    for &b in &a.backend {
        let mut ev = make_evaluator(b.lib(), &scenario)?;
        for &p in &a.pop {
            results.push(bench::measure(&scenario, ev.as_mut(), p, a.reps)?);
        }
    }
    if a.tile_walk {
        let mut ev = tile_walk(&scenario)?;
        for &p in &a.pop {
            let mut r = bench::measure(&scenario, ev.as_mut(), p, a.reps)?;
            r.backend = "gpu-tile".into();
            results.push(r);
        }
    }
    // What the CPU's vortex sum skips: a point's terms through the tiles, against every
    // vortex summed directly.
    let tiles = asdplan::model::field::VortexField::new(&scenario.current).tile_stats();
    let text = if a.json {
        let tiles = tiles.map(|s| {
            serde_json::json!({
                "tiles": s.tiles,
                "tile_size_cells": s.size_cells,
                "mean_series_terms": s.mean_terms,
                "mean_near_vortices": s.mean_near,
            })
        });
        let doc = serde_json::json!({ "results": results, "cpu_vortex_tiles": tiles });
        let mut t = serde_json::to_string_pretty(&doc)?;
        t.push('\n');
        t
    } else {
        // A grid adds one bilinear lookup per segment; a time-varying one also makes the
        // segment times sequential (MODEL.md §15).
        let grid = match &scenario.current.grid {
            None => String::new(),
            Some(g) if g.is_steady() => {
                format!(" + a steady {}x{} grid lookup", g.nx(), g.ny())
            }
            Some(g) => format!(
                " + a {}x{}x{}-frame grid lookup, walked in order",
                g.nx(),
                g.ny(),
                g.frames()
            ),
        };
        let members = (scenario.current.members.as_ref()).map_or(String::new(), |m| {
            format!(" in each of {} members", m.len())
        });
        let mut t = format!(
            "scenario {} ({} segments x ({} vortices{grid}) per path{members}), cpu threads {}, median of {} reps\n",
            scenario.name,
            scenario.path.segments(),
            scenario.current.vortices.len(),
            rayon::current_num_threads(),
            a.reps
        );
        if let Some(s) = tiles {
            t += &format!(
                "cpu vortex sum: {} tiles of {:.2} cells, a point costs {:.1} series terms + {:.1} near vortices (of {})\n",
                s.tiles,
                s.size_cells,
                s.mean_terms,
                s.mean_near,
                scenario.current.vortices.len()
            );
        }
        let w = results
            .iter()
            .map(|r| r.adapter.as_deref().unwrap_or("-").len())
            .max()
            .unwrap_or(1)
            .max(7);
        t += &table(&results, w);
        t
    };
    emit(None, &text)
}

/// The throughput table; an ensemble's adds each member's paths per second.
fn table(results: &[bench::BenchResult], w: usize) -> String {
    let ensemble = results.iter().any(|r| r.members > 1);
    let mut t = format!(
        "{:<8} {:<w$} {:>11} {:>13} {:>15} {:>16} {:>8}",
        "backend", "adapter", "population", "paths/s", "ms/generation", "segments/s", "host ms"
    );
    if ensemble {
        t += &format!(" {:>16}", "member-paths/s");
    }
    t.push('\n');
    for r in results {
        t += &format!(
            "{:<8} {:<w$} {:>11} {:>13.0} {:>15.2} {:>16.3e} {:>8}",
            r.backend,
            r.adapter.as_deref().unwrap_or("-"),
            r.population,
            r.paths_per_s,
            r.ms_per_generation,
            r.segments_per_s,
            r.host_ms_per_generation
                .map_or("-".into(), |h| format!("{h:.2}"))
        );
        if ensemble {
            t += &format!(" {:>16.0}", r.member_paths_per_s);
        }
        t.push('\n');
    }
    t
}

/// The GPU evaluator of `--tile-walk` (the workgroup-per-path kernel on any adapter); an
/// ensemble's every member in one dispatch.
fn tile_walk(scenario: &asdplan::Scenario) -> Result<Box<dyn asdplan::Evaluator>> {
    use asdplan::evaluation::ensemble::{EnsembleEvaluator, EnsembleObjective, member_scenarios};
    use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator};
    let need = "--tile-walk needs a GPU adapter";
    let Some(each) = member_scenarios(scenario) else {
        let mut ev = GpuEvaluator::new(scenario, AdapterChoice::Any).context(need)?;
        ev.set_tile_walk(true);
        return Ok(Box::new(ev));
    };
    let mut ev = GpuEvaluator::for_members(&each, AdapterChoice::Any)
        .context(need)?
        .context("--tile-walk: the ensemble's members do not fit one dispatch")?;
    ev.set_tile_walk(true);
    let e = EnsembleEvaluator::joint(ev, EnsembleObjective::Mean, None);
    Ok(Box::new(e))
}

/// `bench --algo levelset`: `T*` on each backend, timed whole (the lattice, both
/// resolutions, the path), the median of `--reps`.
fn levelset(a: &BenchArgs, scenario: &asdplan::Scenario) -> Result<()> {
    use asdplan::planning::levelset;
    if a.reps == 0 {
        bail!("--reps: expected at least 1");
    }
    let mut rows = Vec::new();
    for &b in &a.backend {
        let settings = a.levelset.settings(b.lib());
        settings
            .validate(scenario)
            .map_err(|e| anyhow::anyhow!("--{e}"))?;
        let mut walls = Vec::with_capacity(a.reps);
        let mut last = None;
        for _ in 0..a.reps {
            let t = std::time::Instant::now();
            let x = levelset::solve(scenario, &settings)?;
            walls.push(t.elapsed().as_secs_f64());
            last = Some(x);
        }
        walls.sort_by(f64::total_cmp);
        let Some(x) = last else { continue };
        let f = &x.fine;
        let updates = (f.lattice.nodes() * f.steps * 3) as f64;
        rows.push(serde_json::json!({
            "backend": b.lib().name(),
            "ran_on": f.backend,
            "resolution_cells": f.resolution_cells,
            "nodes": [f.lattice.nx, f.lattice.ny],
            "steps": f.steps,
            "t_star_s": f.time_s,
            "error_estimate_s": x.error_estimate_s,
            "median_wall_s": walls[walls.len() / 2],
            "fine_wall_s": f.wall_s,
            "node_stages_per_s": updates / f.wall_s,
        }));
    }
    let text = if a.json {
        let mut t = serde_json::to_string_pretty(&serde_json::json!({ "levelset": rows }))?;
        t.push('\n');
        t
    } else {
        let mut t = format!(
            "level set on {} (T* at the resolution and at half of it, the path tracked back), cpu threads {}, median of {} reps\n",
            scenario.name,
            rayon::current_num_threads(),
            a.reps
        );
        t += &format!(
            "{:<46} {:>10} {:>11} {:>6} {:>12} {:>10} {:>10} {:>14}\n",
            "backend", "resolution", "nodes", "steps", "T* s", "+- s", "wall s", "node-stages/s"
        );
        for r in &rows {
            t += &format!(
                "{:<46} {:>10} {:>11} {:>6} {:>12.1} {:>10.1} {:>10.2} {:>14.3e}\n",
                r["ran_on"].as_str().unwrap_or("-"),
                r["resolution_cells"],
                format!("{}x{}", r["nodes"][0], r["nodes"][1]),
                r["steps"],
                r["t_star_s"].as_f64().unwrap_or(f64::NAN),
                r["error_estimate_s"].as_f64().unwrap_or(f64::NAN),
                r["median_wall_s"].as_f64().unwrap_or(f64::NAN),
                r["node_stages_per_s"].as_f64().unwrap_or(f64::NAN),
            );
        }
        t
    };
    emit(None, &text)
}

pub fn devices() -> Result<()> {
    let (list, auto) = asdplan::evaluation::gpu::list_adapters();
    let mut t = String::new();
    if list.is_empty() {
        t += "no GPU adapters found; --backend auto uses the CPU evaluator\n";
    }
    for (i, a) in list.iter().enumerate() {
        t += &format!(
            "{} [{i}] {} | backend {} | type {}{}\n",
            if Some(i) == auto { "*" } else { " " },
            a.name,
            a.backend,
            a.device_type,
            if a.hardware { "" } else { " (software)" }
        );
    }
    if !list.is_empty() {
        t += &match auto {
            Some(i) => format!("--backend auto uses [{i}] (marked *)\n"),
            None => "no hardware adapter: --backend auto uses the CPU evaluator \
                     (--backend gpu uses the first adapter listed)\n"
                .to_string(),
        };
    }
    emit(None, &t)
}
