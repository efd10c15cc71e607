//! The exact reference (MODEL.md §18): the least time `T*` at which the goal can be reached,
//! by evolving the reachable set's front with the level-set equation of Lolla et al. (Ocean
//! Dynamics, 2014), and the optimal path tracked back from the goal.
//!
//! It bounds every feasible path of the planners from below, up to its own error, which is
//! estimated by a convergence study of the same problem at three resolutions (Richardson's
//! extrapolation at the observed order, [`Convergence`]): so it certifies a gap, where the
//! graph baseline (the best path on a lattice, refined) only compares with one.
//!
//! By concern: [`problem`] (the lattice, the current at its nodes, the forbidden regions,
//! the first front), [`stencil`] (one Runge-Kutta stage on the CPU, the reference of
//! `shaders/levelset.wgsl`), [`walls`] (what the stencil reads beside an obstacle's edge),
//! [`gpu`] (that shader, run by `evaluation::gpu::levelset`), `track` (what the driver
//! keeps of the front and the path tracked back). The driver here is one loop for both
//! backends: they step the front, it watches the goal.

pub mod gpu;
pub mod problem;
pub mod stencil;
mod track;
pub mod walls;

use std::time::Instant;

use crate::evaluation::backend::Backend;
use crate::model::scenario::Scenario;
use crate::model::setting::{SettingError, require};
use crate::planning::graph::{self, Confirmed, GraphSettings};
use problem::{Lattice, Problem};
use stencil::CpuFront;
use track::Snapshots;

/// Nodes along the domain's longer side at the default resolution: 0.5 cells on the paper's
/// 100 x 100 domain, where the 50-vortex fields (vortex radius 2 cells) are resolved to
/// 0.02 % (docs/PERFORMANCE.md).
pub const DEFAULT_NODES: f64 = 200.0;

/// The first front's radius in node spacings. The level-set equation keeps `phi` flat inside
/// the first front's edge, a convex kink that trails the front by this radius and that every
/// scheme smooths upward: at 4 spacings it delayed the front by 0.03-0.08 % in a uniform
/// current, at 8 by at most 0.0006 % (the closed forms of `tests/all/levelset.rs`). The
/// current is taken uniform over the first disc, an error second order in its radius.
const START_RADIUS_NODES: f64 = 8.0;

/// The safety factor of the error estimate where the three resolutions converge
/// monotonically: Roache's grid convergence index for a three-grid study (1.25 times the
/// Richardson error estimate `|T(2h) - T(h)| / (2^p - 1)`, at the observed order `p` but
/// no higher than [`ESTIMATE_ORDER`]).
pub const SAFETY_MONOTONE: f64 = 1.25;

/// The factor where they do not (oscillating or diverging: no order can be observed): three
/// times the larger of the two differences, Roache's factor for an estimate without an
/// observed order.
pub const SAFETY_UNCERTAIN: f64 = 3.0;

/// The observed order is held to this range: below it the extrapolation's `1 / (2^p - 1)`
/// grows without bound on differences that are noise, above it no scheme here converges.
pub const ORDER_RANGE: [f64; 2] = [0.5, 4.0];

/// The highest order the estimate believes: the scheme's own where fronts meet in kinks or
/// slide along a forbidden edge (first), whatever three coarse lattices seem to show. On
/// the double gyre 1, 2 and 4 cells observed 2.85 and its estimate would have said 5.0 s,
/// while 0.25 and 0.125 cells put the value 9.8 s from `T(1)`; at order 1 it says 31 s.
pub const ESTIMATE_ORDER: f64 = 1.0;

/// The least error estimate, relative to `T*` (0.005 %): what the method gets wrong by an
/// amount that does not shrink with the spacing, so that the study cannot see it. In
/// uniform currents the three resolutions agree to 1e-7 while `T*` is off by up to
/// 1.7e-5 (across at 2 m/s: 0.22 s in 13,093; still water 2.8e-6), the first front's
/// trailing kink and the goal's crossing within a step; three times that, rounded up.
pub const ESTIMATE_FLOOR: f64 = 5e-5;

