//! The `auto` preset's sizing rules: how big a budget, how many islands and which bearings,
//! from the scenario and the evaluator alone, so that the same scenario gets the same search
//! on every machine (docs/PERFORMANCE.md measured each choice).

use crate::model::scenario::Scenario;

/// The `auto` preset's island size `(population, iterations per epoch)`: many small islands
/// that restart often find the best basin more reliably than a few large ones (measured on
/// the bundled scenarios at 100,000 evaluations).
pub const AUTO_SIZE: (usize, usize) = (50, 60);

/// The `auto` preset's budget: about two seconds of a 2-core CPU's evaluations after the
/// baseline, from the work per path (segments x (the current source's terms per lookup +
/// obstacles + ~8 for the spline point and the solve), about 1e9 such terms a second on two
/// cores), so it is the same on every machine; ten times that on a hardware GPU. Clamped to
/// [4,000, 2,000,000]. A 3-D segment's depth spline, decay and 3-D solve count 14 terms
/// more (deep-route's paths cost 1.9-2.7x their 2-D twin's, docs/PERFORMANCE.md). An
/// ensemble's path is evaluated in each of its M members (MODEL.md §20): M times the terms.
pub fn auto_budget(scenario: &Scenario, gpu: bool) -> u64 {
    auto_budget_after(scenario, gpu, 0)
}

/// The terms a level-set node costs per Runge-Kutta stage (WENO5 both ways in x and y, the
/// Hamiltonian, the current's two frames): measured, the three resolutions of
/// tests/data/forecasts/eddies.toml (48.7 million node-stages) in 1.2 s on two cores.
pub const LEVELSET_NODE_STAGE_TERMS: f64 = 25.0;

/// [`auto_budget`] less the reference's own work where the level set took the graph
/// baseline's place (`node_stages` of [`crate::planning::levelset::Exact`]), so that a plan
/// costs about the same in all whichever reference it had; never below half the budget.
/// On a hardware GPU the search's share is the larger, and the level set's is not counted.
pub fn auto_budget_after(scenario: &Scenario, gpu: bool, node_stages: u64) -> u64 {
    let depth_terms = if scenario.depth.is_some() { 14 } else { 0 };
    let members = scenario.current.members.as_ref().map_or(1, |m| m.len());
    let terms = (scenario.path.segments() * members) as f64
        * (scenario.current.lookup_terms() + scenario.obstacles.len() + 8 + depth_terms) as f64;
    let reference = LEVELSET_NODE_STAGE_TERMS * node_stages as f64;
    let cpu = ((2.0e9 - reference).max(1.0e9) / terms).round() as u64;
    let b = if gpu {
        (2.0e9 / terms).round() as u64 * 10
    } else {
        cpu
    };
    b.clamp(4_000, 2_000_000)
}

/// The `auto` preset's islands for `budget` evaluations of epochs of `epoch` each: as many
/// as get two epochs each of the islands' four fifths (the polish has the rest), between
/// 1 and 8. An island needs more than one epoch (its restarts alternately refine and
/// explore): at the paper's 20,000, eight islands of 50 get under one epoch each, and on
/// paper-fixed GA-ASD came +4.8 % from the floor with eight, +0.5 % with two.
pub fn auto_islands(budget: u64, epoch: u64) -> usize {
    let epochs = budget * 4 / 5 / (2 * epoch.max(1));
    epochs.clamp(1, 8) as usize
}

/// The `auto` preset's bearing bounds: those of the reference's refined route (the graph
/// baseline's or the level set's, `route`'s points) as seen from S, widened by 25 deg each
/// way (a full turn at most); without one, the goal's bearing +/- 90 deg.
pub fn route_bearings(scenario: &Scenario, route: Option<&[[f64; 2]]>) -> [f64; 2] {
    let centre = scenario.goal_bearing_deg();
    let Some(points) = route else {
        return [centre - 90.0, centre + 90.0];
    };
    let s = scenario.start;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for p in points {
        let (dx, dy) = (p[0] - s[0], p[1] - s[1]);
        if dx.hypot(dy) < 1.0 {
            continue;
        }
        // The bearing relative to the goal's, in (-180, 180].
        let mut rel = dx.atan2(dy).to_degrees() - centre;
        rel -= (rel / 360.0).round() * 360.0;
        lo = lo.min(rel);
        hi = hi.max(rel);
    }
    let (lo, hi) = ((lo - 25.0).max(-180.0), (hi + 25.0).min(180.0));
    [centre + lo, centre + hi]
}
