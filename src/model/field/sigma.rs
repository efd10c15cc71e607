//! ROMS/CROCO s-coordinates and sigma levels in 3-D (MODEL.md §19 on §17's C-grids). A
//! level's depth follows the bathymetry (CF Appendix D: `ocean_s_coordinate_g1`, `_g2`,
//! `ocean_sigma_coordinate`, with the free surface at its mean, `eta = 0`), so a level is
//! not one depth, as [`Levels`] holds. The file is read once per s-level (§17's C-grid
//! reading: averaged to rho points, rotated by `angle`), then resampled once onto fixed
//! depths, the s-levels' depths at the deepest node: node by node, linear in depth between
//! that node's own bracketing s-levels (the shallowest's value above them), and land at
//! every depth below the node's own deepest level. The result is a z-level grid, which every
//! evaluator already reads (the CPU's f64 stages, the f32 port and the shader), so §19's
//! rules hold from there on: linear between the fixed depths, the 8-corner land rule. The
//! resampling is exact for a current linear in depth; the floor is where each node's values
//! stop, rounded up to the fixed depth above it.

use std::sync::Arc;

use super::grid::{Grid, land_cells, zero_at_land};
use super::levels::Levels;

/// Each s-level's depth at each rho node of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct SCoordinate {
    /// Metres, positive down, `[k][j * nx + i]`, levels from the surface (k = 0).
    pub depths_m: Vec<Vec<f64>>,
    /// The rho grid's `xi_rho` and `eta_rho` lengths.
    pub nx: usize,
    pub ny: usize,
}

/// The vertical transform of CF's parametric coordinates, `eta = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transform {
    /// `ocean_s_coordinate_g1`: `z = depth_c s + (depth - depth_c) C`.
    G1 { depth_c: f64 },
    /// `ocean_s_coordinate_g2`: `z = depth (depth_c s + depth C) / (depth_c + depth)`.
    G2 { depth_c: f64 },
    /// `ocean_sigma_coordinate`: `z = sigma depth`.
    Sigma,
}

impl Transform {
    /// The level's depth (m, positive down) at a node `depth` m deep, for the level's `s`
    /// and stretching `c`.
    pub fn depth_m(self, s: f64, c: f64, depth: f64) -> f64 {
        let z = match self {
            Transform::G1 { depth_c } => depth_c * s + (depth - depth_c) * c,
            Transform::G2 { depth_c } => depth * (depth_c * s + depth * c) / (depth_c + depth),
            Transform::Sigma => s * depth,
        };
        -z
    }
}

impl SCoordinate {
    /// The levels' depths at every node; `s` and `c` as the file holds them (bottom
    /// first), `h` the bathymetry `[j][i]`.
    pub fn new(t: Transform, s: &[f64], c: &[f64], h: &[f64], nx: usize, ny: usize) -> Self {
        let depths_m = (0..s.len())
            .rev()
            .map(|k| h.iter().map(|&d| t.depth_m(s[k], c[k], d)).collect())
            .collect();
        SCoordinate { depths_m, nx, ny }
    }

    /// The fixed depths the levels are resampled onto: the s-levels' at the deepest node.
    fn fixed_depths(&self) -> Vec<f64> {
        let last = &self.depths_m[self.depths_m.len() - 1];
        let deepest = (0..last.len())
            .max_by(|&a, &b| last[a].total_cmp(&last[b]))
            .unwrap_or(0);
        let mut z: Vec<f64> = self.depths_m.iter().map(|l| l[deepest]).collect();
        z.dedup();
        z
    }
}

/// The s-level grids (read from the surface down, the C-grid window's nodes) resampled onto
/// fixed depths: the z-level grid of the same nodes and frames. Errors say what does not fit.
pub fn onto_depths(s: &SCoordinate, grids: &[Arc<Grid>]) -> Result<Levels, String> {
    let Some(first) = grids.first() else {
        return Err("no s-levels".into());
    };
    if grids.len() != s.depths_m.len() {
        return Err(format!(
            "{} s-levels of velocities, {} of depths",
            grids.len(),
            s.depths_m.len()
        ));
    }
    let Some(curvi) = &first.curvilinear else {
        return Err("s-coordinates are read on a ROMS/CROCO C-grid".into());
    };
    let (wx, wy, [i0, j0]) = (first.nx(), first.ny(), curvi.offset);
    if i0 + wx > s.nx || j0 + wy > s.ny {
        return Err(format!(
            "the bathymetry is {} x {} rho points, the velocities' window reaches {} x {}",
            s.nx,
            s.ny,
            i0 + wx,
            j0 + wy
        ));
    }
    let depths = s.fixed_depths();
    if depths.iter().any(|z| !z.is_finite() || *z < 0.0) || depths.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(format!(
            "the s-levels' depths at the deepest node, {depths:?}, are not finite, >= 0 and \
             increasing downwards"
        ));
    }
    let (nodes, frames, n) = (wx * wy, first.frames(), grids.len());
    let levels = depths
        .iter()
        .map(|&d| {
            let mut u = vec![0.0; frames * nodes];
            let mut v = vec![0.0; frames * nodes];
            let mut land_nodes = vec![false; nodes];
            for (node, land) in land_nodes.iter_mut().enumerate() {
                let file = (j0 + node / wx) * s.nx + i0 + node % wx;
                let col = |k: usize| s.depths_m[k][file];
                if d > col(n - 1) {
                    *land = true;
                    continue;
                }
                let (a, b, w) = if d <= col(0) {
                    (0, 0, 0.0)
                } else {
                    let k = (1..n).find(|&k| col(k) >= d).unwrap_or(n - 1);
                    (k - 1, k, (d - col(k - 1)) / (col(k) - col(k - 1)))
                };
                if grids[a].land_nodes[node] || grids[b].land_nodes[node] {
                    *land = true;
                    continue;
                }
                for f in 0..frames {
                    let i = f * nodes + node;
                    u[i] = (1.0 - w) * grids[a].u[i] + w * grids[b].u[i];
                    v[i] = (1.0 - w) * grids[a].v[i] + w * grids[b].v[i];
                }
            }
            zero_at_land(&mut u, &mut v, &land_nodes);
            Arc::new(Grid {
                land: land_cells(&land_nodes, wx, wy),
                u,
                v,
                land_nodes,
                ..(**first).clone()
            })
        })
        .collect();
    Ok(Levels {
        depths_m: depths,
        grids: levels,
    })
}
