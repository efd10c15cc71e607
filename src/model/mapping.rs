//! A grid's map projection (MODEL.md §17): the CF `grid_mapping` of a projected forecast, as
//! a PROJ definition, so that lon/lat in a scenario become the grid's X/Y and outputs go back.
//!
//! The projection formulas are proj4rs's (a Rust port of PROJ), not ours; this module only
//! translates CF's attribute names into a PROJ string (the table of CF Appendix F), picks the
//! figure of the earth, and keeps the geographic side on the projection's own ellipsoid so
//! that no datum shift is ever applied: a forecast's X/Y and its lon/lat are one datum.

use std::fmt;
use std::sync::Arc;

use proj4rs::proj::Proj;

/// The CF sphere used when a mapping gives no figure of the earth and no PROJ string: the
/// 6 371 229 m sphere of the CF/UDUNITS tool chain (NetCDF-Java, GRIB's shape 6).
pub const CF_DEFAULT_RADIUS_M: f64 = 6_371_229.0;

/// The `grid_mapping_name`s read from CF attributes (MODEL.md §17).
pub const SUPPORTED: [&str; 8] = [
    "polar_stereographic",
    "stereographic",
    "lambert_conformal_conic",
    "transverse_mercator",
    "mercator",
    "lambert_azimuthal_equal_area",
    "albers_conical_equal_area",
    "latitude_longitude",
];

/// An attribute of a grid-mapping variable, as the file stores it.
#[derive(Debug, Clone, PartialEq)]
pub enum CfValue {
    Text(String),
    Numbers(Vec<f64>),
}

/// Why a grid mapping cannot be used: the attribute at fault and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{attribute}: {message}")]
pub struct MappingError {
    pub attribute: String,
    pub message: String,
}

fn fail(attribute: &str, message: impl Into<String>) -> MappingError {
    MappingError {
        attribute: attribute.to_owned(),
        message: message.into(),
    }
}

/// What a grid mapping variable defines: a projection, or plain lon/lat
/// (`latitude_longitude`, where §15's frame applies as on any geographic grid).
pub enum Defined {
    Projected(Mapping),
    Geographic,
}

/// A projection between lon/lat (degrees, on its own ellipsoid) and X/Y (metres).
#[derive(Clone)]
pub struct Mapping {
    /// The PROJ definition, as built from CF or as the file gave it: what results record.
    definition: String,
    /// What defined it: `polar_stereographic (CF)`, `PROJ string (proj4)`, ...
    source: String,
    /// Shared: a projection is a kilobyte, and a mapping travels with every scenario clone.
    proj: Arc<Proj>,
    /// Lon/lat on the projection's own ellipsoid, without a datum: no shift is applied.
    geographic: Arc<Proj>,
}

impl fmt::Debug for Mapping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Mapping({})", self.definition)
    }
}

impl PartialEq for Mapping {
    fn eq(&self, other: &Mapping) -> bool {
        self.definition == other.definition
    }
}

impl Mapping {
    /// A mapping from a PROJ string (`+proj=stere +lat_0=90 ...`); `source` says where it
    /// came from, for reports.
    pub fn from_proj(definition: &str, source: &str) -> Result<Mapping, String> {
        let definition = definition.trim().to_owned();
        let proj = Proj::from_proj_string(&definition)
            .map_err(|e| format!("`{definition}` is not a PROJ string proj4rs can use: {e}"))?;
        if proj.is_geocent() {
            return Err(format!(
                "`{definition}` is geocentric, not a map projection"
            ));
        }
        let (a, b) = proj.ellipse_parameters();
        let geographic = Proj::from_proj_string(&format!("+proj=longlat +a={a} +b={b}"))
            .map_err(|e| format!("the ellipsoid of `{definition}`: {e}"))?;
        Ok(Mapping {
            definition,
            source: source.to_owned(),
            proj: Arc::new(proj),
            geographic: Arc::new(geographic),
        })
    }

