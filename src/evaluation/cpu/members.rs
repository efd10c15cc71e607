//! Every path in every member of an ensemble (MODEL.md §20) on the CPU: rayon over the
//! population's paths, each task's paths timed in every member in turn, so that a path's
//! control points are read once for all the members and the tasks stay even. Each
//! evaluation is [`evaluate_path`]'s on that member's context, the very bits of the member's
//! own [`super::CpuEvaluator`].

use rayon::prelude::*;

use super::{PATHS_PER_TASK, evaluate_path};
use crate::evaluation::context::{Context, ScratchPool};
use crate::evaluation::{EvalError, Evaluation, check_buffer, check_rebind};
use crate::model::scenario::Scenario;

/// The members' contexts and one scratch pool for all of them (a member changes the
/// current, not the path's samples).
pub struct CpuMembers {
    members: Vec<Context>,
    scratch: Option<ScratchPool>,
}

impl CpuMembers {
    /// `members` in the members' order, at least one.
    pub fn new(members: Vec<Context>) -> CpuMembers {
        CpuMembers {
            members,
            scratch: None,
        }
    }

    pub fn members(&self) -> usize {
        self.members.len()
    }

    pub fn control_points(&self) -> usize {
        self.members.first().map_or(0, |c| c.m)
    }

    /// Every path of `cps` in every member: `out` holds the members' evaluations path by
    /// path, a path's members side by side (the GPU's layout).
    pub fn evaluate_members(
        &mut self,
        cps: &[f64],
        out: &mut [Evaluation],
    ) -> Result<(), EvalError> {
        let Some(first) = self.members.first() else {
            return Ok(());
        };
        let (k, dims) = (self.members.len(), first.dims());
        let m2 = dims * first.m;
        if !out.len().is_multiple_of(k) {
            return Err(EvalError::Backend {
                backend: "cpu",
                message: format!("{} evaluations for {k} members per path", out.len()),
            });
        }
        check_buffer(cps, out.len() / k, first.m, dims)?;
        let scratch = self.scratch.get_or_insert_with(|| ScratchPool::new(first));
        let members = &self.members;
        out.par_chunks_mut(PATHS_PER_TASK * k)
            .zip(cps.par_chunks(PATHS_PER_TASK * m2))
            .for_each(|(out, cps)| {
                let mut s = scratch.get();
                for (each, path) in out.chunks_exact_mut(k).zip(cps.chunks_exact(m2)) {
                    for (e, ctx) in each.iter_mut().zip(members) {
                        *e = evaluate_path(ctx, path, &mut s);
                    }
                }
            });
        Ok(())
    }

    /// The same ensemble's members moved on (a mission's re-plan), as many as before.
    pub fn set_members(&mut self, members: &[Scenario]) -> Result<(), EvalError> {
        if members.len() != self.members.len() {
            return Err(EvalError::Backend {
                backend: "cpu",
                message: format!(
                    "cannot rebind an evaluator of {} members to {}",
                    self.members.len(),
                    members.len()
                ),
            });
        }
        for s in members {
            check_rebind(self.control_points(), s)?;
        }
        self.members = members.iter().map(Context::new).collect();
        // Sized by the context (knots, obstacles): made again at the next evaluation.
        self.scratch = None;
        Ok(())
    }
}
