//! What a plan minimises (MODEL.md §21): the travel time, or the energy (within the
//! deadline and battery, which the evaluator tests either way). The optimizers minimise
//! an [`Evaluation`]'s `cost_s`; [`Costed`] makes that the objective's value for every
//! evaluator, so no optimizer knows which it is.

use crate::evaluation::{EvalError, Evaluation, Evaluator};
use crate::model::scenario::Scenario;

/// `plan --objective`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Objective {
    /// The travel time, s (MODEL.md Eq. 11).
    #[default]
    Time,
    /// The energy spent, Wh: `sum_i t_i P(V_i)` (needs `[vehicle.power]`).
    Energy,
}

impl Objective {
    pub fn name(self) -> &'static str {
        match self {
            Objective::Time => "time",
            Objective::Energy => "energy",
        }
    }

    /// The objective's value of `e`: its cost (the travel time) or, for energy, its
    /// energy where it is feasible; `+inf` where it is not.
    pub fn cost(self, e: &Evaluation) -> f64 {
        match self {
            Objective::Time => e.cost_s,
            Objective::Energy if e.feasible() => e.energy_wh.unwrap_or(f64::INFINITY),
            Objective::Energy => f64::INFINITY,
        }
    }

    /// Whether `scenario` has what this objective measures.
    pub fn check(self, scenario: &Scenario) -> Result<(), crate::model::setting::SettingError> {
        crate::model::setting::require(
            self == Objective::Time || scenario.endurance.power.is_some(),
            "objective",
            "time, or a scenario with [vehicle.power] for energy (MODEL.md §21)",
            self.name(),
        )
    }
}

/// An evaluator whose costs are `objective`'s values (the travel time stays in
/// `travel_time_s`, the energy in `energy_wh`).
pub struct Costed<'a> {
    inner: &'a mut dyn Evaluator,
    objective: Objective,
}

impl<'a> Costed<'a> {
    pub fn new(inner: &'a mut dyn Evaluator, objective: Objective) -> Costed<'a> {
        Costed { inner, objective }
    }
}

impl Evaluator for Costed<'_> {
    fn describe(&self) -> String {
        self.inner.describe()
    }

    fn backend(&self) -> &'static str {
        self.inner.backend()
    }

    fn adapter(&self) -> Option<String> {
        self.inner.adapter()
    }

    fn hardware_gpu(&self) -> bool {
        self.inner.hardware_gpu()
    }

    fn control_points(&self) -> usize {
        self.inner.control_points()
    }

    fn last_device_s(&self) -> Option<f64> {
        self.inner.last_device_s()
    }

    fn members(&self) -> usize {
        self.inner.members()
    }

    fn member_evaluation(&self, path: usize, member: usize) -> Option<Evaluation> {
        self.inner.member_evaluation(path, member)
    }

    fn set_ensemble_objective(
        &mut self,
        objective: crate::evaluation::ensemble::EnsembleObjective,
    ) -> bool {
        self.inner.set_ensemble_objective(objective)
    }

    fn set_scenario(&mut self, scenario: &Scenario) -> Result<(), EvalError> {
        self.inner.set_scenario(scenario)
    }

    fn take_warnings(&mut self) -> Vec<String> {
        self.inner.take_warnings()
    }

    fn evaluate(
        &mut self,
        control_points: &[f64],
        out: &mut [Evaluation],
    ) -> Result<(), EvalError> {
        self.inner.evaluate(control_points, out)?;
        if self.objective != Objective::Time {
            for e in out.iter_mut() {
                e.cost_s = self.objective.cost(e);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_energy_objective_costs_feasible_paths_by_their_energy() {
        let e = Evaluation {
            cost_s: 100.0,
            travel_time_s: Some(100.0),
            failure: None,
            energy_wh: Some(2.5),
        };
        assert_eq!(Objective::Time.cost(&e), 100.0);
        assert_eq!(Objective::Energy.cost(&e), 2.5);
        let late = Evaluation {
            cost_s: f64::INFINITY,
            failure: Some(crate::evaluation::Failure::Late),
            ..e
        };
        assert_eq!(Objective::Energy.cost(&late), f64::INFINITY);
    }
}
