//! Every path in every member of an ensemble (MODEL.md §20): one evaluator per member, each
//! the plain §3-§6 evaluator on that member's current, and the members' arrival times
//! combined into the objective's cost. A path is feasible only if it is in every member;
//! otherwise its reason is the first failing member's.
//!
//! On the GPU every member runs in one dispatch, an invocation per path and member, the
//! members' frames side by side in one binding (`gpu::pack::pack_ensemble`). On the CPU
//! rayon runs over the paths, each path timed in every member (`cpu::members`): `P x M`
//! path evaluations either way, each the bits of that member's own evaluator.

use serde::{Deserialize, Serialize};

use crate::evaluation::backend::{Backend, make_evaluator};
use crate::evaluation::context::Context;
use crate::evaluation::cpu::members::CpuMembers;
use crate::evaluation::cpu::{PathTrace, trace};
use crate::evaluation::gpu::{AdapterChoice, GpuError, GpuEvaluator};
use crate::evaluation::{EvalError, Evaluation, Evaluator};
use crate::model::scenario::Scenario;

/// What an ensemble plan minimises over the members' arrival times `T_1..T_M` (MODEL.md §20).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnsembleObjective {
    /// The mean of `T_k`.
    Mean,
    /// `pQ`: the `ceil(Q M / 100)`-th smallest, `Q` in 1..=99.
    Quantile(u32),
    /// `max T_k`.
    Worst,
    /// `cvarQ`: the mean of the `ceil((100 - Q) M / 100)` largest, `Q` in 1..=99.
    Cvar(u32),
}

impl EnsembleObjective {
    /// `mean`, `worst`, `pQ` or `cvarQ` (`Q` an integer in 1..=99).
    pub fn parse(s: &str) -> Option<EnsembleObjective> {
        let q = |rest: &str| rest.parse::<u32>().ok().filter(|q| (1..=99).contains(q));
        match s {
            "mean" => Some(EnsembleObjective::Mean),
            "worst" => Some(EnsembleObjective::Worst),
            _ => {
                if let Some(r) = s.strip_prefix("cvar") {
                    q(r).map(EnsembleObjective::Cvar)
                } else {
                    s.strip_prefix('p')
                        .and_then(q)
                        .map(EnsembleObjective::Quantile)
                }
            }
        }
    }

    pub fn name(self) -> String {
        match self {
            EnsembleObjective::Mean => "mean".into(),
            EnsembleObjective::Worst => "worst".into(),
            EnsembleObjective::Quantile(q) => format!("p{q}"),
            EnsembleObjective::Cvar(q) => format!("cvar{q}"),
        }
    }

    /// The objective of the arrival times `times` (sorted in place).
    pub fn of(self, times: &mut [f64]) -> f64 {
        let m = times.len();
        times.sort_by(f64::total_cmp);
        // ceil(a / 100), at least 1 and at most M.
        let count = |a: u32| (a as usize * m).div_ceil(100).clamp(1, m);
        match self {
            EnsembleObjective::Mean => times.iter().sum::<f64>() / m as f64,
            EnsembleObjective::Worst => times[m - 1],
            EnsembleObjective::Quantile(q) => times[count(q) - 1],
            EnsembleObjective::Cvar(q) => {
                let n = count(100 - q);
                times[m - n..].iter().sum::<f64>() / n as f64
            }
        }
    }
}

/// The scenarios of an ensemble's members: `scenario` with each member's grid as its
/// current (and no members), in order; `None` for a scenario without members. A member
/// costs a path by §3-§6 and §15-§19 unchanged (MODEL.md §20): `mission.deadline_s` is not
/// a member's limit but what [`EnsembleRecord::by_deadline`] counts the members against.
pub fn member_scenarios(scenario: &Scenario) -> Option<Vec<Scenario>> {
    let m = scenario.current.members.as_ref()?.len();
    let each = (0..m).map(|k| {
        let mut s = alone(scenario, k)?;
        s.endurance.deadline_s = None;
        Some(s)
    });
    each.collect()
}

/// Member `k` of `scenario` as a scenario of its own (its deadline kept): what
/// `mission --truth-member k` flies in. `None` without a member `k`.
pub fn member(scenario: &Scenario, k: usize) -> Option<Scenario> {
    alone(scenario, k)
}

/// `scenario` with member `k`'s current (a 3-D one's every level) and no members.
fn alone(scenario: &Scenario, k: usize) -> Option<Scenario> {
    let c = &scenario.current;
    let mut s = scenario.clone();
    s.current.grid = Some(c.members.as_ref()?.get(k)?.clone());
    if let Some(l) = &c.member_levels {
        s.current.levels = Some(l.get(k)?.clone());
    }
    s.current.members = None;
    s.current.member_levels = None;
    Some(s)
}