    /// The mapping a CF grid-mapping variable defines (`attr` gives its attributes by
    /// name): from its CF parameters, or from its PROJ string attribute where the CF
    /// parameters are absent or say nothing of the earth's figure.
    pub fn from_cf(attr: &dyn Fn(&str) -> Option<CfValue>) -> Result<Defined, MappingError> {
        let text = |k: &str| match attr(k) {
            Some(CfValue::Text(s)) => Some(s),
            _ => None,
        };
        let proj_string = ["proj4", "proj4_string", "proj4text"]
            .iter()
            .find_map(|k| text(k).map(|s| (*k, s)));
        let from_string = |(key, s): (&str, String)| {
            let m = Mapping::from_proj(&s, &format!("PROJ string ({key})"))
                .map_err(|m| fail(key, m))?;
            Ok(if m.proj.is_latlong() {
                Defined::Geographic
            } else {
                Defined::Projected(m)
            })
        };
        let Some(name) = text("grid_mapping_name") else {
            return match proj_string {
                Some(p) => from_string(p),
                None => Err(fail(
                    "grid_mapping_name",
                    "missing, and no proj4, proj4_string or proj4text attribute either",
                )),
            };
        };
        let figure = figure_of_earth(attr)?;
        if figure.is_none()
            && let Some(p) = proj_string
        {
            return from_string(p);
        }
        if name == "latitude_longitude" {
            return Ok(Defined::Geographic);
        }
        let earth = figure.unwrap_or_else(|| format!("+R={CF_DEFAULT_RADIUS_M}"));
        let definition = format!("{} {earth} +units=m +no_defs", cf_projection(&name, attr)?);
        Mapping::from_proj(&definition, &format!("{name} (CF)"))
            .map(Defined::Projected)
            .map_err(|m| fail("grid_mapping_name", m))
    }

    /// The PROJ definition (what a result records, so that an export can rebuild it).
    pub fn definition(&self) -> &str {
        &self.definition
    }

    /// What defined it, for reports.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// `[X, Y]` metres of `[lon, lat]` degrees.
    pub fn forward(&self, lonlat: [f64; 2]) -> Result<[f64; 2], String> {
        let mut p = (lonlat[0].to_radians(), lonlat[1].to_radians(), 0.0);
        let ok = proj4rs::transform::transform(&self.geographic, &self.proj, &mut p);
        match ok {
            Ok(()) if p.0.is_finite() && p.1.is_finite() => Ok([p.0, p.1]),
            _ => Err(format!(
                "[{}, {}] cannot be projected by `{}`",
                lonlat[0], lonlat[1], self.definition
            )),
        }
    }

    /// `[lon, lat]` degrees of `[X, Y]` metres.
    pub fn inverse(&self, xy: [f64; 2]) -> Result<[f64; 2], String> {
        let mut p = (xy[0], xy[1], 0.0);
        let ok = proj4rs::transform::transform(&self.proj, &self.geographic, &mut p);
        match ok {
            Ok(()) if p.0.is_finite() && p.1.is_finite() => {
                Ok([p.0.to_degrees(), p.1.to_degrees()])
            }
            _ => Err(format!(
                "[{}, {}] m is outside where `{}` is defined",
                xy[0], xy[1], self.definition
            )),
        }
    }

    /// The angle (radians, clockwise) from the grid's +Y axis to true north at `xy`: what
    /// turns eastward/northward components into the grid's X/Y (MODEL.md §17). Taken from
    /// the projection of a step of 1e-5 degrees north, centred on the point.
    pub fn north_angle(&self, xy: [f64; 2]) -> Result<f64, String> {
        let [lon, lat] = self.inverse(xy)?;
        let h = 1e-5;
        let (lo, hi) = if lat + h >= 90.0 {
            (lat - 2.0 * h, lat)
        } else if lat - h <= -90.0 {
            (lat, lat + 2.0 * h)
        } else {
            (lat - h, lat + h)
        };
        let a = self.forward([lon, lo])?;
        let b = self.forward([lon, hi])?;
        Ok((b[0] - a[0]).atan2(b[1] - a[1]))
    }
}

