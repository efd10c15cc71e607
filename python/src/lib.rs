//! `asdplan._asdplan`: the planner for Python, numpy in and out. A thin layer over the
//! library (the CLI's sibling): a [`Scenario`] keeps one evaluator per backend, made at its
//! first use and reused by every later call (GPU buffers included), and every call that
//! computes releases the GIL while it runs.

use std::sync::Mutex;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use asdplan::evaluation::backend::{Backend, make_evaluator};
use asdplan::evaluation::ensemble::EnsembleObjective;
use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::planning::mission::{self as missions, MissionOptions};
use asdplan::planning::{PlanOptions, SearchOptions, Silent, plan_with};
use asdplan::{Evaluation, Evaluator};

create_exception!(
    _asdplan,
    AsdplanError,
    PyException,
    "Every error asdplan raises; the message is the command line's."
);
create_exception!(
    _asdplan,
    ScenarioError,
    AsdplanError,
    "A scenario file (or TOML text) that does not validate, naming the file and key."
);
create_exception!(
    _asdplan,
    EvaluationError,
    AsdplanError,
    "Paths or genes of the wrong shape or values, or a backend that cannot run."
);
create_exception!(
    _asdplan,
    PlanError,
    AsdplanError,
    "A plan or mission that cannot run as asked (an option out of range, a bad pair)."
);

fn backend(name: &str) -> PyResult<Backend> {
    match name {
        "auto" => Ok(Backend::Auto),
        "cpu" => Ok(Backend::Cpu),
        "gpu" => Ok(Backend::Gpu),
        other => Err(EvaluationError::new_err(format!(
            "backend: expected \"auto\", \"cpu\" or \"gpu\", got {other:?}"
        ))),
    }
}

fn scheme(name: &str, per_annulus: usize) -> PyResult<Scheme> {
    match name {
        "fs" => Ok(Scheme::Fs),
        "cc" => Ok(Scheme::Cc),
        "asd" => Ok(Scheme::Asd { per_annulus }),
        "open" => Ok(Scheme::Open),
        other => Err(EvaluationError::new_err(format!(
            "scheme: expected \"fs\", \"cc\", \"asd\" or \"open\", got {other:?}"
        ))),
    }
}

/// A validated scenario (MODEL.md §13), read from a file or from TOML text.
#[pyclass(module = "asdplan._asdplan", frozen)]
struct Scenario {
    inner: asdplan::Scenario,
    /// One evaluator per backend, made at its first use.
    evaluators: Mutex<Vec<(Backend, Box<dyn Evaluator>)>>,
}

impl Scenario {
    fn new(inner: asdplan::Scenario) -> Scenario {
        Scenario {
            inner,
            evaluators: Mutex::new(Vec::new()),
        }
    }

    /// Runs `f` on this scenario's evaluator of `backend`, made if it is the first use.
    fn with_evaluator<T>(
        &self,
        backend: Backend,
        f: impl FnOnce(&mut dyn Evaluator) -> Result<T, String>,
    ) -> Result<T, String> {
        let mut cache = self.evaluators.lock().unwrap_or_else(|e| e.into_inner());
        let k = match cache.iter().position(|(b, _)| *b == backend) {
            Some(k) => k,
            None => {
                let ev = make_evaluator(backend, &self.inner)
                    .map_err(|e| format!("backend {}: {e}", backend.name()))?;
                cache.push((backend, ev));
                cache.len() - 1
            }
        };
        f(cache[k].1.as_mut())
    }