/// `scenario`'s ensemble without member `k`, its current the mean of the rest: what
/// `--hold-out` plans on. `None` without a member `k` or with no other.
pub fn without_member(scenario: &Scenario, k: usize) -> Option<Scenario> {
    use crate::model::field::ensemble::{mean, mean_levels};
    use std::sync::Arc;
    let all = scenario.current.members.as_ref()?;
    if k >= all.len() || all.len() < 2 {
        return None;
    }
    let rest = others(all, k);
    let mut s = scenario.clone();
    s.current.grid = Some(Arc::new(mean(&rest)));
    if let Some(l) = &scenario.current.member_levels {
        let rest = others(l, k);
        let m = mean_levels(&rest);
        s.current.grid = Some(m.grids[0].clone());
        s.current.levels = Some(Arc::new(m));
        s.current.member_levels = Some(Arc::new(rest));
    }
    s.current.members = Some(Arc::new(rest));
    Some(s)
}

/// Every member of `all` but the `k`-th.
fn others<T>(all: &[std::sync::Arc<T>], k: usize) -> Vec<std::sync::Arc<T>> {
    let keep = all.iter().enumerate().filter(|&(j, _)| j != k);
    keep.map(|(_, x)| x.clone()).collect()
}

/// `scenario` without its members: its current is their mean (MODEL.md §20), what the
/// references of an ensemble plan and its figure see.
pub fn mean_scenario(scenario: &Scenario) -> Scenario {
    let mut s = scenario.clone();
    s.current.members = None;
    s.current.member_levels = None;
    s
}

/// An ensemble's evaluator of `backend`, costing by `objective`; `None` for a scenario
/// without members. On a GPU every member runs in one dispatch (paths x members) where one
/// binding holds their frames; elsewhere, and on the CPU, each member has its evaluator.
/// `--backend auto` keeps the CPU for a GPU that fails mid-run, as [`Backend::Auto`] does.
pub fn ensemble_evaluator(
    backend: Backend,
    scenario: &Scenario,
    objective: EnsembleObjective,
) -> Result<Option<EnsembleEvaluator>, GpuError> {
    let Some(each) = member_scenarios(scenario) else {
        return Ok(None);
    };
    let choice = match backend {
        Backend::Cpu => None,
        Backend::Gpu => Some(AdapterChoice::Any),
        Backend::Auto => Some(AdapterChoice::Hardware),
    };
    let mut warnings = Vec::new();
    if let Some(choice) = choice {
        match GpuEvaluator::for_members(&each, choice) {
            Ok(Some(gpu)) => {
                let fallback =
                    (backend == Backend::Auto).then(|| each.iter().map(Context::new).collect());
                return Ok(Some(EnsembleEvaluator::joint(gpu, objective, fallback)));
            }
            Ok(None) => {}
            Err(e @ GpuError::GridTooLarge { .. }) => {
                warnings.push(format!("{e}: each member has its own dispatch"));
            }
            // No hardware GPU: `auto` is the CPU's.
            Err(_) if backend == Backend::Auto => {}
            Err(e) => return Err(e),
        }
    }
    // A GPU still serves each member alone where their frames together are too large.
    let mut e = if backend == Backend::Gpu || !warnings.is_empty() {
        let members = (each.iter())
            .map(|s| make_evaluator(backend, s))
            .collect::<Result<Vec<_>, _>>()?;
        EnsembleEvaluator::new(members, objective)
    } else {
        let cpu = CpuMembers::new(each.iter().map(Context::new).collect());
        EnsembleEvaluator::with(Members::Cpu(cpu), each.len(), objective)
    };
    e.warnings = warnings;
    Ok(Some(e))
}

/// `result.json`'s `ensemble` (MODEL.md §20): a path's arrival in every member and their
/// statistics. The statistics are `None` unless the path has a time in every member.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleRecord {
    pub members: usize,
    /// What the plan minimised: `mean`, `worst`, `pQ` or `cvarQ`.
    pub objective: String,
    /// Each member's arrival time, s, from the start (`None` where a segment is infeasible).
    pub arrival_s: Vec<Option<f64>>,
    /// The index of the first member the path fails in, `None` where it is feasible in all.
    pub member: Option<usize>,
    pub mean_s: Option<f64>,
    /// The §20 quantiles: the `ceil(Q M / 100)`-th smallest arrival.
    pub p10_s: Option<f64>,
    pub p50_s: Option<f64>,
    pub p90_s: Option<f64>,
    pub worst_s: Option<f64>,
    /// The share of members arriving by `mission.deadline_s`, where it is given.
    pub by_deadline: Option<f64>,
    /// The objective of the plan's reference route (the graph baseline's or the level
    /// set's, on the members' mean current: what seeded the search), timed in the members:
    /// what planning on the mean alone would have given. `None` without a feasible one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_current_route_s: Option<f64>,
}

