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
    let reach = d.width.hypot(d.height);
    let rings = (reach / RING_STEP).ceil() as usize;
    (1..=rings).find_map(|k| {
        let r = k as f64 * RING_STEP;
        let n = ((2.0 * std::f64::consts::PI * r / RING_STEP).ceil() as usize).max(8);
        (0..n).find_map(|a| {
            let th = 2.0 * std::f64::consts::PI * a as f64 / n as f64;
            let q = [p[0] + r * th.cos(), p[1] + r * th.sin()];
            (d.contains(q) && at_sea(field, q)).then_some(q)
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

/// Why `p` (S or D) cannot be used, `(expected, got)`, when it lies on land or outside the
/// grid's coverage: with the nearest point at sea. `None` at sea, without a grid, and in
/// 3-D (where a start may lie below the surface's land mask or above the floor).
pub fn refusal(s: &Scenario, p: [f64; 2]) -> Option<(String, String)> {
    s.current.grid.as_ref()?;
    if s.depth.is_some() {
        return None;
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