    /// Evaluates `cps` (cells, `dims` per point, `m` points per path) with the GIL released.
    fn run(
        &self,
        py: Python<'_>,
        cps: &[f64],
        backend_name: &str,
        objective: Option<&str>,
    ) -> PyResult<Py<PyDict>> {
        let b = backend(backend_name)?;
        let objective = ensemble_objective(&self.inner, objective)?;
        let per_path = self.inner.path.control_points * self.inner.dims();
        let n = cps.len().checked_div(per_path).unwrap_or(0);
        let members = self.inner.current.members.as_ref().map_or(0, |m| m.len());
        let (out, each) = py
            .detach(|| {
                self.with_evaluator(b, |ev| {
                    if let Some(o) = objective {
                        ev.set_ensemble_objective(o);
                    }
                    let mut out = vec![Evaluation::UNEVALUATED; n];
                    ev.evaluate(cps, &mut out).map_err(|e| e.to_string())?;
                    let each: Vec<Vec<Option<Evaluation>>> = (0..n)
                        .map(|i| (0..members).map(|k| ev.member_evaluation(i, k)).collect())
                        .collect();
                    Ok((out, each))
                })
            })
            .map_err(EvaluationError::new_err)?;
        let nan = f64::NAN;
        let cost: Vec<f64> = out
            .iter()
            .map(|e| if e.feasible() { e.cost_s } else { nan })
            .collect();
        let feasible: Vec<bool> = out.iter().map(|e| e.feasible()).collect();
        let time: Vec<f64> = out.iter().map(|e| e.travel_time_s.unwrap_or(nan)).collect();
        let reason: Vec<Option<&str>> = out.iter().map(|e| e.failure.map(|f| f.as_str())).collect();
        let d = PyDict::new(py);
        d.set_item("cost_s", cost.into_pyarray(py))?;
        d.set_item("feasible", feasible.into_pyarray(py))?;
        d.set_item("travel_time_s", time.into_pyarray(py))?;
        d.set_item("reason", reason)?;
        if members > 0 {
            // Each member's arrival (NaN where undefined), and the first failing member.
            let times: Vec<f64> = (each.iter().flatten())
                .map(|e| e.and_then(|e| e.travel_time_s).unwrap_or(nan))
                .collect();
            let times = Array2::from_shape_vec((n, members), times)
                .map_err(|e| AsdplanError::new_err(e.to_string()))?;
            d.set_item("members_s", times.into_pyarray(py))?;
            let member: Vec<Option<usize>> = (each.iter())
                .map(|m| m.iter().position(|e| e.is_some_and(|e| !e.feasible())))
                .collect();
            d.set_item("member", member)?;
        }
        Ok(d.unbind())
    }
}

/// `x` as a float64 array: itself when it is one (no copy), else numpy's conversion of it
/// (a list, another dtype), or an error naming `what`.
fn float_array<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = x.extract::<Bound<'py, PyArrayDyn<f64>>>() {
        return Ok(a);
    }
    py.import("numpy")?
        .call_method1("asarray", (x, "float64"))
        .and_then(|a| {
            a.extract::<Bound<'py, PyArrayDyn<f64>>>()
                .map_err(PyErr::from)
        })
        .map_err(|e| EvaluationError::new_err(format!("{what}: expected an array of numbers: {e}")))
}

/// The array's values in C order, read in place when it is C-contiguous (a copy only for
/// a strided view), and its shape.
fn values<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> (std::borrow::Cow<'a, [f64]>, Vec<usize>) {
    let shape = a.shape().to_vec();
    // `as_slice` also takes a Fortran-ordered array, whose memory order is not C's.
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => (std::borrow::Cow::Borrowed(s), shape),
        _ => (
            std::borrow::Cow::Owned(a.as_array().iter().copied().collect()),
            shape,
        ),
    }
}

/// An ensemble's objective named `name` for `scenario` (default `mean` on an ensemble); an
/// error for one given without an ensemble or not of §20's.
fn ensemble_objective(
    scenario: &asdplan::Scenario,
    name: Option<&str>,
) -> PyResult<Option<EnsembleObjective>> {
    let ensemble = scenario.current.members.is_some();
    match name {
        None => Ok(ensemble.then_some(EnsembleObjective::Mean)),
        Some(n) if !ensemble => Err(EvaluationError::new_err(format!(
            "objective {n:?}: the scenario is not an ensemble (current.grid.members, MODEL.md §20)"
        ))),
        Some(n) => EnsembleObjective::parse(n).map(Some).ok_or_else(|| {
            EvaluationError::new_err(format!(
                "objective: expected \"mean\", \"worst\", \"pQ\" or \"cvarQ\" with Q an integer \
                 in 1..99, got {n:?}"
            ))
        }),
    }
}