impl EnsembleRecord {
    /// The objective's value over the members, where the path has a time in every one.
    pub fn objective_s(&self) -> Option<f64> {
        let mut times: Vec<f64> = self.arrival_s.iter().copied().collect::<Option<_>>()?;
        EnsembleObjective::parse(&self.objective).map(|o| o.of(&mut times))
    }

    /// The record of one path's evaluations `each` (in the members' order).
    pub fn of(
        objective: EnsembleObjective,
        each: &[Evaluation],
        deadline_s: Option<f64>,
    ) -> EnsembleRecord {
        let arrival_s: Vec<Option<f64>> = each.iter().map(|e| e.travel_time_s).collect();
        let all: Option<Vec<f64>> = arrival_s.iter().copied().collect();
        let stat = |o: EnsembleObjective| all.clone().map(|mut t| o.of(&mut t));
        let m = each.len().max(1) as f64;
        EnsembleRecord {
            members: each.len(),
            objective: objective.name(),
            member: each.iter().position(|e| !e.feasible()),
            mean_s: stat(EnsembleObjective::Mean),
            p10_s: stat(EnsembleObjective::Quantile(10)),
            p50_s: stat(EnsembleObjective::Quantile(50)),
            p90_s: stat(EnsembleObjective::Quantile(90)),
            worst_s: stat(EnsembleObjective::Worst),
            by_deadline: deadline_s.map(|d| {
                let by = arrival_s.iter().filter(|t| t.is_some_and(|t| t <= d));
                by.count() as f64 / m
            }),
            arrival_s,
            mean_current_route_s: None,
        }
    }
}

/// Path `points` traced in every member of `scenario` on the f64 CPU reference: the trace
/// whose times are the members' mean arrival at each point (where every member has one),
/// and each member's evaluation. `None` for a scenario without members.
pub fn trace_members(scenario: &Scenario, points: &[f64]) -> Option<(PathTrace, Vec<Evaluation>)> {
    let traces: Vec<PathTrace> = member_scenarios(scenario)?
        .iter()
        .map(|s| trace(&Context::new(s), points))
        .collect();
    let each = traces.iter().map(|t| t.evaluation).collect();
    let mut mean = traces[0].clone();
    let times: Option<Vec<&Vec<f64>>> = traces.iter().map(|t| t.times_s.as_ref()).collect();
    mean.times_s = times.map(|ts| {
        let n = ts.len() as f64;
        (0..ts[0].len())
            .map(|i| ts.iter().map(|t| t[i]).sum::<f64>() / n)
            .collect()
    });
    Some((mean, each))
}

/// How an [`EnsembleEvaluator`] reaches its members.
enum Members {
    /// One evaluator per member, each over the whole population in turn: a GPU whose
    /// binding cannot hold every member's frames, or a caller's own evaluators.
    Each(Vec<Box<dyn Evaluator>>),
    /// The CPU: rayon over paths, each path in every member ([`CpuMembers`]).
    Cpu(CpuMembers),
    /// Every member in one GPU dispatch ([`GpuEvaluator::for_members`]); `fallback`, under
    /// `--backend auto`, the members' contexts a CPU takes over from if the GPU fails.
    Joint {
        gpu: Box<GpuEvaluator>,
        fallback: Option<Vec<Context>>,
    },
}

/// The ensemble evaluator: the members' evaluation and what the last population gave in
/// each ([`EnsembleEvaluator::members`]).
pub struct EnsembleEvaluator {
    members: Members,
    count: usize,
    objective: EnsembleObjective,
    /// The last population's evaluations path by path, each path's members side by side
    /// (as the CPU and the GPU give them); its allocation kept for the next population.
    flat: Vec<Evaluation>,
    /// One member's evaluations of the population, where each member has its evaluator.
    column: Vec<Evaluation>,
    times: Vec<f64>,
    warnings: Vec<String>,
}

