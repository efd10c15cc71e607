//! Flying a plan in the truth and re-planning as the ocean turns out different (MODEL.md §16).
//!
//! The planner only ever sees the forecast. [`fly`] moves the vehicle along a planned
//! polyline in the truth's current, keeping the geometry and letting the timing change;
//! [`observe`] builds the scenario a re-plan at epoch `t_k` sees (start at the vehicle's truth
//! position, obstacles as observed then, the forecast's current from `t_k` on); [`check_pair`]
//! makes sure forecast and truth describe the same mission. The loop that plans, flies and
//! re-plans lives with the CLI (`asdplan mission`), which owns the planner's settings.

use std::sync::Arc;

use serde::Serialize;

use crate::cpu::{Context, piece_time};
use crate::evaluate::Failure;
use crate::field::cftime;
use crate::scenario::{Obstacle, Scenario};

/// Forecast and truth that do not describe the same mission: the truth's key and why.
#[derive(Debug, thiserror::Error)]
#[error("key `{key}`: expected the forecast's {forecast}, got {truth}")]
pub struct PairError {
    pub key: String,
    pub forecast: String,
    pub truth: String,
}

/// Checks that the truth has the forecast's domain, vehicle, mission, path family and
/// obstacles (the same ones, each with its own truth), MODEL.md §16.
pub fn check_pair(forecast: &Scenario, truth: &Scenario) -> Result<(), PairError> {
    let same = |key: &str, f: String, t: String| {
        if f == t {
            Ok(())
        } else {
            Err(PairError {
                key: key.into(),
                forecast: f,
                truth: t,
            })
        }
    };
    let (f, t) = (forecast, truth);
    same(
        "domain.width",
        f.domain.width.to_string(),
        t.domain.width.to_string(),
    )?;
    same(
        "domain.height",
        f.domain.height.to_string(),
        t.domain.height.to_string(),
    )?;
    same(
        "domain.cell_size_m",
        f.domain.cell_size_m.to_string(),
        t.domain.cell_size_m.to_string(),
    )?;
    same(
        "domain.origin_lonlat",
        format!("{:?}", f.origin_lonlat),
        format!("{:?}", t.origin_lonlat),
    )?;
    same(
        "vehicle.speed_mps",
        f.speed_mps.to_string(),
        t.speed_mps.to_string(),
    )?;
    same(
        "mission.start",
        format!("{:?}", f.start),
        format!("{:?}", t.start),
    )?;
    same(
        "mission.goal",
        format!("{:?}", f.goal),
        format!("{:?}", t.goal),
    )?;
    // Only a start time both files know (from a grid) must agree.
    if let (Some(a), Some(b)) = (f.start_epoch, t.start_epoch) {
        same("mission.start_time", cftime::format(a), cftime::format(b))?;
    }
    same(
        "path",
        format!("{:?}", (f.path.control_points, f.path.knots, f.path.degree)),
        format!("{:?}", (t.path.control_points, t.path.knots, t.path.degree)),
    )?;
    same(
        "obstacles",
        format!("{} obstacles", f.obstacles.len()),
        format!("{} obstacles", t.obstacles.len()),
    )
}

/// How a flight ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// At D.
    Arrived,
    /// Ended by the truth: `land`, `current_too_strong` or `collision`.
    Failed { reason: Failure },
    /// Stopped at the re-planning epoch, at `at` (cells), on its way to the polyline's
    /// point `next`: the rest of the plan is `at` and the points from `next` on.
    Paused { at: [f64; 2], next: usize },
}

/// What one flight along a polyline did: the points reached with their truth times.
#[derive(Debug, Clone)]
pub struct Leg {
    /// `[x_cells, y_cells, t_s]` from the polyline's first point (at `t0`) on.
    pub track: Vec<[f64; 3]>,
    pub outcome: Outcome,
}

/// Flies the polyline `points` in the truth (`truth`'s current, domain and obstacle
/// discs) from `t0`, MODEL.md §16: segment by segment, each in the truth's current at its
/// midpoint at the arrival at its start, each point tested against the truth's discs at its
/// arrival. Stops at the first failure, at the last point, or at `until` (the vehicle's
/// position then interpolated along its segment, where its ground speed is constant).
pub fn fly(truth: &Context, points: &[[f64; 2]], t0: f64, until: f64) -> Leg {
    let v2 = truth.speed_mps * truth.speed_mps;
    let cell = truth.domain.cell_size_m;
    let mut t = t0;
    let mut track = vec![[points[0][0], points[0][1], t0]];
    let fail = |track: Vec<[f64; 3]>, reason| Leg {
        track,
        outcome: Outcome::Failed { reason },
    };
    for (i, w) in points.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        if truth.field.has_land() && truth.field.is_land(mid) {
            return fail(track, Failure::Land);
        }
        let c = truth.field.velocity(t, mid);
        let Some(dt) = piece_time(b[0] - a[0], b[1] - a[1], c, v2, cell) else {
            return fail(track, Failure::CurrentTooStrong);
        };
        if t + dt > until && dt > 0.0 {
            let f = (until - t) / dt;
            let at = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
            track.push([at[0], at[1], until]);
            return Leg {
                track,
                outcome: Outcome::Paused { at, next: i + 1 },
            };
        }
        t += dt;
        track.push([b[0], b[1], t]);
        if !truth.domain.contains(b) {
            return fail(track, Failure::OutOfDomain);
        }
        for d in &truth.discs {
            let (cen, r) = d.at(t);
            if (b[0] - cen[0]).powi(2) + (b[1] - cen[1]).powi(2) <= r * r {
                return fail(track, Failure::Collision);
            }
        }
    }
    Leg {
        track,
        outcome: Outcome::Arrived,
    }
}

