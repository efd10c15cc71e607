//! The GPU evaluator: `shaders/evaluate.wgsl` through wgpu, in f32 (MODEL.md §12).
//!
//! One context per run: the device, the pipeline and the scenario's buffers are made once;
//! the population, result and download buffers are made for the largest population seen
//! and reused every generation. Each [`Evaluator::evaluate`] writes the control points,
//! dispatches one workgroup per path (split into several dispatches when the population
//! exceeds what one storage binding may hold), copies the results to a mappable buffer,
//! waits with a timeout, and reads them back. wgpu is used only inside this module, the
//! crate's one GPU layer: [`kit`] and [`adapter`] serve the evaluator and the level set's
//! stepper ([`levelset`]) alike.
//!
//! By concern: [`adapter`] (finding an adapter, opening a device, its health), [`pack`]
//! (the scenario and each generation in the shader's layout, results back), [`layout`]
//! (the Rust twins of the WGSL structs), `pipeline` (the shader and its bindings),
//! `buffers` (each buffer's role), `dispatch` (one generation on the device), `trace` (one
//! path's stages, for the parity tests) and [`evaluate_wgsl`] (the shader's f32 port on the
//! CPU, step for step). The shader's stages mirror the f64 reference's in
//! `crate::evaluation::cpu`, name for name.

pub mod adapter;
pub mod budget;
mod buffers;
mod dispatch;
pub mod evaluate_wgsl;
pub mod kit;
pub mod layout;
pub mod levelset;
pub mod pack;
mod pipeline;
mod trace;

use std::time::Duration;

use rayon::prelude::*;

use crate::evaluation::context::Context;
use crate::evaluation::{EvalError, Evaluation, Evaluator, check_buffer, check_rebind};
use crate::model::endurance::Endurance;
use crate::model::field::CurrentSource;
use crate::model::scenario::Scenario;
pub use adapter::{AdapterChoice, AdapterSummary, list_adapters};
use buffers::{PATH_ALIGN, PopulationBuffers, ScenarioBuffers};
use dispatch::DispatchChunk;
use layout::WORKGROUP_SIZE;
use pipeline::Pipelines;
pub use trace::GpuTrace;

/// A WGSL stage: its file, entry point and workgroup size.
pub struct ShaderInfo {
    pub name: &'static str,
    pub source: &'static str,
    pub entry_point: &'static str,
    pub workgroup_size: [u32; 3],
}

/// Every shader entry point of the crate, validated by a test with naga (no GPU needed):
/// the evaluator's workgroup per path and invocation per path, and the level set's
/// Runge-Kutta stage.
pub const SHADERS: &[ShaderInfo] = &[
    ShaderInfo {
        name: "evaluate.wgsl",
        source: include_str!("../../../shaders/evaluate.wgsl"),
        entry_point: "evaluate",
        workgroup_size: [WORKGROUP_SIZE, 1, 1],
    },
    ShaderInfo {
        name: "evaluate.wgsl",
        source: include_str!("../../../shaders/evaluate.wgsl"),
        entry_point: "evaluate_walk",
        workgroup_size: [layout::WALK_WORKGROUP_SIZE, 1, 1],
    },
    ShaderInfo {
        name: "levelset.wgsl",
        source: levelset::SOURCE,
        entry_point: "stage",
        workgroup_size: [levelset::WORKGROUP, levelset::WORKGROUP, 1],
    },
];

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found (not even a software one such as lavapipe)")]
    NoAdapter,
    #[error("no hardware GPU adapter found")]
    NoHardwareAdapter,
    #[error("the adapter `{adapter}` refused a device: {message}")]
    RequestDevice { adapter: String, message: String },
    #[error("the adapter `{0}` cannot run compute shaders")]
    NoCompute(String),
    #[error("GPU error: {0}")]
    Device(String),
    #[error("the GPU device was lost: {0}")]
    Lost(String),
    #[error("the GPU did not finish within {0:?}")]
    Timeout(Duration),
    #[error("the current's {what} need {bytes} bytes in one binding; the adapter allows {limit}")]
    GridTooLarge {
        what: &'static str,
        bytes: u64,
        limit: u64,
    },
    #[error(
        "a population of {paths} paths needs {bytes} bytes in one buffer; the adapter allows {limit}"
    )]
    TooLarge {
        paths: usize,
        bytes: u64,
        limit: u64,
    },
}