impl EnsembleEvaluator {
    /// One evaluator per member, `members` in the members' order.
    pub fn new(members: Vec<Box<dyn Evaluator>>, objective: EnsembleObjective) -> Self {
        let m = members.len();
        EnsembleEvaluator::with(Members::Each(members), m, objective)
    }

    /// Every member in each dispatch of `gpu` (made by [`GpuEvaluator::for_members`]), with
    /// the members' contexts for a CPU to take over from where `fallback` is given.
    pub fn joint(
        gpu: GpuEvaluator,
        objective: EnsembleObjective,
        fallback: Option<Vec<Context>>,
    ) -> Self {
        let m = gpu.members();
        let members = Members::Joint {
            gpu: Box::new(gpu),
            fallback,
        };
        EnsembleEvaluator::with(members, m, objective)
    }

    fn with(members: Members, count: usize, objective: EnsembleObjective) -> Self {
        EnsembleEvaluator {
            members,
            count,
            objective,
            flat: Vec::new(),
            column: Vec::new(),
            times: Vec::with_capacity(count),
            warnings: Vec::new(),
        }
    }

    pub fn objective(&self) -> EnsembleObjective {
        self.objective
    }

    /// Whether every member runs in one dispatch (paths x members on the GPU).
    pub fn one_dispatch(&self) -> bool {
        matches!(self.members, Members::Joint { .. })
    }

    /// Each member's evaluation of path `i` of the last population.
    pub fn members(&self, i: usize) -> impl Iterator<Item = &Evaluation> {
        self.flat[i * self.count..(i + 1) * self.count].iter()
    }

    /// Path `i`'s evaluation over the members: the first failing member's reason, or the
    /// objective of the arrival times.
    fn combine(&mut self, i: usize) -> Evaluation {
        let each = &self.flat[i * self.count..(i + 1) * self.count];
        if let Some(&failed) = each.iter().find(|e| !e.feasible()) {
            return Evaluation {
                cost_s: f64::INFINITY,
                travel_time_s: None,
                energy_wh: None,
                ..failed
            };
        }
        self.times.clear();
        self.times
            .extend(each.iter().filter_map(|e| e.travel_time_s));
        let t = self.objective.of(&mut self.times);
        Evaluation {
            cost_s: t,
            travel_time_s: Some(t),
            failure: None,
            energy_wh: None,
        }
    }

    /// The first evaluator: the one whose backend and adapter describe the ensemble's
    /// (none on the CPU, whose members share one pool).
    fn first(&self) -> Option<&dyn Evaluator> {
        match &self.members {
            Members::Each(each) => each.first().map(|e| &**e),
            Members::Cpu(_) => None,
            Members::Joint { gpu, .. } => Some(&**gpu as &dyn Evaluator),
        }
    }

    /// The CPU evaluators of a joint GPU that failed with `e`, where it has a fallback
    /// (the failure said once in the warnings); `Err(e)` where it has none.
    fn fall_back(&mut self, e: EvalError) -> Result<(), EvalError> {
        let Members::Joint {
            fallback: Some(ctx),
            ..
        } = &mut self.members
        else {
            return Err(e);
        };
        self.members = Members::Cpu(CpuMembers::new(std::mem::take(ctx)));
        self.warnings
            .push(format!("{e}; continuing on the CPU evaluator"));
        Ok(())
    }

    /// Every member's evaluation of the `n` paths of `cps` into `flat`.
    fn evaluate_members(&mut self, cps: &[f64], n: usize) -> Result<(), EvalError> {
        let m = self.count;
        self.flat.resize(n * m, Evaluation::UNEVALUATED);
        match &mut self.members {
            Members::Each(each) => {
                self.column.resize(n, Evaluation::UNEVALUATED);
                for (k, e) in each.iter_mut().enumerate() {
                    e.evaluate(cps, &mut self.column)?;
                    for (i, x) in self.column.iter().enumerate() {
                        self.flat[i * m + k] = *x;
                    }
                }
            }
            Members::Cpu(cpu) => cpu.evaluate_members(cps, &mut self.flat)?,
            Members::Joint { gpu, .. } => match gpu.evaluate_members(cps, &mut self.flat) {
                Ok(()) => {}
                Err(e @ EvalError::BufferLength { .. }) => return Err(e),
                Err(e) => {
                    self.fall_back(e)?;
                    return self.evaluate_members(cps, n);
                }
            },
        }
        Ok(())
    }
}

