//! Ensemble forecasts (MODEL.md §20): M members of one forecast, each a grid on the same
//! nodes and frames. A scenario reads them as `current.grid.members`; what sees one current
//! (seeds, figures) sees their mean, and the evaluator costs every path in every member
//! (`evaluation::ensemble`).

use std::sync::Arc;

use super::grid::Grid;

/// Whether `member` shares `first`'s grid and time axis; what was expected where it does
/// not (for an error naming the member).
pub fn check_member(first: &Grid, member: &Grid) -> Result<(), String> {
    if member.xs != first.xs || member.ys != first.ys || member.curvilinear != first.curvilinear {
        return Err(format!(
            "the first member's grid ({} x {} nodes, the same coordinates)",
            first.xs.len(),
            first.ys.len()
        ));
    }
    if member.times_s != first.times_s {
        return Err(format!(
            "the first member's time axis ({} frames at the same times)",
            first.times_s.len()
        ));
    }
    if member.land_nodes != first.land_nodes {
        return Err("the first member's land (the same land nodes)".into());
    }
    Ok(())
}

/// The members' mean current, node by node and frame by frame, on the first member's grid
/// (land as it is there: every member's is the same).
pub fn mean(members: &[Arc<Grid>]) -> Grid {
    let mut out = (*members[0]).clone();
    let n = members.len() as f64;
    for (k, (u, v)) in out.u.iter_mut().zip(out.v.iter_mut()).enumerate() {
        *u = members.iter().map(|g| g.u[k]).sum::<f64>() / n;
        *v = members.iter().map(|g| g.v[k]).sum::<f64>() / n;
    }
    out
}
