//! The integration tests, one binary for all (each module was a binary of its own; one
//! link instead of sixteen cuts the release test build by most of its time). Run one group
//! with `cargo test --release --test all -- grid::`. The GPU tests are `tests/gpu`.

#[path = "../common/corpus.rs"]
mod corpus;
#[path = "../common/grids.rs"]
mod grids;

/// The `asdplan` binary run with `args`, its output captured.
pub fn asdplan(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_asdplan"))
        .args(args)
        .output()
        .unwrap()
}
#[path = "../common/testkit.rs"]
mod testkit;

mod cli;
mod depth;
mod edges;
mod energy;
mod ensemble;
mod export;
mod fuzz;
mod graph;
mod grid;
mod levelset;
mod library;
mod mapping;
mod mission;
mod model;
mod planner;
mod real_files;
mod registry;
mod search;
mod shaders;