#[pymethods]
impl Scenario {
    /// Reads and validates a scenario file; a grid file it names is read relative to it.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Scenario> {
        py.detach(|| asdplan::Scenario::load(&path))
            .map(Scenario::new)
            .map_err(|e| ScenarioError::new_err(e.to_string()))
    }

    /// Validates a scenario given as TOML text; `path` names it in errors and is where a
    /// grid file it names is looked for (relative to its folder).
    #[staticmethod]
    #[pyo3(signature = (text, path = "scenario.toml"))]
    fn from_toml(text: &str, path: &str) -> PyResult<Scenario> {
        asdplan::Scenario::from_toml(text, std::path::Path::new(path))
            .map(Scenario::new)
            .map_err(|e| ScenarioError::new_err(e.to_string()))
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// 2, or 3 for a 3-D scenario (MODEL.md §19): coordinates per control point.
    #[getter]
    fn dims(&self) -> usize {
        self.inner.dims()
    }

    /// `m`, the free control points of every path.
    #[getter]
    fn control_points(&self) -> usize {
        self.inner.path.control_points
    }

    #[getter]
    fn knots(&self) -> usize {
        self.inner.path.knots
    }

    #[getter]
    fn degree(&self) -> usize {
        self.inner.path.degree
    }

    #[getter]
    fn speed_mps(&self) -> f64 {
        self.inner.speed_mps
    }

    /// S and D, cells.
    #[getter]
    fn start(&self) -> (f64, f64) {
        (self.inner.start[0], self.inner.start[1])
    }

    #[getter]
    fn goal(&self) -> (f64, f64) {
        (self.inner.goal[0], self.inner.goal[1])
    }

    /// `(width, height)` in cells.
    #[getter]
    fn domain(&self) -> (f64, f64) {
        (self.inner.domain.width, self.inner.domain.height)
    }

    #[getter]
    fn cell_size_m(&self) -> f64 {
        self.inner.domain.cell_size_m
    }

    /// The sea floor (m) of a 3-D scenario; `None` in 2-D.
    #[getter]
    fn depth_m(&self) -> Option<f64> {
        self.inner.depth.map(|d| d.depth_m)
    }

    #[getter]
    fn obstacles(&self) -> usize {
        self.inner.obstacles.len()
    }

    #[getter]
    fn vortices(&self) -> usize {
        self.inner.current.vortices.len()
    }

    /// Whether the current is gridded (MODEL.md §15).
    #[getter]
    fn gridded(&self) -> bool {
        self.inner.current.grid.is_some()
    }

    /// `l`, the straight distance from S to D, metres (horizontal).
    #[getter]
    fn straight_distance_m(&self) -> f64 {
        self.inner.straight_distance_m()
    }

    /// Evaluates paths: `control_points` of shape `(P, m, dims)` in cells (S and D implied),
    /// read in place when C-contiguous float64 (anything else numpy converts is copied).
    /// Returns `cost_s` (NaN where infeasible), `feasible`, `travel_time_s` (NaN where
    /// undefined) and `reason` (str or None per path). On an ensemble (MODEL.md §20) the
    /// cost is `objective`'s (`mean`, the default, `worst`, `pQ` or `cvarQ`) over the
    /// members, with `members_s` of shape `(P, M)` (each member's arrival, NaN where
    /// undefined) and `member` (the first member a path fails in, None where feasible).
    #[pyo3(signature = (control_points, backend = "auto", objective = None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        control_points: &Bound<'py, PyAny>,
        backend: &str,
        objective: Option<&str>,
    ) -> PyResult<Py<PyDict>> {
        let (m, dims) = (self.inner.path.control_points, self.inner.dims());
        let array = float_array(py, control_points, "control_points")?;
        let control_points = array.readonly();
        let (cps, shape) = values(&control_points);
        if shape.len() != 3 || shape[1] != m || shape[2] != dims {
            return Err(EvaluationError::new_err(format!(
                "control_points: expected an array of shape (P, {m}, {dims}) (paths, control \
                 points, coordinates in cells{}), got shape {shape:?}",
                if dims == 3 { "; z in metres" } else { "" }
            )));
        }
        self.run(py, &cps, backend, objective)
    }

    /// Evaluates genes of `scheme` (MODEL.md §7: `[s_1, theta_1, ...]`, with a depth gene
    /// per point in 3-D), shape `(P, genes)`, through the scheme's map to control points;
    /// returns what [`Scenario::evaluate`] does.
    #[pyo3(signature = (genes, scheme = "asd", per_annulus = 1, backend = "auto", objective = None))]
    fn evaluate_genes<'py>(
        &self,
        py: Python<'py>,
        genes: &Bound<'py, PyAny>,
        scheme: &str,
        per_annulus: usize,
        backend: &str,
        objective: Option<&str>,
    ) -> PyResult<Py<PyDict>> {
        let enc = Encoding::new(&self.inner, self::scheme(scheme, per_annulus)?)
            .map_err(|e| EvaluationError::new_err(e.to_string()))?;
        let array = float_array(py, genes, "genes")?;
        let genes = array.readonly();
        let (g, shape) = values(&genes);
        if shape.len() != 2 || shape[1] != enc.genes() {
            return Err(EvaluationError::new_err(format!(
                "genes: expected an array of shape (P, {}) for {scheme}, got shape {shape:?}",
                enc.genes()
            )));
        }
        if let Some(x) = g.iter().find(|x| !x.is_finite()) {
            return Err(EvaluationError::new_err(format!(
                "genes: expected finite numbers, got {x}"
            )));
        }
        let mut pts = vec![0.0; shape[0] * self.inner.path.control_points * self.inner.dims()];
        enc.to_points(&g, &mut pts);
        self.run(py, &pts, backend, objective)
    }

    /// The genes' bounds of `scheme` (MODEL.md §7), shape `(genes, 2)`: `lo, hi` per gene,
    /// what a vectorised optimizer (scipy's `differential_evolution`, pymoo) searches in. A
    /// gene whose two bounds are equal is fixed (CC's radii).
    #[pyo3(signature = (scheme = "asd", per_annulus = 1))]
    fn gene_bounds<'py>(
        &self,
        py: Python<'py>,
        scheme: &str,
        per_annulus: usize,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let enc = Encoding::new(&self.inner, self::scheme(scheme, per_annulus)?)
            .map_err(|e| EvaluationError::new_err(e.to_string()))?;
        let flat: Vec<f64> = enc
            .lo
            .iter()
            .zip(&enc.hi)
            .flat_map(|(&l, &h)| [l, h])
            .collect();
        Array2::from_shape_vec((enc.genes(), 2), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| AsdplanError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {}-D, m={}, knots={})",
            self.inner.name,
            self.inner.dims(),
            self.inner.path.control_points,
            self.inner.path.knots
        )
    }
}

