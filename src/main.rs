//! The `asdplan` binary: parse, run, report. Exit codes: 0 when a command did its work (for
//! `plan`: found a feasible path); 3 when `plan` ran but no path it found is feasible (its
//! result, where there is one, is printed and written all the same); 2 for every error,
//! with a message that names the file and key at fault. A closed stdout (`| head`) exits
//! quietly.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let _runtime_dir = private_runtime_dir();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let broken_pipe = e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            });
            if broken_pipe {
                return ExitCode::SUCCESS;
            }
            if let Some(n) = e.downcast_ref::<cli::NoFeasiblePath>() {
                eprintln!("asdplan: {n}");
                return ExitCode::from(3);
            }
            eprintln!("asdplan: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" for every
/// device they open when the variable is unset (a headless machine, a CI job), which reads
/// as a failure though nothing failed. Where it is unset, a private folder stands in for
/// the process's lifetime (removed when the returned guard drops).
fn private_runtime_dir() -> Option<tempfile::TempDir> {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return None;
    }
    let dir = tempfile::Builder::new()
        .prefix("asdplan-runtime-")
        .tempdir()
        .ok()?;
    // SAFETY: called first thing in `main`, before any other thread exists (no rayon
    // pool, no wgpu instance yet), so nothing reads the environment concurrently.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", dir.path()) };
    Some(dir)
}
