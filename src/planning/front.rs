//! The time–energy front (MODEL.md §21, `plan --objective pareto`): the plans between the
//! fastest and the most frugal, none of which another beats in both.
//!
//! Found by the ε-constraint method, which gives the front's ends exactly: the time-optimal
//! plan `(T_0, E_0)` and the energy-optimal plan `(T_1, E_1)`, then the least energy within
//! each of [`FRONT_POINTS`]` - 2` deadlines evenly between `T_0` and `T_1`, every one a whole
//! [`super::plan_with`] (each answer confirmed by the f64 evaluator as any plan is). The
//! dominated ones are dropped. Not NSGA-II: ranking one population would give the front's
//! shape in one search, but neither end as well as the two single objectives do.

use serde::{Deserialize, Serialize};

use super::objective::Objective;
use super::result::{PathPointRecord, finite};
use super::{Observer, PlanOptions, PlannerError, plan_with};
use crate::evaluation::Evaluator;
use crate::model::scenario::{Scenario, ScenarioId};

/// Plans on the front: its two ends and this many less two between them.
pub const FRONT_POINTS: usize = 7;

/// One plan of the front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrontPoint {
    /// What it minimised (`time` or `energy`) and within which deadline, s.
    pub objective: String,
    pub deadline_s: Option<f64>,
    pub travel_time_s: f64,
    pub energy_wh: f64,
    /// `[x, y, (z,) v]` per control point, cells (z in metres, v in m/s).
    pub control_points_cells: Vec<Vec<f64>>,
    pub path: Vec<PathPointRecord>,
}

/// What `front.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Front {
    pub scenario: ScenarioId,
    /// Non-dominated, by travel time (the energy falls along it).
    pub points: Vec<FrontPoint>,
    /// Plans run, the dominated and infeasible ones included.
    pub plans: usize,
    pub evaluations: u64,
    pub wall_s: f64,
}

/// The front of `scenario` (which needs `[vehicle.power]`), each plan with `options` but its
/// objective and deadline, on `ev`, telling `observer` how each goes. Empty where even the
/// fastest plan is infeasible.
pub fn pareto(
    scenario: &Scenario,
    options: &PlanOptions,
    ev: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Front, PlannerError> {
    let started = std::time::Instant::now();
    let mut found: Vec<FrontPoint> = Vec::new();
    let (mut plans, mut evaluations) = (0, 0);
    let mut one = |s: &Scenario, objective: Objective, ev: &mut dyn Evaluator| {
        let opts = PlanOptions {
            objective,
            ..options.clone()
        };
        let r = plan_with(s, &opts, ev, observer)?;
        plans += 1;
        evaluations += r.evaluations;
        let point = (r.feasible)
            .then(|| {
                Some(FrontPoint {
                    objective: objective.name().into(),
                    deadline_s: s.endurance.deadline_s,
                    travel_time_s: r.travel_time_s?,
                    energy_wh: r.energy_wh?,
                    control_points_cells: r.control_points_cells.clone(),
                    path: r.path.clone(),
                })
            })
            .flatten();
        Ok::<_, PlannerError>(point)
    };
    let Some(fastest) = one(scenario, Objective::Time, ev)? else {
        return Ok(Front {
            scenario: ScenarioId::of(scenario),
            points: Vec::new(),
            plans,
            evaluations,
            wall_s: started.elapsed().as_secs_f64(),
        });
    };
    let frugal = one(scenario, Objective::Energy, ev)?;
    let (t0, t1) = (
        fastest.travel_time_s,
        frugal
            .as_ref()
            .map_or(fastest.travel_time_s, |f| f.travel_time_s),
    );
    found.push(fastest);
    found.extend(frugal);
    for j in 1..FRONT_POINTS - 1 {
        let d = t0 + (t1 - t0) * j as f64 / (FRONT_POINTS - 1) as f64;
        if !(d > t0 && d < t1) {
            break;
        }
        let mut s = scenario.clone();
        s.endurance.deadline_s = Some(s.endurance.deadline_s.map_or(d, |own| own.min(d)));
        found.extend(one(&s, Objective::Energy, ev)?);
    }
    Ok(Front {
        scenario: ScenarioId::of(scenario),
        points: non_dominated(found),
        plans,
        evaluations,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The points no other beats in both time and energy (ties kept once), by time.
fn non_dominated(mut points: Vec<FrontPoint>) -> Vec<FrontPoint> {
    points.sort_by(|a, b| {
        (a.travel_time_s, a.energy_wh)
            .partial_cmp(&(b.travel_time_s, b.energy_wh))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut kept: Vec<FrontPoint> = Vec::new();
    for p in points {
        if kept.last().is_none_or(|k| p.energy_wh < k.energy_wh) {
            kept.push(p);
        }
    }
    kept
}

/// The front's figure's points, `(travel time s, energy Wh)`.
pub fn curve(front: &Front) -> Vec<(f64, f64)> {
    (front.points.iter())
        .filter_map(|p| Some((finite(p.travel_time_s)?, finite(p.energy_wh)?)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64, e: f64) -> FrontPoint {
        FrontPoint {
            objective: "energy".into(),
            deadline_s: None,
            travel_time_s: t,
            energy_wh: e,
            control_points_cells: Vec::new(),
            path: Vec::new(),
        }
    }

    #[test]
    fn only_the_non_dominated_points_stay_by_time() {
        let kept = non_dominated(vec![at(3.0, 1.0), at(1.0, 5.0), at(2.0, 6.0), at(2.5, 2.0)]);
        let tv: Vec<(f64, f64)> = kept
            .iter()
            .map(|p| (p.travel_time_s, p.energy_wh))
            .collect();
        assert_eq!(tv, vec![(1.0, 5.0), (2.5, 2.0), (3.0, 1.0)]);
    }
}
