//! The local equirectangular projection about `domain.origin_lonlat` (MODEL.md §15): how a
//! scenario's cells meet a geographic grid, and how lon/lat in a scenario or an export
//! become cells and back. Over a domain of a few hundred kilometres its distortion is far
//! below an ocean model's resolution, and being affine in each axis it keeps bilinear
//! interpolation in lon/lat the same as bilinear interpolation in cells.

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
}
