//! Where a scenario's sea is: whether a point has a current (MODEL.md §15: none on land or
//! outside a curvilinear grid's coverage), the nearest point that has one, and a point as
//! a user would name it (cells, and lon/lat where the scenario has geography). What the
//! validation says of a start or goal on land, and what `grid-info` proposes.

use crate::model::field::CurrentField;
use crate::model::scenario::{Domain, Scenario};

/// Whether the current at `p` (cells) is defined at every time: not land, and inside the
/// grid's coverage.
pub fn at_sea(field: &dyn CurrentField, p: [f64; 2]) -> bool {
    let [u, v] = field.velocity(0.0, p);
    u.is_finite() && v.is_finite() && !field.is_land(p)
}

/// Spacing of the rings [`nearest_sea`] searches, cells.
const RING_STEP: f64 = 0.25;

/// The point at sea nearest to `p` within the domain, to a quarter cell: the first point
/// found on rings of growing radius about `p`; `None` when the domain holds none.
pub fn nearest_sea(field: &dyn CurrentField, d: &Domain, p: [f64; 2]) -> Option<[f64; 2]> {
    nearest_where(d, p, |q| at_sea(field, q))
}

/// The nearest point of the domain to `p` where `wet` holds, as [`nearest_sea`] searches.
fn nearest_where(d: &Domain, p: [f64; 2], wet: impl Fn([f64; 2]) -> bool) -> Option<[f64; 2]> {
    let reach = d.width.hypot(d.height);
    let rings = (reach / RING_STEP).ceil() as usize;
    (1..=rings).find_map(|k| {
        let r = k as f64 * RING_STEP;
        let n = ((2.0 * std::f64::consts::PI * r / RING_STEP).ceil() as usize).max(8);
        (0..n).find_map(|a| {
            let th = 2.0 * std::f64::consts::PI * a as f64 / n as f64;
            let q = [p[0] + r * th.cos(), p[1] + r * th.sin()];
            (d.contains(q) && wet(q)).then_some(q)
        })
    })
}

/// `p` as a user names it: `[x, y] cells`, with `(lon, lat)` where the scenario can say.
pub fn describe(s: &Scenario, p: [f64; 2]) -> String {
    let cells = format!("[{:.2}, {:.2}] cells", p[0], p[1]);
    match s.georef.as_ref().map(|g| g.to_lonlat(p)) {
        Some(Ok([lon, lat])) => format!("{cells} (lon {lon:.5}, lat {lat:.5})"),
        _ => cells,
    }
}

/// Why `p` (S or D, at depth `z_m` in 3-D) cannot be used, `(expected, got)`, when it lies
/// on land or outside the grid's coverage, or in 3-D where a level that brackets its depth
/// is land there (or it lies below the deepest level): with the nearest point at sea (at
/// the same depth in 3-D). `None` at sea and without a grid.
pub fn refusal(s: &Scenario, p: [f64; 2], z_m: f64) -> Option<(String, String)> {
    s.current.grid.as_ref()?;
    if s.depth.is_some() {
        let levels = s.current.levels.as_ref()?;
        if !levels.is_land(p, z_m) {
            return None;
        }
        let nearest = nearest_where(&s.domain, p, |q| !levels.is_land(q, z_m)).map_or_else(
            || format!("; no point of the domain is at sea at {z_m} m"),
            |q| {
                format!(
                    "; the nearest point at sea at {z_m} m is {}",
                    describe(s, q)
                )
            },
        );
        return Some((
            "a point at sea at its depth (there the current is undefined: land at a level \
             about that depth, or below the deepest level, MODEL.md §15 and §19)"
                .into(),
            format!("{} at {z_m} m{nearest}", describe(s, p)),
        ));
    }
    let field = s.current.field();
    if at_sea(field.as_ref(), p) {
        return None;
    }
    let nearest = nearest_sea(field.as_ref(), &s.domain, p).map_or_else(
        || "; no point of the domain is at sea".to_owned(),
        |q| format!("; the nearest point at sea is {}", describe(s, q)),
    );
    Some((
        "a point at sea (there the current is undefined: land, or outside the grid's coverage, \
         MODEL.md §15)"
            .into(),
        format!("{}{nearest}", describe(s, p)),
    ))
}
