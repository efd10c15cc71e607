//! Ensemble forecasts (MODEL.md §20): M members of one forecast, each a grid on the same
//! nodes and frames. A scenario reads them as `current.grid.members`; what sees one current
//! (seeds, figures) sees their mean, and the evaluator costs every path in every member
//! (`evaluation::ensemble`).

use std::sync::Arc;

use super::grid::Grid;
use super::levels::Levels;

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

/// A 3-D ensemble's members' mean (MODEL.md §19, §20): level by level, [`mean`].
pub fn mean_levels(members: &[Arc<Levels>]) -> Levels {
    let grids = (0..members[0].grids.len())
        .map(|k| {
            let level: Vec<Arc<Grid>> = members.iter().map(|l| l.grids[k].clone()).collect();
            Arc::new(mean(&level))
        })
        .collect();
    Levels {
        depths_m: members[0].depths_m.clone(),
        grids,
    }
}

/// Whether a 3-D `member` shares `first`'s depths and, level by level, its grid, time
/// axis and land ([`check_member`]).
pub fn check_member_levels(first: &Levels, member: &Levels) -> Result<(), String> {
    if member.depths_m != first.depths_m {
        return Err(format!(
            "the first member's depth levels ({} at the same depths)",
            first.depths_m.len()
        ));
    }
    (first.grids.iter().zip(&member.grids)).try_for_each(|(a, b)| check_member(a, b))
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
