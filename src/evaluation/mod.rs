//! The [`Evaluator`] abstraction: a whole population of candidate paths costed in one call.
//!
//! Optimizers hand over the Cartesian control points of every path of a generation as one
//! flat buffer and get one [`Evaluation`] per path back; whether the CPU or a GPU did the work
//! is invisible to them. Batching is the point: a GPU is only worth its launch cost when it
//! sees thousands of paths at once, and K independent runs can share one call.

pub mod backend;
pub mod context;
pub mod cpu;
pub mod ensemble;
pub mod gpu;
pub mod wire;

use serde::{Deserialize, Serialize};

/// Why a path has no finite cost (MODEL.md §6, §19, §21). Where several apply, the first in
/// this order is reported (MODEL.md §14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Some segment's midpoint lies in a grid cell with a land corner (MODEL.md §15).
    Land,
    /// Some segment's current leaves no headway (`V^2 < c_perp^2` or ground speed <= 1e-9).
    CurrentTooStrong,
    /// A 3-D segment climbs or dives more steeply than `vehicle.max_pitch_deg` (MODEL.md §19).
    TooSteep,
    /// A path point lies outside the closed domain rectangle (box, in 3-D).
    OutOfDomain,
    /// A path point lies in an obstacle's disc at that point's arrival time.
    Collision,
    /// The path arrives after `mission.deadline_s` (MODEL.md §21).
    Late,
    /// The path spends more than `vehicle.battery_wh` (MODEL.md §21).
    Battery,
}

impl Failure {
    pub fn as_str(self) -> &'static str {
        match self {
            Failure::Land => "land",
            Failure::CurrentTooStrong => "current_too_strong",
            Failure::TooSteep => "too_steep",
            Failure::OutOfDomain => "out_of_domain",
            Failure::Collision => "collision",
            Failure::Late => "late",
            Failure::Battery => "battery",
        }
    }
}

/// The cost of one path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// `F` of Eq. 11: the travel time when feasible, `+inf` otherwise.
    pub cost_s: f64,
    /// The travel time along the path where it is defined (also for a path that collides or
    /// leaves the domain), `None` when a segment is infeasible.
    pub travel_time_s: Option<f64>,
    pub failure: Option<Failure>,
    /// The energy spent over the travel time, Wh (MODEL.md §21), where the scenario has a
    /// power model and the path a travel time.
    pub energy_wh: Option<f64>,
}

impl Evaluation {
    pub const UNEVALUATED: Evaluation = Evaluation {
        cost_s: f64::INFINITY,
        travel_time_s: None,
        failure: None,
        energy_wh: None,
    };

    pub fn feasible(&self) -> bool {
        self.failure.is_none()
    }
}

/// MODEL.md §21's limits on a path that is otherwise feasible (its `energy_wh` already
/// set), in this order: an arrival after the deadline (`late`), more energy than the
/// battery holds (`battery`). Both backends apply it to what their stages give, so the
/// limits are tested once, in f64.
pub fn within_limits(e: Evaluation, limits: &crate::model::endurance::Endurance) -> Evaluation {
    let (None, Some(t)) = (e.failure, e.travel_time_s) else {
        return e;
    };
    let failure = if limits.deadline_s.is_some_and(|d| t > d) {
        Failure::Late
    } else if let (Some(b), Some(wh)) = (limits.battery_wh, e.energy_wh)
        && wh > b
    {
        Failure::Battery
    } else {
        return e;
    };
    Evaluation {
        cost_s: f64::INFINITY,
        failure: Some(failure),
        ..e
    }
}

impl Default for Evaluation {
    fn default() -> Self {
        Evaluation::UNEVALUATED
    }
}

#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error(
        "control-point buffer holds {got} numbers; {paths} paths of {m} control points of \
         {dims} coordinates need {}",
        paths * m * dims
    )]
    BufferLength {
        got: usize,
        paths: usize,
        m: usize,
        dims: usize,
    },
    #[error(
        "the evaluator works on paths of {evaluator} control points, the new scenario has {scenario}"
    )]
    ControlPoints { evaluator: usize, scenario: usize },
    #[error("the {backend} evaluator failed: {message}")]
    Backend {
        backend: &'static str,
        message: String,
    },
}

