//! A z-level grid in 3-D (MODEL.md §19): one 2-D [`Grid`] per depth level of the file, read
//! with the reader every layout already has, and the levels' depths. Between two levels the
//! current is linear in depth; above the shallowest it is the shallowest's; below the
//! deepest, and wherever either bracketing level's cell has a land corner (the 8 corners of
//! §19), there is none: the sea floor is where the model's values stop.

use std::sync::Arc;

use super::grid::Grid;

#[derive(Debug, Clone, PartialEq)]
pub struct Levels {
    /// Depth of each level, metres, positive down, strictly increasing.
    pub depths_m: Vec<f64>,
    /// The grid of each level: the same nodes, frames and origin.
    pub grids: Vec<Arc<Grid>>,
}

impl Levels {
    /// The two levels about `z` and the weight of the second: `(k, k, 0)` above the first
    /// level; `None` below the last.
    #[inline]
    fn bracket(&self, z: f64) -> Option<(usize, usize, f64)> {
        let d = &self.depths_m;
        if z <= d[0] {
            return Some((0, 0, 0.0));
        }
        let k = d.partition_point(|&x| x <= z);
        if k == d.len() {
            // At the deepest level exactly, or below it.
            return (z == d[k - 1]).then_some((k - 1, k - 1, 0.0));
        }
        Some((k - 1, k, (z - d[k - 1]) / (d[k] - d[k - 1])))
    }

    /// The current at `p` (cells), depth `z` (m), time `t_s`; `None` over land or below the
    /// deepest level.
    #[inline]
    pub fn sample(&self, t_s: f64, p: [f64; 2], z: f64) -> Option<[f64; 2]> {
        let (a, b, w) = self.bracket(z)?;
        let ca = self.grids[a].sample(t_s, p)?;
        if a == b {
            return Some(ca);
        }
        let cb = self.grids[b].sample(t_s, p)?;
        Some([(1.0 - w) * ca[0] + w * cb[0], (1.0 - w) * ca[1] + w * cb[1]])
    }

    /// Whether there is no current at `(p, z)`: land at a bracketing level, or below the
    /// deepest (time plays no part: a node missing at any frame is land at every frame).
    pub fn is_land(&self, p: [f64; 2], z: f64) -> bool {
        match self.bracket(z) {
            None => true,
            Some((a, b, _)) => self.grids[a].is_land(p) || self.grids[b].is_land(p),
        }
    }

    pub fn is_steady(&self) -> bool {
        self.grids.iter().all(|g| g.is_steady())
    }

    /// The fastest current of any level and frame, m/s.
    pub fn peak_speed_mps(&self) -> f64 {
        self.grids
            .iter()
            .map(|g| g.peak_speed_mps())
            .fold(0.0, f64::max)
    }
}