impl From<GpuError> for EvalError {
    fn from(e: GpuError) -> Self {
        EvalError::Backend {
            backend: "gpu",
            message: e.to_string(),
        }
    }
}

/// The segment windows of the packed scenario: `walk` of `evaluate_walk` first in the
/// `windows` buffer, then `tile` of `evaluate`.
#[derive(Debug, Clone, Copy)]
struct WindowCounts {
    walk: usize,
    tile: usize,
}

impl WindowCounts {
    fn of(p: &pack::Packed) -> WindowCounts {
        WindowCounts {
            walk: p.walk_windows.len(),
            tile: p.tile_windows.len(),
        }
    }
}

/// The f32 GPU evaluator.
pub struct GpuEvaluator {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipelines: Pipelines,
    params: layout::Params,
    /// How many segment windows each entry point's generation runs (`budget`).
    windows: WindowCounts,
    scene: ScenarioBuffers,
    /// Made at the first generation, grown (never shrunk) for a larger one.
    pop: Option<PopulationBuffers>,
    /// Bind groups for the last population size seen.
    chunks: Vec<DispatchChunk>,
    chunks_for: usize,
    max_paths_per_dispatch: usize,
    max_buffer_size: u64,
    max_workgroups: u32,
    start: [f64; 2],
    /// MODEL.md §21's limits and the speed they are measured at, applied on the host to
    /// what the shader gives ([`crate::evaluation::within_limits`]).
    endurance: Endurance,
    speed_mps: f64,
    m: usize,
    /// Coordinates per control point: 2, or 3 in a 3-D scenario.
    dims: usize,
    /// An ensemble's members evaluated in each dispatch (MODEL.md §20), 1 for a plain
    /// scenario: results come back `members` per path.
    members: usize,
    adapter: wgpu::AdapterInfo,
    /// Submit-to-done seconds of the last `run`.
    device_s: f64,
    health: adapter::Health,
    /// Time-varying grids through `evaluate`'s tiled walk instead of `evaluate_walk`: only
    /// to measure the two against each other (`asdplan bench --tile-walk`).
    tile_walk: bool,
}

impl GpuEvaluator {
    /// Runs every generation through `evaluate` (a workgroup per path; a time-varying
    /// grid walked tile by tile by invocation 0), to measure it against `evaluate_walk`
    /// (`asdplan bench --tile-walk`; results agree to f32 rounding).
    pub fn set_tile_walk(&mut self, on: bool) {
        self.tile_walk = on;
    }

    /// Whether a generation runs `evaluate_walk` (an invocation per path) rather than
    /// `evaluate` (a workgroup per path): always for a time-varying grid, whose segments
    /// are timed in order, where speed is a gene (only the walk sums the energy's
    /// `t_i V_i^3`), and for every field on a software adapter. lavapipe runs a
    /// workgroup's 256 invocations as 32 groups of 8 SIMD lanes and switches between them at
    /// each of the tile scan's 18 barriers a tile; per path, 8 paths fill the lanes and none
    /// waits (2.3x on the paper's 50-vortex field, docs/PERFORMANCE.md). A hardware GPU keeps
    /// the workgroup per path for steady fields, which fills it at small populations.
    pub fn per_path(&self) -> bool {
        self.params.speeds != 0
            || !self.tile_walk
                && (self.params.grid_mode == layout::GRID_UNSTEADY
                    || !adapter::is_hardware(self.adapter.device_type))
    }

    /// Opens an adapter and uploads the scenario.
    pub fn new(scenario: &Scenario, choice: AdapterChoice) -> Result<GpuEvaluator, GpuError> {
        GpuEvaluator::with_context(&scenario.current, &Context::new(scenario), choice)
    }

    /// Opens an adapter and uploads the current `source` and the evaluation context `ctx`
    /// (the one a CPU fallback then evaluates).
    pub fn with_context(
        source: &CurrentSource,
        ctx: &Context,
        choice: AdapterChoice,
    ) -> Result<GpuEvaluator, GpuError> {
        GpuEvaluator::from_packed(adapter::open(choice)?, pack::pack(source, ctx), ctx)
    }

