//! The files a command leaves behind: every run's outputs are built in memory as a list of
//! [`Artifact`]s by the one function that knows that kind of run (`report::plan_artifacts`,
//! `report::graph_artifacts`, `montecarlo::summary_artifacts`, `compare::artifacts`), then
//! written here, each atomically. The command prints the names it wrote from the same list,
//! so what it says always matches what it did, and a failure while rendering leaves no file.

pub mod export;
pub mod plot;
pub mod report;
pub mod spread;

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

/// `h:mm:ss` of a duration in seconds.
pub fn hms(seconds: f64) -> String {
    let s = seconds.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

#[derive(Debug, thiserror::Error)]
/// The I/O error is part of the message, not a chained source, so `{:#}` prints it once.
#[error("{}: cannot write the file: {cause}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    pub cause: std::io::Error,
}

/// One output file: its name within the run's folder and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Artifact {
    pub name: String,
    pub bytes: Vec<u8>,
}

impl Artifact {
    pub fn new(name: impl Into<String>, bytes: impl Into<Vec<u8>>) -> Artifact {
        Artifact {
            name: name.into(),
            bytes: bytes.into(),
        }
    }

    /// `value` as pretty JSON with a final newline.
    pub fn json(name: impl Into<String>, value: &impl Serialize) -> Artifact {
        Artifact::new(name, json_text(value))
    }
}

/// Pretty JSON with a final newline.
pub fn json_text(value: &impl Serialize) -> String {
    // Serialising our own records cannot fail: they hold no maps with non-string keys and
    // no types whose Serialize errors; non-finite floats become null.
    let mut text = serde_json::to_string_pretty(value).unwrap_or_else(|e| format!("\"{e}\""));
    text.push('\n');
    text
}

/// Creates `dir` and writes every artifact into it, each atomically.
pub fn write_all(dir: &Path, artifacts: &[Artifact]) -> Result<(), WriteError> {
    create_dir(dir)?;
    for a in artifacts {
        write_atomic(&dir.join(&a.name), &a.bytes)?;
    }
    Ok(())
}

/// [`write_all`], then the [`describe`] line of what was written.
pub fn write_listed(dir: &Path, artifacts: &[Artifact]) -> Result<String, WriteError> {
    write_all(dir, artifacts)?;
    Ok(describe(dir, artifacts))
}

/// `DIR/{a, b, c}` for the message that names what a command wrote, and which figures were
/// drawn only in part, and why (`plot::incomplete`).
pub fn describe(dir: &Path, artifacts: &[Artifact]) -> String {
    let names: Vec<&str> = artifacts.iter().map(|a| a.name.as_str()).collect();
    let partial: Vec<String> = (artifacts.iter())
        .filter(|a| a.name.ends_with(".svg"))
        .filter_map(|a| plot::incomplete(&a.bytes).map(|why| format!("{} ({why})", a.name)))
        .collect();
    let listed = format!("{}/{{{}}}", dir.display(), names.join(", "));
    if partial.is_empty() {
        listed
    } else {
        format!("{listed}; drawn only in part: {}", partial.join(", "))
    }
}

pub fn create_dir(dir: &Path) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|cause| WriteError {
        path: dir.to_owned(),
        cause,
    })
}

/// Writes `value` as pretty JSON (with a final newline) to `path`, atomically.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), WriteError> {
    write_atomic(path, json_text(value).as_bytes())
}

/// Writes `bytes` to `path` through a temporary file in the same folder, then renames it.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |cause| WriteError {
        path: path.to_owned(),
        cause,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // tempfile's error names its temporary file, which the user never asked for: keep the
    // cause, say it of the file they named.
    let mut tmp = tempfile::Builder::new()
        .prefix(".asdplan-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| {
            err(match e.kind() {
                std::io::ErrorKind::NotFound => std::io::Error::new(
                    e.kind(),
                    format!("its folder {} does not exist", dir.display()),
                ),
                kind => std::io::Error::from(kind),
            })
        })?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    // tempfile creates 0600; results are ordinary files for anyone to read.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(err)?;
    }
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_every_artifact_and_names_them() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run");
        let a = [
            Artifact::new("a.txt", "x"),
            Artifact::json("b.json", &serde_json::json!({"k": 1})),
        ];
        write_all(&out, &a).unwrap();
        assert_eq!(std::fs::read_to_string(out.join("a.txt")).unwrap(), "x");
        assert_eq!(
            std::fs::read_to_string(out.join("b.json")).unwrap(),
            "{\n  \"k\": 1\n}\n"
        );
        assert_eq!(
            describe(&out, &a),
            format!("{}/{{a.txt, b.json}}", out.display())
        );
    }

    #[test]
    fn a_write_error_names_the_file_and_its_cause_once() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing").join("f.txt");
        let e = write_atomic(&p, b"x").unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with(&format!("{}: cannot write the file: ", p.display())));
        // The cause is printed in the message, not again as a `source` in the chain, and
        // the temporary file's name is not.
        assert!(std::error::Error::source(&e).is_none());
        assert!(text.ends_with("does not exist"), "{text}");
        assert!(!text.contains(".asdplan-"), "{text}");
    }
}
