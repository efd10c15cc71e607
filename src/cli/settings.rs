//! Raw flags made into the library's checked settings. Every error names the flag.

use std::path::Path;

use anyhow::{Context as _, Result, anyhow, bail};

use asdplan::Scenario;
use asdplan::evaluation::backend::Backend;
use asdplan::model::scenario::Frames;
use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::planning::graph::{GraphSettings, Neighbourhood};
use asdplan::planning::opt::PAPER_SIZE;
use asdplan::planning::opt::{
    Algorithm, CmaesParams, GaParams, PlanSettings, QpsoParams, Selection, StopRule,
};

use super::args::{BackendArg, GraphArgs, PlannerArgs, RunArgs, SchemeArg, SelectionArg};

impl PlannerArgs {
    /// The registry's optimizer `name` with the parameters these flags give it (optimizers
    /// without flags of their own keep their defaults).
    pub fn algorithm(&self, name: &str) -> Result<Algorithm> {
        let mut a = Algorithm::by_name(name).ok_or_else(|| {
            anyhow!(
                "--algo: expected one of {}, got {name}",
                Algorithm::builtin_names().join(", ")
            )
        })?;
        match &mut a {
            Algorithm::Ga(p) => {
                *p = GaParams {
                    elite_fraction: self.elite_fraction,
                    crossover_fraction: self.crossover_fraction,
                    ratio: self.ratio,
                    mutation_rate: self.mutation_rate,
                    selection: match self.selection {
                        SelectionArg::InverseCost => Selection::InverseCost,
                        SelectionArg::Rank => Selection::Rank,
                    },
                }
            }
            Algorithm::Qpso(p) => {
                *p = QpsoParams {
                    beta_start: self.beta_start,
                    beta_end: self.beta_end,
                }
            }
            Algorithm::Cmaes(p) => {
                *p = CmaesParams {
                    sigma0: self.sigma0,
                }
            }
            Algorithm::Custom(_) => {}
        }
        Ok(a)
    }

    pub fn scheme(&self, s: SchemeArg) -> Scheme {
        match s {
            SchemeArg::Fs => Scheme::Fs,
            SchemeArg::Open => Scheme::Open,
            SchemeArg::Cc => Scheme::Cc,
            SchemeArg::Asd => Scheme::Asd {
                per_annulus: self.per_annulus,
            },
        }
    }
}

impl RunArgs {
    /// The settings of one run, checked (errors name the flag). `default_stop` is the
    /// command's default for `--stop`.
    pub fn settings(
        &self,
        algorithm: Algorithm,
        scheme: SchemeArg,
        default_stop: bool,
    ) -> Result<PlanSettings> {
        self.settings_sized(algorithm, scheme, default_stop, PAPER_SIZE)
    }

    /// [`RunArgs::settings`] with another default `(population, iterations)`.
    pub fn settings_sized(
        &self,
        algorithm: Algorithm,
        scheme: SchemeArg,
        default_stop: bool,
        (pop, iters): (usize, usize),
    ) -> Result<PlanSettings> {
        let p = &self.planner;
        let settings = PlanSettings {
            algorithm,
            scheme: p.scheme(scheme),
            population: p.pop.unwrap_or(pop),
            iterations: p.iters.unwrap_or(iters),
            seed: self.seed,
            stop: self.stop.unwrap_or(default_stop),
            stop_rule: StopRule {
                window: p.window,
                tol: p.tol,
            },
        };
        settings.validate().map_err(|e| anyhow!("--{e}"))?;
        Ok(settings)
    }

    /// The registry's optimizers `names` with these flags' parameters, each checked as a
    /// run would be (errors name the flag), so that a bad value is refused before anything
    /// is written, whichever optimizer it belongs to.
    pub fn algorithms<S: AsRef<str>>(
        &self,
        names: &[S],
        default_stop: bool,
    ) -> Result<Vec<Algorithm>> {
        names
            .iter()
            .map(|name| {
                let a = self.planner.algorithm(name.as_ref())?;
                self.settings(a.clone(), SchemeArg::Asd, default_stop)?;
                Ok(a)
            })
            .collect()
    }

    /// `--out`, for the commands that need a folder.
    pub fn out_dir(&self, command: &str) -> Result<&Path> {
        self.out
            .as_deref()
            .ok_or_else(|| anyhow!("--out: `{command}` needs a folder for its files (--out DIR)"))
    }