/// A plan's result; `to_dict()` is `result.json`.
#[pyclass(module = "asdplan._asdplan", frozen)]
struct PlanResult {
    inner: asdplan::PlanResult,
}

#[pymethods]
impl PlanResult {
    /// The best path's travel time, s; `None` when no feasible path was found.
    #[getter]
    fn best_cost_s(&self) -> Option<f64> {
        self.inner.best_cost_s
    }

    #[getter]
    fn feasible(&self) -> bool {
        self.inner.feasible
    }

    /// Why the best candidate fails, or `None`.
    #[getter]
    fn reason(&self) -> Option<&'static str> {
        self.inner.reason.map(|f| f.as_str())
    }

    /// The best path's control points, `(m, dims)` in cells (z in metres).
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let rows = &self.inner.control_points_cells;
        let cols = rows.first().map_or(0, Vec::len);
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        Array2::from_shape_vec((rows.len(), cols), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| AsdplanError::new_err(e.to_string()))
    }

    /// The best path's points, `(n, 3)`: `x_m, y_m, t_s` (t NaN where the path is untimed).
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let p = &self.inner.path;
        let flat: Vec<f64> = p
            .iter()
            .flat_map(|q| [q.x_m, q.y_m, q.t_s.unwrap_or(f64::NAN)])
            .collect();
        Array2::from_shape_vec((p.len(), 3), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| AsdplanError::new_err(e.to_string()))
    }

    /// A 3-D path's depths, m, one per point of `path`; `None` in 2-D.
    #[getter]
    fn depths_m(&self) -> Option<Vec<f64>> {
        self.inner.path.iter().map(|q| q.z_m).collect()
    }

    /// The gap to the reference (MODEL.md §18 or the graph baseline), as `result.json`'s
    /// `gap`; `None` without one.
    #[getter]
    fn gap<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .gap
            .as_ref()
            .map(|g| json(py, &asdplan::output::json_text(g)))
            .transpose()
    }

    #[getter]
    fn evaluations(&self) -> u64 {
        self.inner.evaluations
    }

    /// The planner's wall time, s.
    #[getter]
    fn wall_s(&self) -> f64 {
        self.inner.wall_s
    }

    /// `result.json`, as `json.loads` reads it.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &asdplan::output::json_text(&self.inner))
    }

    fn __repr__(&self) -> String {
        match self.inner.best_cost_s {
            Some(c) => format!("PlanResult(best_cost_s={c}, feasible=True)"),
            None => format!("PlanResult(feasible=False, reason={:?})", self.reason()),
        }
    }
}

