//! Every path in every member of an ensemble (MODEL.md §20): one evaluator per member, each
//! the plain §3-§6 evaluator on that member's current, and the members' arrival times
//! combined into the objective's cost. A path is feasible only if it is in every member;
//! otherwise its reason is the first failing member's.
//!
//! The members run one after the other, each evaluator over the whole population (rayon
//! inside it on the CPU, one dispatch each on the GPU): `P x M` path evaluations, the
//! population's paths in parallel.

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
/// current (and no members), in order; `None` for a scenario without members.
pub fn member_scenarios(scenario: &Scenario) -> Option<Vec<Scenario>> {
    let members = scenario.current.members.as_ref()?;
    Some(
        members
            .iter()
            .map(|g| {
                let mut s = scenario.clone();
                s.current.grid = Some(g.clone());
                s.current.members = None;
                s
            })
            .collect(),
    )
}

/// The ensemble evaluator: the members' evaluators and what the last population gave in
/// each ([`EnsembleEvaluator::members`]).
pub struct EnsembleEvaluator {
    members: Vec<Box<dyn Evaluator>>,
    objective: EnsembleObjective,
    /// `[member][path]`, grown to the largest population seen, never shrunk.
    last: Vec<Vec<Evaluation>>,
    times: Vec<f64>,
}

impl EnsembleEvaluator {
    /// One evaluator per member, `members` in the members' order.
    pub fn new(members: Vec<Box<dyn Evaluator>>, objective: EnsembleObjective) -> Self {
        let m = members.len();
        EnsembleEvaluator {
            members,
            objective,
            last: vec![Vec::new(); m],
            times: Vec::with_capacity(m),
        }
    }

    /// Each member's evaluation of path `i` of the last population.
    pub fn members(&self, i: usize) -> impl Iterator<Item = &Evaluation> {
        self.last.iter().map(move |e| &e[i])
    }

    /// Path `i`'s evaluation over the members: the first failing member's reason, or the
    /// objective of the arrival times.
    fn combine(&mut self, i: usize) -> Evaluation {
        if let Some(failed) = self.last.iter().map(|e| e[i]).find(|e| !e.feasible()) {
            return Evaluation {
                cost_s: f64::INFINITY,
                travel_time_s: None,
                energy_wh: None,
                ..failed
            };
        }
        self.times.clear();
        let times = self.last.iter().filter_map(|e| e[i].travel_time_s);
        self.times.extend(times);
        let t = self.objective.of(&mut self.times);
        Evaluation {
            cost_s: t,
            travel_time_s: Some(t),
            failure: None,
            energy_wh: None,
        }
    }
}

impl Evaluator for EnsembleEvaluator {
    fn describe(&self) -> String {
        let first = self
            .members
            .first()
            .map_or_else(String::new, |e| e.describe());
        format!(
            "{first}, {} members ({})",
            self.members.len(),
            self.objective.name()
        )
    }

    fn backend(&self) -> &'static str {
        self.members.first().map_or("cpu", |e| e.backend())
    }

    fn adapter(&self) -> Option<String> {
        self.members.first().and_then(|e| e.adapter())
    }

    fn hardware_gpu(&self) -> bool {
        self.members.first().is_some_and(|e| e.hardware_gpu())
    }

    fn control_points(&self) -> usize {
        self.members.first().map_or(0, |e| e.control_points())
    }

    fn set_scenario(&mut self, scenario: &Scenario) -> Result<(), EvalError> {
        let Some(each) = member_scenarios(scenario).filter(|s| s.len() == self.members.len())
        else {
            return Err(EvalError::Backend {
                backend: "ensemble",
                message: format!(
                    "the new scenario is not an ensemble of {} members",
                    self.members.len()
                ),
            });
        };
        for (e, s) in self.members.iter_mut().zip(&each) {
            e.set_scenario(s)?;
        }
        Ok(())
    }

    fn take_warnings(&mut self) -> Vec<String> {
        self.members
            .iter_mut()
            .flat_map(|e| e.take_warnings())
            .collect()
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        for (e, last) in self.members.iter_mut().zip(&mut self.last) {
            last.resize(out.len(), Evaluation::UNEVALUATED);
            e.evaluate(cps, &mut last[..out.len()])?;
        }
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