    pub fn backend(&self) -> Backend {
        self.backend.lib()
    }
}

impl BackendArg {
    pub fn lib(self) -> Backend {
        match self {
            BackendArg::Auto => Backend::Auto,
            BackendArg::Cpu => Backend::Cpu,
            BackendArg::Gpu => Backend::Gpu,
        }
    }
}

/// Checks that the scenario's control points suit every scheme (ASD's `q` must divide `m`).
pub fn check_schemes(scenario: &Scenario, file: &Path, schemes: &[Scheme]) -> Result<()> {
    for s in schemes {
        Encoding::new(scenario, *s)
            .with_context(|| format!("{}: path.control_points", file.display()))?;
    }
    Ok(())
}

impl GraphArgs {
    pub fn settings(&self) -> Result<GraphSettings> {
        let Some(neighbourhood) = Neighbourhood::from_count(self.neighbours) else {
            bail!(
                "--neighbours: expected 8, 16 or 32, got {}",
                self.neighbours
            );
        };
        Ok(GraphSettings {
            spacing_cells: self.spacing,
            neighbourhood,
            legs: self.legs,
            iterations: self.refine_iters,
            routes: !self.single_route,
        })
    }

    /// The settings, checked against the scenario (errors name the flag).
    pub fn checked(&self, scenario: &Scenario) -> Result<GraphSettings> {
        let settings = self.settings()?;
        settings.validate(scenario).map_err(|e| anyhow!("--{e}"))?;
        Ok(settings)
    }

    /// The baseline a study measures against where `wanted` (in 3-D the graph over depth
    /// layers).
    pub fn for_study(&self, scenario: &Scenario, wanted: bool) -> Result<Option<GraphSettings>> {
        wanted.then(|| self.checked(scenario)).transpose()
    }
}

/// A scenario file, read and validated; a goal an obstacle covers is a warning (valid, but
/// most likely no path will be feasible).
pub fn load(path: &Path) -> Result<Scenario> {
    one_current(load_with(path, Frames::All)?, path)
}

/// [`load`], an ensemble (MODEL.md §20) included: what `eval` and `current` read.
pub fn load_any(path: &Path) -> Result<Scenario> {
    load_with(path, Frames::All)
}

/// `s`, unless it is an ensemble, which the commands of [`one_current_for`]'s message take.
fn one_current(s: Scenario, path: &Path) -> Result<Scenario> {
    one_current_for(&s, path, "this command")?;
    Ok(s)
}

/// An error where `s` is an ensemble (MODEL.md §20), which `what` does not take.
pub fn one_current_for(s: &Scenario, path: &Path, what: &str) -> Result<()> {
    if let Some(m) = &s.current.members {
        anyhow::bail!(
            "{}: current.grid.members: {what} takes one current, not an ensemble of {} \
             members; `plan` and `eval` (with --objective mean, worst, pQ or cvarQ), `mission` \
             (with --truth-member), `montecarlo` (with --over-members), `bench` and \
             `grid-info` take ensembles (MODEL.md §20)",
            path.display(),
            m.len()
        );
    }
    Ok(())
}

/// Runs `work` on the scenario (an ensemble included) with its grid read to the planner's arrival bound (MODEL.md
/// §17), and once more on every frame when a path it timed ran past the frames read (the
/// graph baseline's paths are not bound): the result is the one every frame gives.
pub fn on_needed_frames<T>(
    path: &Path,
    mut work: impl FnMut(&Scenario) -> Result<T>,
) -> Result<(Scenario, T)> {
    let s = load_with(path, Frames::ToArrivalBound)?;
    let out = work(&s);
    if !s.passed_frames_read() {
        return Ok((s, out?));
    }
    eprintln!(
        "asdplan: note: {}: a path ran past the grid's frames read for the planner's bound on \
         the arrival; planning again on every frame",
        path.display()
    );
    let s = Scenario::load(path)?;
    let out = work(&s)?;
    Ok((s, out))
}

fn load_with(path: &Path, frames: Frames) -> Result<Scenario> {
    let s = Scenario::load_with(path, frames)?;
    let on_goal = s.obstacles_on_goal();
    if !on_goal.is_empty() {
        eprintln!(
            "asdplan: warning: {}: mission.goal lies inside obstacle(s) {on_goal:?} at the \
             time a straight run would arrive; a path can only end there if they have moved \
             or shrunk by then",
            path.display()
        );
    }
    Ok(s)
}
