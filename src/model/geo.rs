//! Where a scenario's cells are on the globe: the local equirectangular projection about
//! `domain.origin_lonlat` (MODEL.md §15), or a forecast's own map projection (§17).
//!
//! The first is how a scenario's cells meet a geographic grid. Over a domain of a few
//! hundred kilometres its distortion is far below an ocean model's resolution, and being
//! affine in each axis it keeps bilinear interpolation in lon/lat the same as bilinear
//! interpolation in cells. On a projected grid with a CF `grid_mapping` the cells are the
//! grid's X/Y, and lon/lat go through that projection instead ([`Georef::Mapped`]).

use crate::model::mapping::Mapping;

/// The lon/lat range of points `[lon, lat]`: `[[lon_min, lon_max], [lat_min, lat_max]]`,
/// `None` for none.
pub fn lonlat_range(points: &[[f64; 2]]) -> Option<[[f64; 2]; 2]> {
    if points.is_empty() {
        return None;
    }
    let r = |k: usize| {
        let lo = points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let hi = points
            .iter()
            .map(|p| p[k])
            .fold(f64::NEG_INFINITY, f64::max);
        [lo, hi]
    };
    Some([r(0), r(1)])
}

/// Earth's mean radius, m (MODEL.md §15).
pub const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// The geographic point of cell (0, 0) and the metres per cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    pub lon0: f64,
    pub lat0: f64,
    pub cell_size_m: f64,
}

impl Projection {
    /// Metres per degree of longitude and of latitude at the origin.
    fn metres_per_degree(&self) -> (f64, f64) {
        let k = EARTH_RADIUS_M * std::f64::consts::PI / 180.0;
        (k * self.lat0.to_radians().cos(), k)
    }

    /// `(lon, lat)` degrees of the point at `(x, y)` cells.
    pub fn to_lonlat(&self, p: [f64; 2]) -> [f64; 2] {
        let (mx, my) = self.metres_per_degree();
        [
            self.lon0 + p[0] * self.cell_size_m / mx,
            self.lat0 + p[1] * self.cell_size_m / my,
        ]
    }

    /// `(x, y)` cells of the point at `(lon, lat)` degrees (the inverse of
    /// [`Projection::to_lonlat`]); longitudes are taken within 180 degrees of the origin's.
    pub fn to_cells(&self, q: [f64; 2]) -> [f64; 2] {
        let (mx, my) = self.metres_per_degree();
        let dlon = (q[0] - self.lon0 + 540.0).rem_euclid(360.0) - 180.0;
        [
            dlon * mx / self.cell_size_m,
            (q[1] - self.lat0) * my / self.cell_size_m,
        ]
    }

    /// Cells per degree of longitude and of latitude: a geographic grid axis in cells is
    /// `(value - origin) * this`.
    pub fn cells_per_degree(&self) -> (f64, f64) {
        let (mx, my) = self.metres_per_degree();
        (mx / self.cell_size_m, my / self.cell_size_m)
    }
}

/// How cells become lon/lat and back: every conversion of a scenario, a result or an export
/// goes through one of these.
#[derive(Debug, Clone, PartialEq)]
pub enum Georef {
    /// §15's equirectangular about `domain.origin_lonlat`.
    Local(Projection),
    /// §17: the grid's map projection, cell (0, 0) at `origin_xy` metres on its axes.
    Mapped {
        mapping: Mapping,
        origin_xy: [f64; 2],
        cell_size_m: f64,
    },
}

impl Georef {
    /// §15's frame about `[lon, lat]` of cell (0, 0).
    pub fn local(origin_lonlat: [f64; 2], cell_size_m: f64) -> Georef {
        Georef::Local(Projection {
            lon0: origin_lonlat[0],
            lat0: origin_lonlat[1],
            cell_size_m,
        })
    }

    /// What a result records places it again: the mapping's PROJ definition and
    /// `origin_xy` where there is one, else the origin; `None` with neither.
    pub fn from_record(
        proj: Option<&str>,
        origin_xy: Option<[f64; 2]>,
        origin_lonlat: Option<[f64; 2]>,
        cell_size_m: f64,
    ) -> Result<Option<Georef>, String> {
        Ok(match (proj, origin_lonlat) {
            (Some(def), _) => Some(Georef::Mapped {
                mapping: Mapping::from_proj(def, "the result's grid mapping")?,
                origin_xy: origin_xy.unwrap_or([0.0, 0.0]),
                cell_size_m,
            }),
            (None, Some(o)) => Some(Georef::local(o, cell_size_m)),
            (None, None) => None,
        })
    }

    /// The PROJ definition of a mapped frame.
    pub fn proj_definition(&self) -> Option<&str> {
        match self {
            Georef::Local(_) => None,
            Georef::Mapped { mapping, .. } => Some(mapping.definition()),
        }
    }