    /// One evaluator for every member of an ensemble (MODEL.md §20, `members` as
    /// [`crate::evaluation::ensemble::member_scenarios`] gives them): the members' frames in
    /// one binding ([`pack::pack_ensemble`]), each generation one dispatch over paths x
    /// members ([`GpuEvaluator::evaluate_members`]). `GridTooLarge` where the frames exceed
    /// what one binding may hold; `None` for an ensemble without grids.
    pub fn for_members(
        members: &[Scenario],
        choice: AdapterChoice,
    ) -> Result<Option<GpuEvaluator>, GpuError> {
        let Some(first) = members.first() else {
            return Ok(None);
        };
        let ctx = Context::new(first);
        let Some(packed) = ensemble_packing(members, &ctx) else {
            return Ok(None);
        };
        GpuEvaluator::from_packed(adapter::open(choice)?, packed, &ctx).map(Some)
    }

    /// The evaluator of a packed scenario on an opened device.
    fn from_packed(
        opened: adapter::Opened,
        packed: pack::Packed,
        ctx: &Context,
    ) -> Result<GpuEvaluator, GpuError> {
        let device = opened.device;
        let limits = opened.limits;
        let grid_bytes = (packed.grid.len() * 4) as u64;
        if grid_bytes > limits.max_storage_buffer_binding_size {
            return Err(GpuError::GridTooLarge {
                what: if packed.params.members > 1 {
                    "members' frames"
                } else {
                    "grid frames"
                },
                bytes: grid_bytes,
                limit: limits.max_storage_buffer_binding_size,
            });
        }
        let scene = ScenarioBuffers::new(&device, &packed);
        let pipelines = Pipelines::new(&device);
        let members = packed.params.members.max(1) as usize;
        // A dispatch's control points and its results each fit one binding.
        let bytes_per_path = ((ctx.m.max(1) * 4 * ctx.dims()) as u64)
            .max((members * std::mem::size_of::<layout::PathResult>()) as u64);
        let by_binding = (limits.max_storage_buffer_binding_size / bytes_per_path) as usize;
        let max_paths_per_dispatch = (by_binding / PATH_ALIGN).max(1) * PATH_ALIGN;
        let ev = GpuEvaluator {
            device,
            queue: opened.queue,
            pipelines,
            params: packed.params,
            windows: WindowCounts::of(&packed),
            scene,
            pop: None,
            chunks: Vec::new(),
            chunks_for: 0,
            max_paths_per_dispatch,
            max_buffer_size: limits.max_buffer_size,
            max_workgroups: limits.max_compute_workgroups_per_dimension,
            start: ctx.start,
            endurance: ctx.endurance,
            speed_mps: ctx.speed_mps,
            m: ctx.m,
            dims: ctx.dims(),
            members,
            adapter: opened.info,
            device_s: 0.0,
            health: opened.health,
            tile_walk: false,
        };
        ev.health.check()?;
        Ok(ev)
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.adapter
    }

    /// `"NVIDIA H100 (Vulkan)"`.
    pub fn adapter_label(&self) -> String {
        format!("{} ({:?})", self.adapter.name, self.adapter.backend)
    }

    /// Caps the paths per dispatch (rounded up to a multiple of 64), so that tests can make a
    /// small population take several dispatches.
    pub fn with_max_paths_per_dispatch(mut self, paths: usize) -> GpuEvaluator {
        let p = paths.div_ceil(PATH_ALIGN).max(1) * PATH_ALIGN;
        self.max_paths_per_dispatch = self.max_paths_per_dispatch.min(p);
        self.chunks.clear();
        self.chunks_for = 0;
        self
    }

    /// Caps the workgroups per grid dimension, so that tests can exercise the 2-D grid a
    /// population above 65,535 paths takes, with a small population.
    pub fn with_max_workgroups_per_dimension(mut self, n: u32) -> GpuEvaluator {
        self.max_workgroups = self.max_workgroups.min(n.max(1));
        self
    }

    /// Bytes of one path's control points on the device (at least 4, so that no binding of
    /// an `m = 0` scenario is empty).
    fn path_bytes(&self) -> usize {
        self.m.max(1) * 4 * self.dims
    }

    /// Dispatches needed for `paths` paths.
    pub fn dispatches_for(&self, paths: usize) -> usize {
        paths.div_ceil(self.max_paths_per_dispatch)
    }
}

impl Evaluator for GpuEvaluator {
    fn describe(&self) -> String {
        format!("gpu {}", self.adapter_label())
    }