/// The scenario a re-plan at epoch `t_k` (s of mission time) sees, with the vehicle at `at`
/// (cells), MODEL.md §16: start there; every obstacle as observed then (centre and
/// velocity as the truth has them at `t_k`, `sigma` as in the truth, growth as in the
/// forecast); the forecast's current from `t_k` on. The new plan's `t = 0` is `t_k`.
///
/// `clearance_cells` widens every observed disc's radius by that much (its `sigma` by
/// half): an optimizer drives a path onto the edge of the disc it passes, where rounding
/// alone decides whether the truth calls it a collision. 0 is MODEL.md §16 exactly.
pub fn observe(
    forecast: &Scenario,
    truth: &Scenario,
    t_k: f64,
    at: [f64; 2],
    clearance_cells: f64,
) -> Scenario {
    let mut s = forecast.clone();
    s.start = at;
    let bearing = s.goal_bearing_deg();
    s.path.theta_deg = [bearing - 90.0, bearing + 90.0];
    let cell = s.domain.cell_size_m;
    s.obstacles = forecast
        .obstacles
        .iter()
        .zip(&truth.obstacles)
        .map(|(f, t)| {
            let (centre, _) = t.disc_at(t_k, cell);
            Obstacle {
                center: centre,
                sigma: t.sigma + 0.5 * clearance_cells,
                growth_mps: f.growth_mps,
                velocity_mps: t.velocity_mps,
            }
        })
        .collect();
    if let Some(g) = &forecast.current.grid
        && !g.is_steady()
    {
        let mut g = (**g).clone();
        g.times_s.iter_mut().for_each(|x| *x -= t_k);
        g.origin.start_epoch += t_k;
        s.current.grid = Some(Arc::new(g));
    }
    s.start_epoch = forecast.start_epoch.map(|e| e + t_k);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::open_scenario;

    #[test]
    fn flying_in_a_uniform_current_takes_the_section_4_time() {
        // A straight 59 x 79 cell line, 5 m/s, 1 m/s along: l / 6 exactly.
        let mut s = open_scenario(4);
        let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
        s.current.background_mps = d;
        let ctx = Context::new(&s);
        let pts: Vec<[f64; 2]> = (0..=10)
            .map(|i| {
                let f = i as f64 / 10.0;
                [1.0 + 59.0 * f, 1.0 + 79.0 * f]
            })
            .collect();
        let leg = fly(&ctx, &pts, 0.0, f64::INFINITY);
        assert_eq!(leg.outcome, Outcome::Arrived);
        let want = s.straight_distance_m() / 6.0;
        let got = leg.track.last().unwrap()[2];
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        // Paused half way in time: half way along.
        let leg = fly(&ctx, &pts, 0.0, want / 2.0);
        let Outcome::Paused { at, next } = leg.outcome else {
            panic!("{:?}", leg.outcome)
        };
        assert!(
            (at[0] - 30.5).abs() < 1e-9 && (at[1] - 40.5).abs() < 1e-9,
            "{at:?}"
        );
        assert!(next == 5 || next == 6, "{next}");
    }

    #[test]
    fn a_truth_obstacle_on_the_line_is_a_collision_at_its_time() {
        let mut s = open_scenario(4);
        // Reached at l/2 / 5 m/s; the obstacle arrives there at that time from 20 cells east.
        let t_mid = 0.5 * s.straight_distance_m() / 5.0;
        s.obstacles.push(Obstacle {
            center: [30.5 + 20.0, 40.5],
            sigma: 1.0,
            growth_mps: 0.0,
            velocity_mps: [-20.0 * 1000.0 / t_mid, 0.0],
        });
        let ctx = Context::new(&s);
        let pts: Vec<[f64; 2]> = (0..=100)
            .map(|i| {
                let f = i as f64 / 100.0;
                [1.0 + 59.0 * f, 1.0 + 79.0 * f]
            })
            .collect();
        let leg = fly(&ctx, &pts, 0.0, f64::INFINITY);
        assert_eq!(
            leg.outcome,
            Outcome::Failed {
                reason: Failure::Collision
            }
        );
        let t_hit = leg.track.last().unwrap()[2];
        assert!((t_hit - t_mid).abs() < 0.05 * t_mid, "{t_hit} vs {t_mid}");
        // Observed at t_mid / 2: the obstacle is half way, moving, sigma from the truth.
        let o = observe(&s, &s, t_mid / 2.0, [10.0, 10.0], 0.0);
        assert!((o.obstacles[0].center[0] - 40.5).abs() < 1e-9);
        assert_eq!(o.obstacles[0].velocity_mps, s.obstacles[0].velocity_mps);
        assert_eq!(o.start, [10.0, 10.0]);
    }
}