    /// `(lon, lat)` degrees of the point at `(x, y)` cells.
    pub fn to_lonlat(&self, p: [f64; 2]) -> Result<[f64; 2], String> {
        match self {
            Georef::Local(proj) => Ok(proj.to_lonlat(p)),
            Georef::Mapped {
                mapping,
                origin_xy,
                cell_size_m,
            } => mapping.inverse([
                origin_xy[0] + p[0] * cell_size_m,
                origin_xy[1] + p[1] * cell_size_m,
            ]),
        }
    }

    /// `(x, y)` cells of the point at `(lon, lat)` degrees.
    pub fn to_cells(&self, q: [f64; 2]) -> Result<[f64; 2], String> {
        match self {
            Georef::Local(proj) => Ok(proj.to_cells(q)),
            Georef::Mapped {
                mapping,
                origin_xy,
                cell_size_m,
            } => {
                let [x, y] = mapping.forward(q)?;
                Ok([
                    (x - origin_xy[0]) / cell_size_m,
                    (y - origin_xy[1]) / cell_size_m,
                ])
            }
        }
    }

    /// The angle (degrees, clockwise) from the cells' +y axis to true north at `p`: 0 in
    /// §15's frame, the grid's convergence on a projected one. A heading on the grid minus
    /// this is a true bearing.
    pub fn north_deg(&self, p: [f64; 2]) -> Result<f64, String> {
        match self {
            Georef::Local(_) => Ok(0.0),
            Georef::Mapped {
                mapping,
                origin_xy,
                cell_size_m,
            } => mapping
                .north_angle([
                    origin_xy[0] + p[0] * cell_size_m,
                    origin_xy[1] + p[1] * cell_size_m,
                ])
                .map(f64::to_degrees),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_degree_of_latitude_is_r_pi_over_180() {
        let p = Projection {
            lon0: -70.5,
            lat0: 38.0,
            cell_size_m: 1000.0,
        };
        let k = 6_371_008.8 * std::f64::consts::PI / 180.0 / 1000.0; // 111.195 cells
        let q = p.to_lonlat([0.0, k]);
        assert!((q[1] - 39.0).abs() < 1e-12 && (q[0] + 70.5).abs() < 1e-12);
        // A degree of longitude at 38 N is cos(38 deg) of that.
        let q = p.to_lonlat([k * 38f64.to_radians().cos(), 0.0]);
        assert!((q[0] + 69.5).abs() < 1e-12, "{q:?}");
        let c = p.to_cells([-69.5, 39.0]);
        assert!((c[0] - k * 38f64.to_radians().cos()).abs() < 1e-9 && (c[1] - k).abs() < 1e-9);
    }

    #[test]
    fn round_trip_and_the_antimeridian() {
        let p = Projection {
            lon0: 179.5,
            lat0: -10.0,
            cell_size_m: 500.0,
        };
        for cell in [[0.0, 0.0], [150.0, 80.0], [300.0, -20.0]] {
            let back = p.to_cells(p.to_lonlat(cell));
            assert!((back[0] - cell[0]).abs() < 1e-8 && (back[1] - cell[1]).abs() < 1e-8);
        }
        // 179.9 E and 179.9 W are 0.2 degrees apart, not 359.8.
        let a = p.to_cells([-179.9, -10.0]);
        assert!(a[0] > 0.0 && a[0] < 200.0, "{a:?}");
    }

    #[test]
    fn a_mapped_frame_places_cells_at_origin_xy_on_the_grid() {
        let def = "+proj=stere +lat_0=90 +lat_ts=60 +lon_0=70 +R=6371000";
        let g = Georef::from_record(Some(def), Some([-3e5, -2e6]), None, 800.0)
            .unwrap()
            .unwrap();
        let Georef::Mapped { mapping, .. } = &g else {
            panic!()
        };
        // Cell (10, 20) is X = -3e5 + 8000, Y = -2e6 + 16000 on the projection's axes.
        let ll = g.to_lonlat([10.0, 20.0]).unwrap();
        let xy = mapping.forward(ll).unwrap();
        assert!((xy[0] - (-3e5 + 8000.0)).abs() < 1e-6 && (xy[1] - (-2e6 + 16000.0)).abs() < 1e-6);
        let back = g.to_cells(ll).unwrap();
        assert!((back[0] - 10.0).abs() < 1e-9 && (back[1] - 20.0).abs() < 1e-9);
        // lon_0 = 70 runs up the grid's +Y through X = 0; west of it north leans to +X.
        assert!(g.north_deg([0.0, 0.0]).unwrap() > 0.0);
        assert_eq!(
            Georef::local([1.0, 2.0], 5.0).north_deg([3.0, 4.0]),
            Ok(0.0)
        );
    }
}
