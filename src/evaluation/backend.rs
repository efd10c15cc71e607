//! Choosing the evaluator: the one place that knows both backends, so the CLI and the
//! optimizers only ever see `dyn Evaluator`.

use crate::evaluation::context::Context;
use crate::evaluation::cpu::CpuEvaluator;
use crate::evaluation::gpu::{AdapterChoice, GpuError, GpuEvaluator};
use crate::evaluation::{EvalError, Evaluation, Evaluator, check_rebind};
use crate::model::scenario::Scenario;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// A hardware GPU when there is one, else the CPU; never a software adapter. A GPU that
    /// fails mid-run is dropped with a warning and the CPU takes over.
    Auto,
    /// The multi-threaded f64 reference evaluator.
    Cpu,
    /// Any GPU adapter, a software one (lavapipe) included; an error when there is none.
    Gpu,
}

impl Backend {
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
        }
    }
}

/// An evaluator for `backend`, with a label for reports; for an ensemble (MODEL.md §20),
/// one per member costing by the mean arrival
/// ([`Evaluator::set_ensemble_objective`] sets another objective).
pub fn make_evaluator(
    backend: Backend,
    scenario: &Scenario,
) -> Result<Box<dyn Evaluator>, GpuError> {
    use crate::evaluation::ensemble::{EnsembleObjective, ensemble_evaluator};
    if let Some(e) = ensemble_evaluator(backend, scenario, EnsembleObjective::Mean)? {
        return Ok(Box::new(e));
    }
    Ok(match backend {
        Backend::Cpu => Box::new(CpuEvaluator::new(scenario)),
        Backend::Gpu => Box::new(GpuEvaluator::new(scenario, AdapterChoice::Any)?),
        Backend::Auto => {
            // One context for both: the GPU packs it, and the CPU fallback evaluates it.
            let ctx = Context::new(scenario);
            match GpuEvaluator::with_context(&scenario.current, &ctx, AdapterChoice::Hardware) {
                Ok(gpu) => Box::new(Fallback::new(Box::new(gpu), ctx)),
                Err(_) => Box::new(CpuEvaluator::from_context(ctx)),
            }
        }
    })
}

/// The GPU until it fails, then the CPU (`--backend auto`): a lost device or a failed
/// allocation mid-run costs a warning, not the run. The failed generation is evaluated
/// again on the CPU, so the caller sees no gap.
pub struct Fallback {
    gpu: Option<Box<dyn Evaluator>>,
    /// The context the GPU was packed from; the CPU evaluator is made of it on failure.
    ctx: Context,
    cpu: Option<CpuEvaluator>,
    /// The GPU's failure, once, for [`Evaluator::take_warnings`].
    warnings: Vec<String>,
}

impl Fallback {
    pub fn new(gpu: Box<dyn Evaluator>, ctx: Context) -> Fallback {
        Fallback {
            gpu: Some(gpu),
            ctx,
            cpu: None,
            warnings: Vec::new(),
        }
    }
}

impl Evaluator for Fallback {
    fn describe(&self) -> String {
        match &self.gpu {
            Some(g) => g.describe(),
            None => self.cpu.as_ref().map_or("cpu".into(), |c| c.describe()),
        }
    }

    fn backend(&self) -> &'static str {
        if self.gpu.is_some() { "gpu" } else { "cpu" }
    }

    fn adapter(&self) -> Option<String> {
        self.gpu.as_ref().and_then(|g| g.adapter())
    }

    fn hardware_gpu(&self) -> bool {
        self.gpu.as_ref().is_some_and(|g| g.hardware_gpu())
    }

    fn control_points(&self) -> usize {
        self.ctx.m
    }

    fn last_device_s(&self) -> Option<f64> {
        self.gpu.as_ref().and_then(|g| g.last_device_s())
    }

    fn set_scenario(&mut self, scenario: &Scenario) -> Result<(), EvalError> {
        check_rebind(self.ctx.m, scenario)?;
        self.ctx = Context::new(scenario);
        // A CPU that took over evaluates the very context the GPU is packed from.
        if self.cpu.is_some() {
            self.cpu = Some(CpuEvaluator::from_context(self.ctx.clone()));
        }
        if let Some(gpu) = &mut self.gpu
            && let Err(e) = gpu.set_scenario(scenario)
        {
            self.warnings
                .push(format!("{e}; continuing on the CPU evaluator"));
            self.gpu = None;
        }
        Ok(())
    }

    fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        if let Some(gpu) = &mut self.gpu {
            match gpu.evaluate(cps, out) {
                Ok(()) => return Ok(()),
                // A caller's mistake, not the device's: report it as is.
                Err(e @ EvalError::BufferLength { .. }) => return Err(e),
                Err(e) => {
                    self.warnings
                        .push(format!("{e}; continuing on the CPU evaluator"));
                    self.gpu = None;
                }
            }
        }
        self.cpu
            .get_or_insert_with(|| CpuEvaluator::from_context(self.ctx.clone()))
            .evaluate(cps, out)
    }
}
