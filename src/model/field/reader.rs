//! Which reader a forecast file takes (MODEL.md §15, §17): a curvilinear grid or a C-grid
//! `cgrid`'s, every other `netcdf`'s. It opens the file, asks `cgrid` first and hands the
//! rest to `netcdf`, so that neither reader calls the other: `cgrid` uses `netcdf`'s file
//! helpers, and `netcdf` knows nothing of `cgrid`.

use std::path::Path;

use sha2::{Digest, Sha256};

use super::grid::Grid;
use super::netcdf::{self, GridError, GridInfo, GridRequest, err, open};

/// The grid `req` asks for, from its files.
pub fn read(req: &GridRequest) -> Result<Grid, GridError> {
    let Some(first_path) = req.files.first() else {
        return Err(err(
            "current.grid.file",
            "a file, or a list of at least one",
        ));
    };
    let mut hash = Sha256::new();
    let file = open(first_path, Some(&mut hash))?;
    if let Some(g) = super::cgrid::read_if_curvilinear(req, &file, &mut hash)? {
        return Ok(g);
    }
    netcdf::read_rectilinear(req, &file, hash)
}

/// The member dimension of `req`'s first file (MODEL.md §20), its name and count, where
/// its velocity variables have one.
pub fn member_axis(req: &GridRequest) -> Result<Option<(String, usize)>, GridError> {
    let Some(first_path) = req.files.first() else {
        return Ok(None);
    };
    let file = open(first_path, None)?;
    let (un, _) = netcdf::velocity_names(&file, req.u.as_deref(), req.v.as_deref())?;
    let u = (file.variable(&un)).map_err(|e| err("current.grid.u", e.to_string()))?;
    let lay = netcdf::layout_of(&file, u, None)?;
    Ok(lay.member.map(|m| (m.name, m.count)))
}

/// What a user checks before writing a scenario for a file: `asdplan grid-info`.
pub fn inspect(path: &Path, depth_index: usize) -> Result<GridInfo, GridError> {
    // No scenario is involved: a file that cannot be opened is named, not a scenario key.
    let file = open(path, None).map_err(|e| err("file", e.message))?;
    let variables = netcdf::variable_lines(&file)?;
    if let Some(info) = super::cgrid::inspect(&file, path, depth_index, &variables)? {
        return Ok(info);
    }
    netcdf::inspect_rectilinear(&file, path, depth_index, variables)
}