impl Evaluator for EnsembleEvaluator {
    fn describe(&self) -> String {
        let first = self.first().map_or_else(
            || format!("cpu ({} threads)", rayon::current_num_threads()),
            |e| e.describe(),
        );
        let how = if self.one_dispatch() {
            " in one dispatch"
        } else {
            ""
        };
        format!(
            "{first}, {} members{how} ({})",
            self.count,
            self.objective.name()
        )
    }

    fn backend(&self) -> &'static str {
        self.first().map_or("cpu", |e| e.backend())
    }

    fn adapter(&self) -> Option<String> {
        self.first().and_then(|e| e.adapter())
    }

    fn hardware_gpu(&self) -> bool {
        self.first().is_some_and(|e| e.hardware_gpu())
    }

    fn control_points(&self) -> usize {
        match &self.members {
            Members::Cpu(cpu) => cpu.control_points(),
            _ => self.first().map_or(0, |e| e.control_points()),
        }
    }

    fn members(&self) -> usize {
        self.count
    }

    fn member_evaluation(&self, path: usize, member: usize) -> Option<Evaluation> {
        (member < self.count)
            .then(|| self.flat.get(path * self.count + member).copied())
            .flatten()
    }

    fn set_ensemble_objective(&mut self, objective: EnsembleObjective) -> bool {
        self.objective = objective;
        true
    }

    fn last_device_s(&self) -> Option<f64> {
        match &self.members {
            Members::Each(each) => {
                let t: Option<Vec<f64>> = each.iter().map(|e| e.last_device_s()).collect();
                t.map(|t| t.iter().sum())
            }
            Members::Cpu(_) => None,
            Members::Joint { gpu, .. } => gpu.last_device_s(),
        }
    }

    fn set_scenario(&mut self, scenario: &Scenario) -> Result<(), EvalError> {
        let Some(each) = member_scenarios(scenario).filter(|s| s.len() == self.count) else {
            return Err(EvalError::Backend {
                backend: "ensemble",
                message: format!(
                    "the new scenario is not an ensemble of {} members",
                    self.count
                ),
            });
        };
        if let Members::Joint { gpu, fallback, .. } = &mut self.members {
            if let Some(ctx) = fallback {
                *ctx = each.iter().map(Context::new).collect();
            }
            match gpu.set_members(&each) {
                Ok(()) => return Ok(()),
                Err(e) => self.fall_back(e)?,
            }
        }
        match &mut self.members {
            Members::Each(members) => {
                for (e, s) in members.iter_mut().zip(&each) {
                    e.set_scenario(s)?;
                }
            }
            Members::Cpu(cpu) => cpu.set_members(&each)?,
            Members::Joint { .. } => {}
        }
        Ok(())
    }

    fn take_warnings(&mut self) -> Vec<String> {
        let mut out = std::mem::take(&mut self.warnings);
        if let Members::Each(each) = &mut self.members {
            out.extend(each.iter_mut().flat_map(|e| e.take_warnings()));
        }
        out
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        self.evaluate_members(cps, out.len())?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.combine(i);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_objectives_are_section_20s_by_hand() {
        let t = [5.0, 1.0, 4.0, 2.0, 3.0];
        let of = |o: EnsembleObjective| o.of(&mut t.clone());
        assert_eq!(of(EnsembleObjective::Mean), 3.0);
        assert_eq!(of(EnsembleObjective::Worst), 5.0);
        // p50 of 5: the ceil(2.5) = 3rd smallest; p10: the 1st; p90: ceil(4.5) = 5th.
        assert_eq!(of(EnsembleObjective::Quantile(50)), 3.0);
        assert_eq!(of(EnsembleObjective::Quantile(10)), 1.0);
        assert_eq!(of(EnsembleObjective::Quantile(90)), 5.0);
        assert_eq!(of(EnsembleObjective::Quantile(80)), 4.0);
        // cvar80 of 5: the mean of the ceil(1) = 1 largest; cvar50: of the ceil(2.5) = 3.
        assert_eq!(of(EnsembleObjective::Cvar(80)), 5.0);
        assert_eq!(of(EnsembleObjective::Cvar(50)), 4.0);
        assert_eq!(of(EnsembleObjective::Cvar(79)), 4.5);
        for (s, want) in [
            ("mean", Some(EnsembleObjective::Mean)),
            ("p90", Some(EnsembleObjective::Quantile(90))),
            ("cvar5", Some(EnsembleObjective::Cvar(5))),
            ("worst", Some(EnsembleObjective::Worst)),
            ("p0", None),
            ("p100", None),
            ("cvar", None),
            ("median", None),
        ] {
            assert_eq!(EnsembleObjective::parse(s), want, "{s}");
        }
    }
}
