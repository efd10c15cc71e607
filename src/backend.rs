//! Choosing the evaluator: the one place that knows both backends, so the CLI and the
//! optimizers only ever see `dyn Evaluator`.

use crate::cpu::CpuEvaluator;
use crate::evaluate::{EvalError, Evaluation, Evaluator};
use crate::gpu::{AdapterChoice, GpuError, GpuEvaluator};
use crate::scenario::Scenario;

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

/// An evaluator for `backend`, with a label for reports.
pub fn make_evaluator(
    backend: Backend,
    scenario: &Scenario,
) -> Result<Box<dyn Evaluator>, GpuError> {
    Ok(match backend {
        Backend::Cpu => Box::new(CpuEvaluator::new(scenario)),
        Backend::Gpu => Box::new(GpuEvaluator::new(scenario, AdapterChoice::Any)?),
        Backend::Auto => match GpuEvaluator::new(scenario, AdapterChoice::Hardware) {
            Ok(gpu) => Box::new(Fallback {
                gpu: Some(gpu),
                cpu: None,
                scenario: scenario.clone(),
            }),
            Err(_) => Box::new(CpuEvaluator::new(scenario)),
        },
    })
}

/// The GPU until it fails, then the CPU (`--backend auto`).
struct Fallback {
    gpu: Option<GpuEvaluator>,
    cpu: Option<CpuEvaluator>,
    scenario: Scenario,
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
        self.gpu.as_ref().map(|g| g.adapter_label())
    }

    fn control_points(&self) -> usize {
        self.scenario.path.control_points
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        if let Some(gpu) = &mut self.gpu {
            match gpu.evaluate(cps, out) {
                Ok(()) => return Ok(()),
                Err(EvalError::BufferLength { .. }) => return gpu.evaluate(cps, out),
                Err(e) => {
                    eprintln!("asdplan: warning: {e}; continuing on the CPU evaluator");
                    self.gpu = None;
                }
            }
        }
        self.cpu
            .get_or_insert_with(|| CpuEvaluator::new(&self.scenario))
            .evaluate(cps, out)
    }
}
