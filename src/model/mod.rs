//! The model layer: what a planning problem is. Scenario files in, validated data out
//! ([`scenario`]); the current ([`field`]: vortices, background, gridded NetCDF forecasts);
//! paths from control points ([`spline`]); the gene encodings of the FS, CC and ASD schemes
//! ([`schemes`], whose open scheme's reach bounds a path's length, [`reach`]); where cells are on the globe ([`geo`], with a forecast's map projection in
//! [`mapping`]); a scenario skeleton for a forecast file ([`skeleton`]); and the one helper
//! that checks a setting ([`setting`]). Nothing here evaluates, plans or writes.

pub mod endurance;
pub mod field;
pub mod geo;
pub mod mapping;
pub mod reach;
pub mod scenario;
pub mod schemes;
pub mod setting;
pub mod skeleton;
pub mod spline;
pub mod water;