fn json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The library's plan options for the keyword arguments (the CLI's defaults otherwise).
#[allow(clippy::too_many_arguments)]
fn options(
    seed: u64,
    backend_name: &str,
    budget: Option<u64>,
    algo: Option<&str>,
    scheme_name: Option<&str>,
    per_annulus: usize,
    population: Option<usize>,
    iterations: Option<usize>,
    baseline: bool,
    clearance_m: Option<f64>,
) -> PyResult<PlanOptions> {
    let defaults = PlanOptions::default();
    let algorithm = match algo {
        None => None,
        Some(name) => Some(
            asdplan::planning::opt::Algorithm::by_name(name).ok_or_else(|| {
                PlanError::new_err(format!(
                    "algo: expected one of {:?}, got {name:?}",
                    asdplan::planning::opt::Algorithm::builtin_names()
                ))
            })?,
        ),
    };
    Ok(PlanOptions {
        algorithm,
        scheme: scheme_name.map(|n| scheme(n, per_annulus)).transpose()?,
        per_annulus,
        population,
        iterations,
        seed,
        search: SearchOptions {
            budget,
            ..defaults.search.clone()
        },
        baseline: if baseline { defaults.baseline } else { None },
        backend: backend(backend_name)?,
        clearance_m,
        ..defaults
    })
}

/// Plans a path on `scenario` (the CLI's `plan` with the same defaults: `plan(s, seed=1)`
/// is `asdplan plan FILE --seed 1`), on the scenario's evaluator of `backend`, the GIL
/// released while it runs. On an ensemble (MODEL.md §20) `objective` (`mean`, the default,
/// `worst`, `pQ` or `cvarQ`) is what it minimises over the members, as `plan --objective`.
#[pyfunction]
#[pyo3(signature = (scenario, seed = 0, backend = "auto", *, budget = None, algo = None,
    scheme = None, per_annulus = 1, population = None, iterations = None, baseline = true,
    clearance_m = None, objective = None))]
#[allow(clippy::too_many_arguments)]
fn plan(
    py: Python<'_>,
    scenario: &Scenario,
    seed: u64,
    backend: &str,
    budget: Option<u64>,
    algo: Option<&str>,
    scheme: Option<&str>,
    per_annulus: usize,
    population: Option<usize>,
    iterations: Option<usize>,
    baseline: bool,
    clearance_m: Option<f64>,
    objective: Option<&str>,
) -> PyResult<PlanResult> {
    let b = self::backend(backend)?;
    let ensemble = ensemble_objective(&scenario.inner, objective)
        .map_err(|e| PlanError::new_err(e.to_string()))?;
    let mut opts = options(
        seed,
        backend,
        budget,
        algo,
        scheme,
        per_annulus,
        population,
        iterations,
        baseline,
        clearance_m,
    )?;
    opts.ensemble = ensemble;
    let inner = py
        .detach(|| {
            scenario.with_evaluator(b, |ev| {
                plan_with(&scenario.inner, &opts, ev, &mut Silent).map_err(|e| e.to_string())
            })
        })
        .map_err(PlanError::new_err)?;
    Ok(PlanResult { inner })
}