/// What the convergence study of three resolutions `h, 2h, 4h` says of `T*(h)` (MODEL.md
/// §18): the observed order, Richardson's extrapolation, and an error estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    /// `p = log2((T(4h) - T(2h)) / (T(2h) - T(h)))`, held to [`ORDER_RANGE`], where the
    /// differences have one sign and shrink; `None` otherwise.
    pub observed_order: Option<f64>,
    /// `T(h) - (T(2h) - T(h)) / (2^p - 1)`, where `p` is observed (Richardson's value at
    /// the observed order; the estimate does not trust an order above [`ESTIMATE_ORDER`]).
    pub extrapolated_s: Option<f64>,
    pub error_estimate_s: f64,
}

impl Convergence {
    /// The study of `t = [T(h), T(2h), T(4h)]`.
    pub fn of(t: [f64; 3]) -> Convergence {
        let (e21, e32) = (t[1] - t[0], t[2] - t[1]);
        let monotone = e21 != 0.0 && e32 != 0.0 && e21.signum() == e32.signum();
        let ratio = e32 / e21;
        if monotone && ratio > 1.0 {
            let p = ratio.log2().clamp(ORDER_RANGE[0], ORDER_RANGE[1]);
            let bound = e21 / (2f64.powf(p.min(ESTIMATE_ORDER)) - 1.0);
            return Convergence {
                observed_order: Some(p),
                extrapolated_s: Some(t[0] - e21 / (2f64.powf(p) - 1.0)),
                error_estimate_s: SAFETY_MONOTONE * bound.abs(),
            };
        }
        Convergence {
            observed_order: None,
            extrapolated_s: None,
            error_estimate_s: SAFETY_UNCERTAIN * e21.abs().max(e32.abs()),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct LevelSetSettings {
    /// Node spacing, cells; `None`: the longer side over [`DEFAULT_NODES`].
    pub resolution_cells: Option<f64>,
    /// The time step's CFL number (0 < cfl <= 1). 0.8: the closed forms of
    /// `tests/all/levelset.rs` hold as at 0.5, in 0.6 of the steps.
    pub cfl: f64,
    /// Give up past this time (s); `None`: ten times the domain's diagonal at the
    /// vehicle's speed, or the current's slowest headway where that is longer.
    pub max_time_s: Option<f64>,
    pub backend: Backend,
    /// Solve again at twice and four times the spacing for [`Exact::error_estimate_s`]
    /// (the convergence study of [`Convergence`]).
    pub estimate_error: bool,
    /// Time the path tracked back by the reference evaluator and refine it as the graph
    /// baseline refines its polyline ([`Exact::confirmed`]): a feasible path at a known
    /// time, which bounds the optimum from above.
    pub confirm: bool,
}

impl Default for LevelSetSettings {
    fn default() -> Self {
        LevelSetSettings {
            resolution_cells: None,
            cfl: 0.8,
            max_time_s: None,
            backend: Backend::Cpu,
            estimate_error: true,
            confirm: true,
        }
    }
}

impl LevelSetSettings {
    /// The node spacing on `scenario`, cells.
    pub fn resolution(&self, scenario: &Scenario) -> f64 {
        let d = &scenario.domain;
        self.resolution_cells
            .unwrap_or(d.width.max(d.height) / DEFAULT_NODES)
    }

    /// The time limit on `scenario`, s.
    pub fn time_limit(&self, scenario: &Scenario) -> f64 {
        let d = &scenario.domain;
        self.max_time_s
            .unwrap_or(10.0 * d.width.hypot(d.height) * d.cell_size_m / scenario.speed_mps)
    }

    pub fn validate(&self, scenario: &Scenario) -> Result<(), SettingError> {
        require(
            scenario.depth.is_none(),
            "reference",
            "graph or none on a 3-D scenario: the level set is 2-D only for now",
            "levelset",
        )?;
        let r = self.resolution(scenario);
        let d = &scenario.domain;
        require(
            r.is_finite() && r > 0.0 && r <= d.width.min(d.height) / 4.0,
            "resolution",
            "cells > 0, at most a quarter of the domain's shorter side",
            r,
        )?;
        // The current at every node and frame is held (two f64 each): beyond 1.6 GB it is a
        // typo, not a plan.
        let nodes = (d.width / r + 7.0) * (d.height / r + 7.0);
        let frames = scenario.current.grid.as_ref().map_or(1, |g| g.frames()) as f64;
        require(
            nodes * frames <= 1e8,
            "resolution",
            "at most 100 million node-frames (nodes over the domain times the current's frames)",
            r,
        )?;
        require(
            self.cfl.is_finite() && self.cfl > 0.0 && self.cfl <= 1.0,
            "cfl",
            "0 < cfl <= 1",
            self.cfl,
        )?;
        if let Some(t) = self.max_time_s {
            require(t.is_finite() && t > 0.0, "max-time", "seconds > 0", t)?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LevelSetError {
    #[error("{0}")]
    Setting(SettingError),
    /// The goal was not reached before the time limit. `stalled_at_s`: when the reachable
    /// set last grew, where that was well before the limit (it then encloses every point the
    /// vehicle can reach, and the goal is not one: a longer limit would not help).
    #[error(
        "no front reached the goal within {limit_s:.1} s (the time limit; --max-time sets it){}",
        match stalled_at_s {
            Some(t) => format!(
                ": the reachable set stopped growing at {t:.1} s, so the goal is cut off from \
                 the start (by land, obstacles or currents stronger than the vehicle), not too \
                 far for the limit"
            ),
            None => String::new(),
        }
    )]
    Unreached {
        limit_s: f64,
        stalled_at_s: Option<f64>,
    },
    /// Nothing is reachable any more: every reachable point was pushed out of the domain,
    /// onto land or into an obstacle.
    #[error(
        "the reachable set vanished at {at_s:.1} s: the current or an obstacle leaves no way on"
    )]
    FrontLost { at_s: f64 },
    #[error("backend gpu: {0}")]
    Gpu(#[from] crate::evaluation::gpu::GpuError),
}

impl LevelSetError {
    /// Whether the input was fine and the goal simply cannot be reached (exit 3, not 2).
    pub fn is_unreachable(&self) -> bool {
        matches!(
            self,
            LevelSetError::Unreached { .. } | LevelSetError::FrontLost { .. }
        )
    }
}

/// The answer at one resolution.
#[derive(Debug, Clone)]
pub struct Front {
    /// `T*`, s.
    pub time_s: f64,
    pub lattice: Lattice,
    /// The node spacing asked for, cells (the lattice's is at most this).
    pub resolution_cells: f64,
    pub steps: usize,
    pub dt_s: f64,
    /// When the first front (a small disc about S) was placed.
    pub t0_s: f64,
    /// When each node was first reached, s (NaN where it never was before the goal).
    pub arrival_s: Vec<f64>,
    /// The optimal path, `[x, y, t]` in cells and seconds, from S at 0 to D at `time_s`.
    pub path: Vec<[f64; 3]>,
    /// Which backend stepped the front, in words.
    pub backend: String,
    pub wall_s: f64,
}

/// `T*` with its error estimate.
#[derive(Debug, Clone)]
pub struct Exact {
    pub fine: Front,
    /// `T*` at twice the spacing, where solved.
    pub coarse_time_s: Option<f64>,
    /// `T*` at four times the spacing, where solved (a lattice that coarse must still hold
    /// four spacings across the domain; else the study has two resolutions).
    pub coarsest_time_s: Option<f64>,
    /// The convergence study's observed order and extrapolation, with three resolutions.
    pub convergence: Option<Convergence>,
    /// The bound on `|T* - T(h)|`: the study's ([`Convergence`]; with two resolutions
    /// only, [`SAFETY_UNCERTAIN`] times their difference), never below [`ESTIMATE_FLOOR`],
    /// plus what `T*` is proved late by (its excess over the confirmed path's time).
    pub error_estimate_s: Option<f64>,
    /// The path tracked back, timed by the evaluator and refined; `None` where not asked
    /// for, or where no polyline near it is feasible (the reason beside it).
    pub confirmed: Option<Confirmed>,
    /// Why there is no confirmed path, where one was asked for.
    pub unconfirmed: Option<String>,
    /// The work of every resolution solved: lattice nodes times Runge-Kutta stages, what
    /// the `auto` preset counts against a plan's budget (`planning::preset`).
    pub node_stages: u64,
    pub wall_s: f64,
}

impl Exact {
    /// What a gap is measured against: `T*` and its error estimate.
    pub fn optimum(&self) -> Optimum {
        Optimum {
            t_star_s: self.fine.time_s,
            error_estimate_s: self.error_estimate_s,
        }
    }
}

/// `T*` and its error estimate, s: the reference of a gap (`compare`, `montecarlo`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Optimum {
    pub t_star_s: f64,
    pub error_estimate_s: Option<f64>,
}

impl Optimum {
    /// Percent of `T*` by which `cost_s` is longer; `None` when infeasible.
    pub fn gap_pct(&self, cost_s: f64) -> Option<f64> {
        cost_s
            .is_finite()
            .then(|| 100.0 * (cost_s - self.t_star_s) / self.t_star_s)
    }

    /// Whether `cost_s` beats `T*` by more than its error estimate: a defect of the planner
    /// or of the level set, never a result.
    pub fn beaten_by(&self, cost_s: f64) -> bool {
        self.error_estimate_s
            .is_some_and(|e| cost_s.is_finite() && cost_s < self.t_star_s - e)
    }
}

/// What steps the front: the CPU stencil or the shader.
pub trait Stepper {
    /// Advances `count` steps of `dt` from `t`, handing `sink` the front after each; stops
    /// early when `sink` says so.
    fn advance(
        &mut self,
        t: f64,
        dt: f64,
        count: usize,
        sink: &mut dyn FnMut(f64, &[f64]) -> bool,
    ) -> Result<(), LevelSetError>;
    fn describe(&self) -> String;
}

struct CpuStepper<'a> {
    problem: &'a Problem,
    front: CpuFront,
}

impl Stepper for CpuStepper<'_> {
    fn advance(
        &mut self,
        t: f64,
        dt: f64,
        count: usize,
        sink: &mut dyn FnMut(f64, &[f64]) -> bool,
    ) -> Result<(), LevelSetError> {
        for s in 0..count {
            let ts = t + s as f64 * dt;
            self.front.step(self.problem, ts, dt);
            if !sink(ts + dt, &self.front.phi) {
                break;
            }
        }
        Ok(())
    }