/// Costs populations of candidate paths of one scenario. `Send`, so that an evaluator made
/// once can be kept by a host that moves it between threads (the Python package).
pub trait Evaluator: Send {
    /// A short label for reports, e.g. `cpu (2 threads)`.
    fn describe(&self) -> String;

    /// `"cpu"` or `"gpu"`.
    fn backend(&self) -> &'static str;

    /// The GPU adapter's name and API, `None` on the CPU.
    fn adapter(&self) -> Option<String> {
        None
    }

    /// Whether a hardware GPU does the work (not the CPU, not a software adapter such as
    /// lavapipe): what a budget sized for a GPU's speed should ask.
    fn hardware_gpu(&self) -> bool {
        false
    }

    /// Control points per path, `m`.
    fn control_points(&self) -> usize;

    /// For a device backend, the seconds of the last [`Evaluator::evaluate`] call spent
    /// waiting on the device (transfers and dispatches, submit to done); the rest of the
    /// call was the host's (converting control points, reading results). `None` on the CPU.
    /// Throughput comparisons need it: at large populations the host's share can decide.
    fn last_device_s(&self) -> Option<f64> {
        None
    }

    /// How many members of an ensemble (MODEL.md §20) every path is evaluated in: 1 for an
    /// evaluator of one current.
    fn members(&self) -> usize {
        1
    }

    /// An ensemble's evaluation of path `path` of the last population in member `member`;
    /// `None` for an evaluator of one current.
    fn member_evaluation(&self, _path: usize, _member: usize) -> Option<Evaluation> {
        None
    }

    /// Makes an ensemble's evaluator cost paths by `objective`; `false` (and nothing done)
    /// for an evaluator of one current.
    fn set_ensemble_objective(&mut self, _objective: ensemble::EnsembleObjective) -> bool {
        false
    }

    /// Takes `scenario` (same control points `m`) in place of the one it was made for,
    /// keeping what is costly to make (threads, the GPU device, its pipeline and population
    /// buffers): a mission re-plans many times on scenarios that differ only in start,
    /// obstacles and start time.
    fn set_scenario(
        &mut self,
        scenario: &crate::model::scenario::Scenario,
    ) -> Result<(), EvalError>;

    /// What went wrong but was recovered from since the last call (a GPU that failed and
    /// was replaced by the CPU), for the caller to pass on: the library prints nothing.
    fn take_warnings(&mut self) -> Vec<String> {
        Vec::new()
    }

    /// Costs `out.len()` paths. `control_points` holds, path after path, the `m` free control
    /// points `[x_1, y_1, ..., x_m, y_m]` in cells (S and D are implied); in a 3-D scenario
    /// `[x_1, y_1, z_1, ...]` with `z` in metres (MODEL.md §19).
    fn evaluate(&mut self, control_points: &[f64], out: &mut [Evaluation])
    -> Result<(), EvalError>;
}

/// Checks that `scenario` keeps the `m` an evaluator was made for.
pub fn check_rebind(
    m: usize,
    scenario: &crate::model::scenario::Scenario,
) -> Result<(), EvalError> {
    let got = scenario.path.control_points;
    if got == m {
        Ok(())
    } else {
        Err(EvalError::ControlPoints {
            evaluator: m,
            scenario: got,
        })
    }
}

/// Checks the buffer shape every evaluator expects: `paths` paths of `m` control points of
/// `dims` coordinates (2, or 3 for a 3-D scenario).
pub fn check_buffer(
    control_points: &[f64],
    paths: usize,
    m: usize,
    dims: usize,
) -> Result<(), EvalError> {
    if control_points.len() == paths * m * dims {
        Ok(())
    } else {
        Err(EvalError::BufferLength {
            got: control_points.len(),
            paths,
            m,
            dims,
        })
    }
}