/// The figure of the earth as PROJ parameters, or `None` where the mapping gives none.
fn figure_of_earth(attr: &dyn Fn(&str) -> Option<CfValue>) -> Result<Option<String>, MappingError> {
    let num = |k: &str| number(attr, k);
    let positive = |k: &str| -> Result<Option<f64>, MappingError> {
        match num(k)? {
            Some(x) if x > 0.0 => Ok(Some(x)),
            Some(x) => Err(fail(k, format!("a length > 0 in metres, got {x}"))),
            None => Ok(None),
        }
    };
    if let Some(r) = positive("earth_radius")? {
        return Ok(Some(format!("+R={r}")));
    }
    let Some(a) = positive("semi_major_axis")? else {
        return Ok(None);
    };
    if let Some(b) = positive("semi_minor_axis")? {
        if b > a {
            return Err(fail(
                "semi_minor_axis",
                format!("at most semi_major_axis ({a}), got {b}"),
            ));
        }
        return Ok(Some(format!("+a={a} +b={b}")));
    }
    match num("inverse_flattening")? {
        // CF: an inverse flattening of 0 is a sphere.
        Some(0.0) => Ok(Some(format!("+R={a}"))),
        Some(rf) if rf > 1.0 => Ok(Some(format!("+a={a} +rf={rf}"))),
        Some(rf) => Err(fail(
            "inverse_flattening",
            format!("0 (a sphere) or a number > 1, got {rf}"),
        )),
        None => Ok(Some(format!("+R={a}"))),
    }
}

/// The attribute's first number (CF stores scalars as one-element arrays).
fn number(attr: &dyn Fn(&str) -> Option<CfValue>, key: &str) -> Result<Option<f64>, MappingError> {
    match attr(key) {
        None => Ok(None),
        Some(CfValue::Numbers(v)) => match v.first() {
            Some(x) if x.is_finite() => Ok(Some(*x)),
            _ => Err(fail(key, "a finite number")),
        },
        Some(CfValue::Text(s)) => Err(fail(key, format!("a number, got the text `{s}`"))),
    }
}