    fn describe(&self) -> String {
        format!("cpu (f64, {} threads)", rayon::current_num_threads())
    }
}

/// `T*` on `scenario` at the settings' resolution, and at half of it for the estimate.
pub fn solve(scenario: &Scenario, settings: &LevelSetSettings) -> Result<Exact, LevelSetError> {
    settings
        .validate(scenario)
        .map_err(LevelSetError::Setting)?;
    require(
        scenario.endurance.speed_range_mps.is_none(),
        "algo",
        "ga, qpso or cmaes where speed is a gene (vehicle.speed_range_mps): the level set \
         flies at one speed (a plan's references fly at V_max)",
        "levelset",
    )
    .map_err(LevelSetError::Setting)?;
    let started = Instant::now();
    let r = settings.resolution(scenario);
    let fine = solve_at(scenario, settings, r)?;
    let (mut coarse, mut coarsest) = (None, None);
    let mut node_stages = fine.node_stages();
    if settings.estimate_error {
        let c = solve_at(scenario, settings, 2.0 * r)?;
        node_stages += c.node_stages();
        coarse = Some(c.time_s);
        let d = &scenario.domain;
        if 4.0 * r <= d.width.min(d.height) / 4.0 {
            let cc = solve_at(scenario, settings, 4.0 * r)?;
            node_stages += cc.node_stages();
            coarsest = Some(cc.time_s);
        }
    }
    let convergence = match (coarse, coarsest) {
        (Some(c), Some(cc)) => Some(Convergence::of([fine.time_s, c, cc])),
        _ => None,
    };
    let (confirmed, unconfirmed) = if settings.confirm {
        match confirm(scenario, &fine) {
            Ok(c) => (Some(c), None),
            Err(why) => (None, Some(why)),
        }
    } else {
        (None, None)
    };
    let floor = ESTIMATE_FLOOR * fine.time_s;
    let study = match (convergence, coarse) {
        (Some(c), _) => Some(c.error_estimate_s.max(floor)),
        (None, Some(c)) => Some((SAFETY_UNCERTAIN * (fine.time_s - c).abs()).max(floor)),
        _ => None,
    };
    // `T* - T = (T* - U) + (U - T)` for the confirmed path's time `U`: the first part is
    // proved, the second is the refined path's own distance from the optimum, of the
    // scale of the study's estimate.
    let late = confirmed
        .as_ref()
        .map(|c| c.refined.cost_s())
        .filter(|u| u.is_finite())
        .map_or(0.0, |u| (fine.time_s - u).max(0.0));
    Ok(Exact {
        error_estimate_s: study.map(|e| e + late),
        coarse_time_s: coarse,
        coarsest_time_s: coarsest,
        convergence,
        fine,
        confirmed,
        unconfirmed,
        node_stages,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The path tracked back from `front`, timed and refined by the graph baseline's own steps
/// ([`graph::confirm_path`]); why not, where it cannot be.
fn confirm(scenario: &Scenario, front: &Front) -> Result<Confirmed, String> {
    let points: Vec<[f64; 2]> = front.path.iter().map(|p| [p[0], p[1]]).collect();
    let c = graph::confirm_path(scenario, &GraphSettings::default(), &points)
        .map_err(|e| e.to_string())?;
    if c.refined.cost_s().is_finite() {
        Ok(c)
    } else {
        Err(format!(
            "no polyline near the path tracked back is feasible ({})",
            c.refined
                .trace
                .evaluation
                .failure
                .map_or("unevaluated", |f| f.as_str())
        ))
    }
}

/// `T*` on `scenario` on a lattice of spacing `resolution` cells.
pub fn solve_at(
    scenario: &Scenario,
    settings: &LevelSetSettings,
    resolution: f64,
) -> Result<Front, LevelSetError> {
    let started = Instant::now();
    let field = scenario.current.field();
    let p = Problem::new(scenario, field.as_ref(), resolution);
    let cell = scenario.domain.cell_size_m;
    let dt = p.time_step(settings.cfl);
    let t0 = START_RADIUS_NODES * p.lattice.h[0].max(p.lattice.h[1]) / p.speed;
    let limit = settings.time_limit(scenario);
    // A goal closer than the first front: the current at S is uniform over it, so §18's
    // closed form answers.
    let c0 = p.start_current(field.as_ref(), cell, t0);
    if let Some(t) = uniform_arrival(p.start, p.goal, p.speed, c0, t0) {
        return Ok(Front {
            time_s: t,
            lattice: p.lattice,
            resolution_cells: resolution,
            steps: 0,
            dt_s: dt,
            t0_s: t0,
            arrival_s: vec![f64::NAN; p.lattice.nodes()],
            path: vec![[p.start[0], p.start[1], 0.0], [p.goal[0], p.goal[1], t]],
            backend: "closed form".into(),
            wall_s: started.elapsed().as_secs_f64(),
        });
    }
    let phi0 = p.initial_front(field.as_ref(), cell, t0);
    let mut stepper: Box<dyn Stepper + '_> = match settings.backend {
        Backend::Cpu => Box::new(CpuStepper {
            problem: &p,
            front: CpuFront::new(phi0.clone()),
        }),
        Backend::Gpu => Box::new(gpu::GpuStepper::new(&p, &phi0, gpu::Adapters::Any)?),
        // A hardware GPU when there is one; a software adapter is slower than the CPU.
        Backend::Auto => match gpu::GpuStepper::new(&p, &phi0, gpu::Adapters::Hardware) {
            Ok(g) => Box::new(g),
            Err(_) => Box::new(CpuStepper {
                problem: &p,
                front: CpuFront::new(phi0.clone()),
            }),
        },
    };
    let mut watch = Watch::new(&p, &phi0, t0);
    let mut t = t0;
    let chunk = 32;
    while watch.outcome.is_none() {
        if t > limit {
            return Err(watch.unreached(limit));
        }
        // The grid records a time past the frames it read (MODEL.md §17).
        if let Some(g) = &scenario.current.grid {
            g.bracket(t + chunk as f64 * dt);
        }
        stepper.advance(t, dt, chunk, &mut |ts, phi| watch.see(&p, ts, dt, phi))?;
        t += chunk as f64 * dt;
    }
    let time = match watch.outcome {
        Some(Outcome::Reached(t)) => t,
        Some(Outcome::Lost(at)) => return Err(LevelSetError::FrontLost { at_s: at }),
        None => return Err(watch.unreached(limit)),
    };
    let path = track::track_back(&p, &watch.snaps, field.as_ref(), cell, time, t0, dt);
    Ok(Front {
        time_s: time,
        lattice: p.lattice,
        resolution_cells: resolution,
        steps: watch.steps,
        dt_s: dt,
        t0_s: t0,
        arrival_s: watch.arrival,
        path,
        backend: stepper.describe(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The least `t` in `(0, limit]` with `|D - S - c t| = V t`, when there is one: MODEL.md
/// §18's closed form for a uniform steady current `c` (cells/s).
pub fn uniform_arrival(s: [f64; 2], d: [f64; 2], v: f64, c: [f64; 2], limit: f64) -> Option<f64> {
    // |r - c t|^2 = v^2 t^2, r = D - S: (c.c - v^2) t^2 - 2 (r.c) t + r.r = 0.
    let r = [d[0] - s[0], d[1] - s[1]];
    let (a, b, q) = (
        c[0] * c[0] + c[1] * c[1] - v * v,
        -2.0 * (r[0] * c[0] + r[1] * c[1]),
        r[0] * r[0] + r[1] * r[1],
    );
    let roots: Vec<f64> = if a.abs() < 1e-300 {
        if b < 0.0 { vec![-q / b] } else { vec![] }
    } else {
        let disc = b * b - 4.0 * a * q;
        if disc < 0.0 {
            vec![]
        } else {
            let sq = disc.sqrt();
            vec![(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)]
        }
    };
    roots
        .into_iter()
        .filter(|&t| t >= 0.0 && t <= limit)
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
}

enum Outcome {
    Reached(f64),
    Lost(f64),
}

/// What the driver keeps of each step: the goal's crossing, the arrival field, snapshots.
struct Watch {
    /// `phi` at the goal at the last three steps, with their times.
    at_goal: Vec<(f64, f64)>,
    arrival: Vec<f64>,
    previous: Vec<f64>,
    snaps: Snapshots,
    steps: usize,
    outcome: Option<Outcome>,
    /// When a node was last reached for the first time, s.
    last_growth_s: f64,
    /// The front with its ghosts ([`walls::with_ghosts`]), where there are obstacles.
    filled: Vec<f64>,
}

impl Watch {
    fn new(p: &Problem, phi0: &[f64], t0: f64) -> Watch {
        let r0 = p.speed * t0;
        let mut snaps = Snapshots::new(p.lattice);
        snaps.offer(t0, phi0, true);
        Watch {
            at_goal: vec![(t0, p.lattice.interpolate(phi0, p.goal))],
            // Inside the first disc, its own closed form: the time to its edge's level.
            arrival: phi0
                .iter()
                .map(|&f| {
                    if f <= 0.0 {
                        t0 * (1.0 + f / r0).max(0.0)
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
            previous: phi0.to_vec(),
            snaps,
            steps: 0,
            outcome: None,
            last_growth_s: t0,
            filled: Vec::new(),
        }
    }

    /// The time limit passed without the goal: with when the reachable set stopped growing,
    /// where that was before the last tenth of the limit.
    fn unreached(&self, limit_s: f64) -> LevelSetError {
        LevelSetError::Unreached {
            limit_s,
            stalled_at_s: (self.last_growth_s < 0.9 * limit_s).then_some(self.last_growth_s),
        }
    }

    /// Takes the front at `t` (one step `dt` after the last); false once the goal is
    /// reached or the front is gone.
    fn see(&mut self, p: &Problem, t: f64, dt: f64, phi: &[f64]) -> bool {
        self.steps += 1;
        let mut any_inside = false;
        for (k, (&now, before)) in phi.iter().zip(self.previous.iter_mut()).enumerate() {
            any_inside |= now <= 0.0;
            if now <= 0.0 && self.arrival[k].is_nan() {
                let w = if *before > 0.0 {
                    *before / (*before - now)
                } else {
                    1.0
                };
                self.arrival[k] = t - dt + w * dt;
                self.last_growth_s = t;
            }
            *before = now;
        }
        // Beside an obstacle the goal and the path tracked back read the ghosts the
        // stencil reads (`walls`), not the disc's held values.
        let phi = if p.obstacles.iter().all(|o| o.is_dynamic()) {
            phi
        } else {
            walls::with_ghosts(p, phi, &mut self.filled);
            &self.filled
        };
        let g = p.lattice.interpolate(phi, p.goal);
        let reached = g <= 0.0;
        self.snaps.offer(t, phi, reached);
        if reached {
            self.outcome = Some(Outcome::Reached(self.crossing(t, g)));
            return false;
        }
        self.at_goal.push((t, g));
        if self.at_goal.len() > 2 {
            self.at_goal.remove(0);
        }
        if !any_inside {
            self.outcome = Some(Outcome::Lost(t));
            return false;
        }
        true
    }

    /// When `phi` at the goal crossed zero, from its last three values (a parabola through
    /// them, its root in the last step; linear with only two).
    fn crossing(&self, t: f64, g: f64) -> f64 {
        let (t1, g1) = self.at_goal[self.at_goal.len() - 1];
        let linear = t1 + (t - t1) * g1 / (g1 - g);
        if self.at_goal.len() < 2 {
            return linear;
        }
        let (t0, g0) = self.at_goal[0];
        // Newton form through (t0, g0), (t1, g1), (t, g); root near the linear one.
        let d01 = (g1 - g0) / (t1 - t0);
        let d12 = (g - g1) / (t - t1);
        let d012 = (d12 - d01) / (t - t0);
        let f = |x: f64| g1 + d12 * (x - t1) + d012 * (x - t1) * (x - t);
        let df = |x: f64| d12 + d012 * ((x - t1) + (x - t));
        let mut x = linear;
        for _ in 0..4 {
            let s = df(x);
            if s == 0.0 {
                break;
            }
            x -= f(x) / s;
        }
        if x >= t1 && x <= t { x } else { linear }
    }
}

impl Front {
    /// Lattice nodes times the Runge-Kutta stages stepped (three a step).
    pub fn node_stages(&self) -> u64 {
        (self.lattice.nodes() * self.steps * 3) as u64
    }

    /// The fronts at the times `levels` (s): where the arrival-time field crosses each,
    /// as segments `[a, b]` in cells (marching squares over the lattice's cells; a cell
    /// with a node never reached, in a forbidden region or beyond the last front, has none).
    pub fn contours(&self, levels: &[f64]) -> Vec<(f64, Vec<[[f64; 2]; 2]>)> {
        let l = self.lattice;
        let at = |i: usize, j: usize| {
            let t = self.arrival_s[j * l.nx + i];
            if t.is_nan() { f64::INFINITY } else { t }
        };
        levels
            .iter()
            .map(|&tau| {
                let mut segments = Vec::new();
                for j in 0..l.ny - 1 {
                    for i in 0..l.nx - 1 {
                        // Corners counter-clockwise from the lower left, and the edges
                        // between them where the level is crossed.
                        let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                        let v = c.map(|(a, b)| at(a, b) - tau);
                        if v.iter().any(|x| x.is_infinite()) {
                            continue;
                        }
                        let mut cuts = Vec::with_capacity(4);
                        for e in 0..4 {
                            let (p, q) = (e, (e + 1) % 4);
                            if (v[p] < 0.0) != (v[q] < 0.0) {
                                let w = v[p] / (v[p] - v[q]);
                                let (a, b) =
                                    (l.position(c[p].0, c[p].1), l.position(c[q].0, c[q].1));
                                cuts.push([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]);
                            }
                        }
                        // Two cuts: one segment; four (a saddle): two, pairing neighbours.
                        for pair in cuts.chunks_exact(2) {
                            segments.push([pair[0], pair[1]]);
                        }
                    }
                }
                (tau, segments)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniform_closed_form_solves_its_quadratic() {
        // Still water: distance / speed.
        let t = uniform_arrival([0.0, 0.0], [3.0, 4.0], 0.5, [0.0, 0.0], 1e9);
        assert!((t.unwrap() - 10.0).abs() < 1e-12);
        // A following current adds to the speed, an opposing one at the speed never
        // arrives, one across it leaves sqrt(V^2 - c^2) of headway.
        let t = uniform_arrival([0.0, 0.0], [10.0, 0.0], 1.0, [0.25, 0.0], 1e9);
        assert!((t.unwrap() - 8.0).abs() < 1e-12);
        assert_eq!(
            uniform_arrival([0.0, 0.0], [10.0, 0.0], 1.0, [-1.0, 0.0], 1e9),
            None
        );
        let t = uniform_arrival([0.0, 0.0], [0.0, 8.0], 1.0, [0.6, 0.0], 1e9);
        assert!((t.unwrap() - 10.0).abs() < 1e-12);
        // Past the limit: none.
        assert_eq!(
            uniform_arrival([0.0, 0.0], [3.0, 4.0], 0.5, [0.0, 0.0], 9.0),
            None
        );
    }
}
