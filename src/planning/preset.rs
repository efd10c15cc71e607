//! The `auto` preset's sizing rules: how big a budget, how many islands and which bearings,
//! from the scenario and the evaluator alone, so that the same scenario gets the same search
//! on every machine (docs/PERFORMANCE.md measured each choice).

use crate::model::scenario::Scenario;
use crate::planning::graph::Baseline;

/// The `auto` preset's island size `(population, iterations per epoch)`: many small islands
/// that restart often find the best basin more reliably than a few large ones (measured on
/// the bundled scenarios at 100,000 evaluations).
pub const AUTO_SIZE: (usize, usize) = (50, 60);

/// The `auto` preset's budget: about two seconds of a 2-core CPU's evaluations after the
/// baseline, from the work per path (segments x (the current source's terms per lookup +
/// obstacles + ~8 for the spline point and the solve), about 1e9 such terms a second on two
/// cores), so it is the same on every machine; ten times that on a hardware GPU. Clamped to
/// [4,000, 2,000,000]. A 3-D segment's depth spline, decay and 3-D solve count 14 terms
/// more (deep-route's paths cost 1.9-2.7x their 2-D twin's, docs/PERFORMANCE.md).
pub fn auto_budget(scenario: &Scenario, gpu: bool) -> u64 {
    let depth_terms = if scenario.depth.is_some() { 14 } else { 0 };
    let terms = scenario.path.segments() as f64
        * (scenario.current.lookup_terms() + scenario.obstacles.len() + 8 + depth_terms) as f64;
    let cpu = (2.0e9 / terms).round() as u64;
    let b = if gpu { cpu * 10 } else { cpu };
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

/// The `auto` preset's bearing bounds: those of the graph baseline's refined route as seen
/// from S, widened by 25 deg each way (a full turn at most); without a baseline, the goal's
/// bearing +/- 90 deg.
pub fn route_bearings(scenario: &Scenario, baseline: Option<&Baseline>) -> [f64; 2] {
    let centre = scenario.goal_bearing_deg();
    let Some(b) = baseline else {
        return [centre - 90.0, centre + 90.0];
    };
    let s = scenario.start;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for p in &b.refined.trace.points {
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
