//! What every evaluation of a scenario's paths shares: the [`Context`] (the scenario in
//! evaluation units, the current field behind an `Arc`) and the per-thread [`Scratch`]
//! buffers. The CPU evaluator, the GPU's packing, the graph baseline and missions all work
//! from a context, so they see the very same field.

use std::sync::{Arc, Mutex};

use crate::model::endurance::Endurance;
use crate::model::field::CurrentField;
use crate::model::scenario::{Depth, Domain, MovingDisc, Scenario};
use crate::model::spline::SplineTable;

/// Everything a stage needs from the scenario, in evaluation units. Cloning shares the
/// field, so a GPU run's CPU fallback evaluates the very same one.
#[derive(Clone)]
pub struct Context {
    pub table: SplineTable,
    pub field: Arc<dyn CurrentField>,
    pub domain: Domain,
    pub speed_mps: f64,
    pub start: [f64; 2],
    pub goal: [f64; 2],
    pub m: usize,
    pub discs: Vec<MovingDisc>,
    /// A 3-D scenario's depths (MODEL.md §19): control points are then `[x, y, z]`.
    pub depth: Option<Depth>,
    /// A 3-D scenario's z-level grid; `field` then holds the analytic part alone.
    pub levels: Option<Arc<crate::model::field::levels::Levels>>,
    /// The power model, battery and deadline (MODEL.md §21).
    pub endurance: Endurance,
    /// Where speed is a gene (`vehicle.speed_range_mps`, MODEL.md §21): the speed spline's
    /// table at each segment's midpoint parameter. Control points then end in `v` (m/s).
    pub speeds: Option<SplineTable>,
}

impl Context {
    /// The context of a scenario, with the field of its [`crate::model::field::CurrentSource`].
    pub fn new(s: &Scenario) -> Context {
        // In 3-D the grid is looked up per depth ([`Context::levels`]): the field is the
        // vortices and the background, which the decay scales.
        if s.depth.is_some() && s.current.levels.is_some() {
            let analytic = crate::model::field::CurrentSource {
                grid: None,
                levels: None,
                ..s.current.clone()
            };
            return Context::with_field(s, analytic.field());
        }
        Context::with_field(s, s.current.field())
    }

    /// A context with another current field (a test's, or one tabulated elsewhere).
    pub fn with_field(s: &Scenario, field: Arc<dyn CurrentField>) -> Context {
        let c = s.domain.cell_size_m;
        Context {
            table: SplineTable::for_path(&s.path),
            field,
            domain: s.domain,
            speed_mps: s.speed_mps,
            start: s.start,
            goal: s.goal,
            m: s.path.control_points,
            discs: s.obstacles.iter().map(|o| o.in_cells(c)).collect(),
            depth: s.depth,
            levels: s.current.levels.clone(),
            endurance: s.endurance,
            speeds: s.endurance.speed_range_mps.map(|_| {
                SplineTable::new(
                    s.path.control_points + 2,
                    s.path.effective_degree(),
                    crate::model::spline::midpoint_parameters(s.path.knots),
                )
            }),
        }
    }

    /// Coordinates per control point: `[x, y]`, with `z` in a 3-D scenario, with `v` last
    /// where speed is a gene ([`crate::model::scenario::Scenario::dims`]).
    pub fn dims(&self) -> usize {
        2 + usize::from(self.depth.is_some()) + usize::from(self.speeds.is_some())
    }
}

/// Per-thread working memory, sized once for the scenario.
pub struct Scratch {
    pub(crate) px: Vec<f64>,
    pub(crate) py: Vec<f64>,
    pub(crate) pz: Vec<f64>,
    /// The speed genes' polygon `[v_1, v_1, .., v_m, v_m]` and each segment's speed, m/s,
    /// where speed is a gene (empty otherwise).
    pub(crate) pv: Vec<f64>,
    pub vs: Vec<f64>,
    /// Path points `K_0..K_{N+1}` (and their depths, metres, in 3-D; empty in 2-D).
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub zs: Vec<f64>,
    pub(crate) mx: Vec<f64>,
    pub(crate) my: Vec<f64>,
    pub(crate) mz: Vec<f64>,
    pub(crate) cu: Vec<f64>,
    pub(crate) cv: Vec<f64>,
    /// Each segment's time `t_i`, s.
    pub(crate) dt: Vec<f64>,
    /// Arrival time at each path point, s.
    pub tau: Vec<f64>,
}

impl Scratch {
    pub fn new(ctx: &Context) -> Scratch {
        let p = ctx.table.samples();
        let z = |n| vec![0.0; n];
        // Depth buffers only where there is depth.
        let d = |n| {
            if ctx.depth.is_some() {
                z(n)
            } else {
                Vec::new()
            }
        };
        let v = |n| {
            if ctx.speeds.is_some() {
                z(n)
            } else {
                Vec::new()
            }
        };
        Scratch {
            px: z(ctx.m + 2),
            py: z(ctx.m + 2),
            pz: d(ctx.m + 2),
            pv: v(ctx.m + 2),
            vs: v(p - 1),
            xs: z(p),
            ys: z(p),
            zs: d(p),
            mx: z(p - 1),
            my: z(p - 1),
            mz: d(p - 1),
            cu: z(p - 1),
            cv: z(p - 1),
            dt: z(p - 1),
            tau: z(p),
        }
    }
}

/// One [`Scratch`] per worker thread, made once: whatever runs paths in parallel (the
/// evaluator, the graph baseline's refinement) takes the one of the thread it is on.
pub struct ScratchPool(Vec<Mutex<Scratch>>);

impl ScratchPool {
    /// A pool for every thread of the current rayon pool.
    pub fn new(ctx: &Context) -> ScratchPool {
        let threads = rayon::current_num_threads().max(1);
        ScratchPool(
            (0..threads)
                .map(|_| Mutex::new(Scratch::new(ctx)))
                .collect(),
        )
    }

    /// The calling thread's scratch. Each worker owns the one at its index, so the lock is
    /// never contended.
    pub fn get(&self) -> std::sync::MutexGuard<'_, Scratch> {
        let idx = rayon::current_thread_index().unwrap_or(0) % self.0.len();
        self.0[idx].lock().unwrap_or_else(|e| e.into_inner())
    }
}
