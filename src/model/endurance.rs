//! What a vehicle spends and by when (MODEL.md §21): its power through the water, its
//! battery and the mission's deadline. All three are optional; a scenario without them is
//! timed as before, bit for bit, and reports no energy.

/// `P(V) = P_h + k V^3`, watts: `[vehicle.power]`'s `hotel_w = P_h` and `propulsion_w` at
/// the scenario's `speed_mps`, so `k = propulsion_w / speed_mps^3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Power {
    pub hotel_w: f64,
    /// `k`, W / (m/s)^3.
    pub k: f64,
}

impl Power {
    /// The power of `hotel_w` and `propulsion_w` at `speed_mps` (> 0).
    pub fn new(hotel_w: f64, propulsion_w: f64, speed_mps: f64) -> Power {
        Power {
            hotel_w,
            k: propulsion_w / speed_mps.powi(3),
        }
    }

    /// `P(V)`, watts, at through-water speed `v` (m/s).
    pub fn watts(&self, v: f64) -> f64 {
        self.hotel_w + self.k * v * v * v
    }
}

/// MODEL.md §21's limits and the power model they are measured by.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Endurance {
    /// `[vehicle.power]`; without it there is no energy to report.
    pub power: Option<Power>,
    /// `vehicle.battery_wh`: a path spending more is infeasible (`battery`). Needs `power`.
    pub battery_wh: Option<f64>,
    /// `mission.deadline_s`: an arrival after it is infeasible (`late`).
    pub deadline_s: Option<f64>,
    /// `vehicle.speed_range_mps = [V_min, V_max]`: speed is a decision, a gene per control
    /// point in this range (the control points are then `[x, y, (z,) v]`).
    pub speed_range_mps: Option<[f64; 2]>,
}

/// Joules in a watt-hour.
pub const J_PER_WH: f64 = 3600.0;

impl Endurance {
    /// The energy of `t_s` seconds at the constant through-water speed `v` (m/s), Wh:
    /// `E = t P(V)`; `None` without a power model.
    pub fn energy_wh(&self, t_s: f64, v: f64) -> Option<f64> {
        self.power.map(|p| t_s * p.watts(v) / J_PER_WH)
    }

    /// How long the battery lasts at the constant speed `v` (m/s), seconds: `+inf` without a
    /// battery.
    pub fn empty_after_s(&self, v: f64) -> f64 {
        match (self.battery_wh, self.power) {
            (Some(b), Some(p)) => b * J_PER_WH / p.watts(v),
            _ => f64::INFINITY,
        }
    }

    /// What is left of these limits `t_s` seconds into the mission at speed `v` (a re-plan's,
    /// MODEL.md §16): the deadline that much nearer, the battery less what was spent.
    pub fn after(&self, t_s: f64, v: f64) -> Endurance {
        self.after_spending(t_s, self.energy_wh(t_s, v).unwrap_or(0.0))
    }

    /// What is left `t_s` seconds into the mission having spent `spent_wh` (at several
    /// speeds, what the flight summed): the deadline that much nearer, the battery less it.
    pub fn after_spending(&self, t_s: f64, spent_wh: f64) -> Endurance {
        Endurance {
            power: self.power,
            battery_wh: self.battery_wh.map(|b| b - spent_wh),
            deadline_s: self.deadline_s.map(|d| d - t_s),
            speed_range_mps: self.speed_range_mps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MODEL.md §21 and issue 43's vehicle: 20 W hotel, 100 W of propulsion at 1.5 m/s over
    /// 80 km of still water takes 1,777.8 Wh at 1.5 m/s (53,333 s at 120 W).
    #[test]
    fn energy_is_time_times_power() {
        let e = Endurance {
            power: Some(Power::new(20.0, 100.0, 1.5)),
            ..Default::default()
        };
        let t = 80_000.0 / 1.5;
        let wh = e.energy_wh(t, 1.5).unwrap();
        assert!((wh - 1_777.777_777_777_8).abs() < 1e-9, "{wh}");
        // At the best speed, (P_h / 2k)^(1/3) = 0.696 m/s: 957.5 Wh.
        let p = e.power.unwrap();
        let v = (p.hotel_w / (2.0 * p.k)).cbrt();
        assert!((v - 0.6962).abs() < 1e-4, "{v}");
        let wh = e.energy_wh(80_000.0 / v, v).unwrap();
        assert!((wh - 957.5).abs() < 0.05, "{wh}");
        assert_eq!(Endurance::default().energy_wh(t, 1.5), None);
    }

    #[test]
    fn a_replan_has_what_is_left() {
        let e = Endurance {
            power: Some(Power::new(20.0, 100.0, 1.5)),
            battery_wh: Some(1000.0),
            deadline_s: Some(60_000.0),
            speed_range_mps: None,
        };
        let left = e.after(3600.0, 1.5);
        assert_eq!(left.deadline_s, Some(56_400.0));
        assert!((left.battery_wh.unwrap() - 880.0).abs() < 1e-9);
        assert_eq!(Endurance::default().after(10.0, 1.0), Endurance::default());
        // At several speeds a re-plan is told what the flight spent.
        let left = e.after_spending(3600.0, 250.0);
        assert_eq!(left.battery_wh, Some(750.0));
        assert_eq!(left.deadline_s, Some(56_400.0));
    }
}
