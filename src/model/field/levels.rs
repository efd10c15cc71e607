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

    /// How close `(p, z)` comes to a change of [`Levels::is_land`], in cell widths (MODEL.md
    /// §12's margins): the bracketing levels' land margins (and, near land, the distance to
    /// the nearest level, where the bracketing levels change), and the distance to the
    /// deepest level (metres over `cell_m`), below which is the floor.
    pub fn land_margin(&self, p: [f64; 2], z: f64, cell_m: f64) -> f64 {
        let to = |d: f64| (z - d).abs() / cell_m;
        let floor = to(self.depths_m[self.depths_m.len() - 1]);
        let Some((a, b, _)) = self.bracket(z) else {
            return floor;
        };
        let land = self.grids[a]
            .land_margin(p)
            .min(self.grids[b].land_margin(p));
        if land.is_finite() {
            let level = self
                .depths_m
                .iter()
                .map(|&d| to(d))
                .fold(f64::INFINITY, f64::min);
            land.min(level).min(floor)
        } else {
            floor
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