    fn backend(&self) -> &'static str {
        "gpu"
    }

    fn adapter(&self) -> Option<String> {
        Some(self.adapter_label())
    }

    fn hardware_gpu(&self) -> bool {
        adapter::is_hardware(self.adapter.device_type)
    }

    fn control_points(&self) -> usize {
        self.m
    }

    fn set_scenario(&mut self, scenario: &Scenario) -> Result<(), EvalError> {
        if self.members > 1 {
            return Err(self.not_one_member());
        }
        let ctx = Context::new(scenario);
        self.rebind(scenario, &ctx, pack::pack(&scenario.current, &ctx))
    }

    fn last_device_s(&self) -> Option<f64> {
        Some(self.device_s)
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        if self.members > 1 {
            return Err(self.not_one_member());
        }
        self.evaluate_members(cps, out)
    }
}

impl GpuEvaluator {
    /// The members each dispatch evaluates (1 for a plain scenario).
    pub fn members(&self) -> usize {
        self.members
    }

    /// Every path of `cps` in every member, one dispatch over paths x members: `out` holds
    /// `members` evaluations per path, path by path (a plain scenario's one each).
    pub fn evaluate_members(
        &mut self,
        cps: &[f64],
        out: &mut [Evaluation],
    ) -> Result<(), EvalError> {
        let k = self.members;
        if !out.len().is_multiple_of(k) {
            return Err(EvalError::Backend {
                backend: "gpu",
                message: format!("{} evaluations for {k} members per path", out.len()),
            });
        }
        check_buffer(cps, out.len() / k, self.m, self.dims)?;
        if out.is_empty() {
            return Ok(());
        }
        self.upload(cps)?;
        let (limits, v) = (self.endurance, self.speed_mps);
        self.run(out.len() / k, None, |results| {
            out.par_iter_mut()
                .zip(results.par_iter())
                .with_min_len(4096)
                .for_each(|(e, r)| {
                    *e = pack::finish(r, &limits, v);
                });
        })?;
        Ok(())
    }

    /// Rebinds an ensemble's evaluator to the same ensemble's members moved on (a
    /// mission's re-plan): as [`Evaluator::set_scenario`] for one.
    pub fn set_members(&mut self, members: &[Scenario]) -> Result<(), EvalError> {
        let ctx = members.first().map(Context::new);
        let packed = (ctx.as_ref().and_then(|c| ensemble_packing(members, c)))
            .filter(|p| p.params.members as usize == self.members);
        let (Some(ctx), Some(packed)) = (ctx, packed) else {
            return Err(GpuError::Device(format!(
                "cannot rebind an evaluator of {} members to {} members",
                self.members,
                members.len()
            ))
            .into());
        };
        self.rebind(&members[0], &ctx, packed)
    }

    fn not_one_member(&self) -> EvalError {
        GpuError::Device(format!(
            "an evaluator of {} members gives every member's evaluation (evaluate_members)",
            self.members
        ))
        .into()
    }

    /// The scenario buffers overwritten with `packed` (made anew where its sizes differ).
    fn rebind(
        &mut self,
        scenario: &Scenario,
        ctx: &Context,
        packed: pack::Packed,
    ) -> Result<(), EvalError> {
        check_rebind(self.m, scenario)?;
        if ctx.dims() != self.dims {
            return Err(GpuError::Device(format!(
                "cannot rebind a {}-D evaluator to a {}-D scenario",
                self.dims,
                ctx.dims()
            ))
            .into());
        }
        self.health.check()?;
        if !self.scene.overwrite(&self.queue, &packed) {
            self.scene = ScenarioBuffers::new(&self.device, &packed);
            // The bind groups name the old buffers.
            self.chunks.clear();
            self.chunks_for = 0;
        }
        self.params = packed.params;
        self.windows = WindowCounts::of(&packed);
        self.start = scenario.start;
        self.endurance = ctx.endurance;
        self.speed_mps = ctx.speed_mps;
        Ok(())
    }
}

/// The members' packing for one dispatch, `ctx` the first member's context; `None` for
/// members without grids.
fn ensemble_packing(members: &[Scenario], ctx: &Context) -> Option<pack::Packed> {
    let sources: Vec<&CurrentSource> = members.iter().map(|s| &s.current).collect();
    pack::pack_ensemble(&sources, ctx)
}

/// Whether GPU tests must fail rather than skip when no adapter exists.
pub fn gpu_required() -> bool {
    std::env::var("ASDPLAN_REQUIRE_GPU").is_ok_and(|v| v == "1")
}