/// A mission's result; `to_dict()` is `mission.json`.
#[pyclass(module = "asdplan._asdplan", frozen)]
struct MissionResult {
    inner: missions::MissionResult,
}

fn track<'py>(py: Python<'py>, t: &[[f64; 3]]) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let flat: Vec<f64> = t.iter().flatten().copied().collect();
    Array2::from_shape_vec((t.len(), 3), flat)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| AsdplanError::new_err(e.to_string()))
}

#[pymethods]
impl MissionResult {
    /// Whether the vehicle reached D in the truth.
    #[getter]
    fn succeeded(&self) -> bool {
        self.inner.flown.succeeded
    }

    /// Why the flight ended short of D, or `None`.
    #[getter]
    fn failure(&self) -> Option<&'static str> {
        self.inner.flown.failure.map(|f| f.as_str())
    }

    /// The truth arrival time at D, s; `None` when the mission failed.
    #[getter]
    fn executed_time_s(&self) -> Option<f64> {
        self.inner.flown.executed_time_s
    }

    /// The executed track, `(n, 3)`: `x_cells, y_cells, t_s` with the truth times.
    #[getter]
    fn track<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        track(py, &self.inner.flown.track)
    }

    /// A 3-D track's depths, m; `None` in 2-D.
    #[getter]
    fn track_depths_m(&self) -> Option<Vec<f64>> {
        self.inner.flown.track_depths_m.clone()
    }

    /// The first plan flown alone, for comparison: its truth arrival time, s.
    #[getter]
    fn once_executed_time_s(&self) -> Option<f64> {
        self.inner.once.executed_time_s
    }

    /// Every plan the mission made, as `mission.json`'s `plans`.
    #[getter]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &asdplan::output::json_text(&self.inner.plans))
    }

    /// `mission.json`, as `json.loads` reads it.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &asdplan::output::json_text(&self.inner))
    }

    fn __repr__(&self) -> String {
        match self.inner.flown.executed_time_s {
            Some(t) => format!("MissionResult(succeeded=True, executed_time_s={t})"),
            None => format!(
                "MissionResult(succeeded=False, failure={:?})",
                self.failure()
            ),
        }
    }
}

/// Flies a mission (MODEL.md §16): plans on `forecast`, flies in `truth`, re-plans every
/// `replan_every_s` (None: the first plan alone), the GIL released while it runs.
#[pyfunction]
#[pyo3(signature = (forecast, truth, replan_every_s = None, seed = 0, backend = "auto", *,
    budget = None, baseline = true))]
#[allow(clippy::too_many_arguments)]
fn mission(
    py: Python<'_>,
    forecast: &Scenario,
    truth: &Scenario,
    replan_every_s: Option<f64>,
    seed: u64,
    backend: &str,
    budget: Option<u64>,
    baseline: bool,
) -> PyResult<MissionResult> {
    let plan = options(
        seed, backend, budget, None, None, 1, None, None, baseline, None,
    )?;
    let opts = MissionOptions {
        plan,
        replan_every_s,
        also_cold: false,
    };
    let r = py
        .detach(|| missions::run(&forecast.inner, &truth.inner, &opts))
        .map_err(|e| PlanError::new_err(e.to_string()))?;
    Ok(MissionResult { inner: r })
}

#[pymodule]
fn _asdplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_class::<PlanResult>()?;
    m.add_class::<MissionResult>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(mission, m)?)?;
    let py = m.py();
    m.add("AsdplanError", py.get_type::<AsdplanError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("EvaluationError", py.get_type::<EvaluationError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    Ok(())
}