/// The PROJ projection of a CF `grid_mapping_name` and its parameters (CF Appendix F).
fn cf_projection(
    name: &str,
    attr: &dyn Fn(&str) -> Option<CfValue>,
) -> Result<String, MappingError> {
    let num = |k: &str| number(attr, k);
    let need = |k: &str| num(k)?.ok_or_else(|| fail(k, format!("missing; {name} needs it")));
    let mut p = Vec::new();
    let mut put = |key: &str, value: Option<f64>| {
        if let Some(x) = value {
            p.push(format!("+{key}={x}"));
        }
    };
    let parallels = || -> Result<Vec<f64>, MappingError> {
        match attr("standard_parallel") {
            Some(CfValue::Numbers(v)) if !v.is_empty() && v.iter().all(|x| x.is_finite()) => Ok(v),
            None => Err(fail(
                "standard_parallel",
                format!("missing; {name} needs it"),
            )),
            _ => Err(fail("standard_parallel", "one or two finite latitudes")),
        }
    };
    let head = match name {
        "polar_stereographic" => {
            let lat0 = need("latitude_of_projection_origin")?;
            if lat0.abs() != 90.0 {
                return Err(fail(
                    "latitude_of_projection_origin",
                    format!("+90 or -90 for polar_stereographic, got {lat0}"),
                ));
            }
            put("lat_0", Some(lat0));
            let lon0 = match num("straight_vertical_longitude_from_pole")? {
                Some(x) => x,
                None => need("longitude_of_projection_origin")?,
            };
            put("lon_0", Some(lon0));
            match (
                num("standard_parallel")?,
                num("scale_factor_at_projection_origin")?,
            ) {
                (Some(ts), _) => put("lat_ts", Some(ts)),
                (None, Some(k)) => put("k_0", Some(k)),
                (None, None) => {
                    return Err(fail(
                        "standard_parallel",
                        "missing, and no scale_factor_at_projection_origin either",
                    ));
                }
            }
            "stere"
        }
        "stereographic" => {
            put("lat_0", Some(need("latitude_of_projection_origin")?));
            put("lon_0", Some(need("longitude_of_projection_origin")?));
            put(
                "k_0",
                Some(num("scale_factor_at_projection_origin")?.unwrap_or(1.0)),
            );
            "stere"
        }
        "lambert_conformal_conic" | "albers_conical_equal_area" => {
            let sp = parallels()?;
            put("lat_1", Some(sp[0]));
            put("lat_2", Some(*sp.get(1).unwrap_or(&sp[0])));
            put("lat_0", Some(need("latitude_of_projection_origin")?));
            put("lon_0", Some(need("longitude_of_central_meridian")?));
            if name == "lambert_conformal_conic" {
                "lcc"
            } else {
                "aea"
            }
        }
        "transverse_mercator" => {
            put("lat_0", Some(need("latitude_of_projection_origin")?));
            put("lon_0", Some(need("longitude_of_central_meridian")?));
            put(
                "k_0",
                Some(num("scale_factor_at_central_meridian")?.unwrap_or(1.0)),
            );
            "tmerc"
        }
        "mercator" => {
            put("lon_0", Some(need("longitude_of_projection_origin")?));
            match (
                num("standard_parallel")?,
                num("scale_factor_at_projection_origin")?,
            ) {
                (Some(ts), _) => put("lat_ts", Some(ts)),
                (None, k) => put("k_0", Some(k.unwrap_or(1.0))),
            }
            "merc"
        }
        "lambert_azimuthal_equal_area" => {
            put("lat_0", Some(need("latitude_of_projection_origin")?));
            put("lon_0", Some(need("longitude_of_projection_origin")?));
            "laea"
        }
        other => {
            return Err(fail(
                "grid_mapping_name",
                format!(
                    "`{other}` is not supported; supported: {}",
                    SUPPORTED.join(", ")
                ),
            ));
        }
    };
    put("x_0", Some(num("false_easting")?.unwrap_or(0.0)));
    put("y_0", Some(num("false_northing")?.unwrap_or(0.0)));
    Ok(format!("+proj={head} {}", p.join(" ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cf<'a>(pairs: &'a [(&'a str, CfValue)]) -> impl Fn(&str) -> Option<CfValue> + 'a {
        move |k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.clone())
    }
    fn n(x: f64) -> CfValue {
        CfValue::Numbers(vec![x])
    }
    fn t(s: &str) -> CfValue {
        CfValue::Text(s.into())
    }

    #[test]
    fn norkyst_polar_stereographic_from_cf_and_from_its_proj4_agree() {
        let attrs = [
            ("grid_mapping_name", t("polar_stereographic")),
            ("latitude_of_projection_origin", n(90.0)),
            ("straight_vertical_longitude_from_pole", n(70.0)),
            ("standard_parallel", n(60.0)),
            ("false_easting", n(3192800.0)),
            ("false_northing", n(1784000.0)),
            ("semi_major_axis", n(6378137.0)),
            ("inverse_flattening", n(298.257223563)),
        ];
        let Defined::Projected(a) = Mapping::from_cf(&cf(&attrs)).unwrap() else {
            panic!("projected")
        };
        let b = Mapping::from_proj(
            "+proj=stere +ellps=WGS84 +lat_0=90.0 +lat_ts=60.0 +x_0=3192800 +y_0=1784000 +lon_0=70",
            "test",
        )
        .unwrap();
        for q in [[5.0, 60.0], [15.3, 68.9], [-2.0, 58.5]] {
            let (p, r) = (a.forward(q).unwrap(), b.forward(q).unwrap());
            assert!(
                (p[0] - r[0]).abs() < 1e-6 && (p[1] - r[1]).abs() < 1e-6,
                "{p:?} {r:?}"
            );
            let back = a.inverse(p).unwrap();
            assert!((back[0] - q[0]).abs() < 1e-10 && (back[1] - q[1]).abs() < 1e-10);
        }
        // On the central meridian, below the pole on the grid, north is straight up +Y.
        let xy = a.forward([70.0, 60.0]).unwrap();
        assert!(a.north_angle(xy).unwrap().abs() < 1e-9);
        // 90 degrees east of it, north points along -X.
        let xy = a.forward([160.0, 60.0]).unwrap();
        let turn = a.north_angle(xy).unwrap();
        assert!((turn + std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{turn}");
    }

    #[test]
    fn the_figure_of_the_earth_and_the_proj_string_fallback() {
        let base = |extra: Vec<(&'static str, CfValue)>| {
            let mut v = vec![
                ("grid_mapping_name", t("transverse_mercator")),
                ("latitude_of_projection_origin", n(0.0)),
                ("longitude_of_central_meridian", n(9.0)),
                ("scale_factor_at_central_meridian", n(0.9996)),
                ("false_easting", n(500000.0)),
            ];
            v.extend(extra);
            v
        };
        let def = |v: Vec<(&'static str, CfValue)>| match Mapping::from_cf(&cf(&v)).unwrap() {
            Defined::Projected(m) => m.definition().to_owned(),
            Defined::Geographic => "geographic".into(),
        };
        assert!(def(base(vec![])).contains("+R=6371229"));
        assert!(def(base(vec![("earth_radius", n(6371000.0))])).contains("+R=6371000"));
        let e = def(base(vec![
            ("semi_major_axis", n(6378137.0)),
            ("semi_minor_axis", n(6356752.314245)),
        ]));
        assert!(e.contains("+a=6378137 +b=6356752.314245"), "{e}");
        // No figure, but the producer's PROJ string: it defines the mapping.
        let s = def(base(vec![("proj4", t("+proj=utm +zone=32 +ellps=WGS84"))]));
        assert_eq!(s, "+proj=utm +zone=32 +ellps=WGS84");
        assert_eq!(
            def(vec![("grid_mapping_name", t("latitude_longitude"))]),
            "geographic"
        );
    }

    #[test]
    fn bad_mappings_name_the_attribute() {
        let err = |v: Vec<(&'static str, CfValue)>| Mapping::from_cf(&cf(&v)).err().unwrap();
        let e = err(vec![("grid_mapping_name", t("rotated_latitude_longitude"))]);
        assert_eq!(e.attribute, "grid_mapping_name");
        assert!(
            e.message.contains("polar_stereographic, stereographic"),
            "{e}"
        );
        let e = err(vec![("grid_mapping_name", t("lambert_conformal_conic"))]);
        assert_eq!(e.attribute, "standard_parallel");
        let e = err(vec![("proj4", t("+proj=nonesuch +lat_0=1"))]);
        assert_eq!(e.attribute, "proj4");
        let e = err(vec![]);
        assert!(e.message.contains("proj4text"), "{e}");
        let e = err(vec![
            ("grid_mapping_name", t("mercator")),
            ("longitude_of_projection_origin", n(0.0)),
            ("semi_major_axis", n(-1.0)),
        ]);
        assert_eq!(e.attribute, "semi_major_axis");
        let m = Mapping::from_proj("+proj=stere +lat_0=90 +lat_ts=60 +lon_0=0 +R=6371000", "t")
            .unwrap();
        assert!(m.forward([0.0, -90.0]).is_err());
    }
}
