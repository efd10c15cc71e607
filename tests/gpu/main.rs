//! The GPU tests, with a harness of their own (libtest-mimic) so that a machine without an
//! adapter reports them as **ignored** in the summary rather than as passes, with the reason
//! on stderr; with `ASDPLAN_REQUIRE_GPU=1` (CI sets it, lavapipe stands in for a GPU) a
//! missing adapter fails them instead. `cargo test --release --test gpu` runs them alone.

#[path = "../common/corpus.rs"]
mod corpus;
#[path = "../common/grids.rs"]
mod grids;
#[path = "../common/testkit.rs"]
mod testkit;

mod depth;
mod differential;
mod ensemble;
mod grid;
mod levelset;
mod parity;
mod real_files;
mod speeds;

use std::io::Write;
use std::process::ExitCode;

use asdplan::Scenario;
use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator, gpu_required, list_adapters};
use libtest_mimic::{Arguments, Trial};

/// MODEL.md §12: the GPU's costs (f32) agree with the CPU's (f64) within this relative
/// tolerance, on every path away from a limit.
pub const COST_RTOL: f64 = 1e-4;

/// The GPU evaluator for `s` on any adapter, software ones included. The harness has
/// checked that one exists, so failing to open it is a test failure.
pub fn gpu(s: &Scenario) -> GpuEvaluator {
    GpuEvaluator::new(s, AdapterChoice::Any)
        .unwrap_or_else(|e| panic!("an adapter was listed but the GPU evaluator failed: {e}"))
}

macro_rules! trials {
    ($($module:ident :: $test:ident),* $(,)?) => {
        vec![$(Trial::test(
            concat!(stringify!($module), "::", stringify!($test)),
            || { $module::$test(); Ok(()) },
        )),*]
    };
}

fn main() -> ExitCode {
    let args = Arguments::from_args();
    let (adapters, _) = list_adapters();
    let skip = adapters.is_empty() && !gpu_required();
    if skip {
        // Past the harness's capture, so that it is seen beside the summary's "ignored".
        let _ = writeln!(
            std::io::stderr(),
            "\n*** NO GPU ADAPTER (not even lavapipe): the GPU tests are IGNORED; \
             set ASDPLAN_REQUIRE_GPU=1 to fail instead ***\n"
        );
    }
    let trials: Vec<Trial> = trials![
        depth::parity_in_3d_on_depth_gene_populations_and_the_reference_paths,
        depth::parity_on_z_level_grids_steady_and_time_varying,
        depth::the_3d_shader_matches_its_port_and_the_reference_stage_by_stage,
        depth::eval_of_3d_paths_through_the_binary_on_the_gpu_backend,
        depth::a_3d_plan_searched_on_the_gpu_finds_the_deep_route_and_the_cpu_confirms_it,
        differential::the_shader_its_port_and_the_reference_agree_on_random_scenarios_of_every_layout,
        ensemble::an_ensemble_costs_on_the_gpu_as_on_the_cpu,
        ensemble::every_member_in_one_dispatch_is_each_member_alone_bit_for_bit,
        ensemble::every_layouts_members_in_one_dispatch_are_each_member_alone,
        ensemble::a_steady_ensemble_in_one_dispatch_is_each_member_alone,
        grid::gpu_agrees_with_cpu_on_every_fixture,
        levelset::the_shader_steps_the_front_as_its_cpu_reference_does,
        levelset::the_gpu_finds_the_cpus_optimal_time,
        parity::a_time_varying_grid_is_walked_per_path_as_the_port_walks_it,
        speeds::speed_genes_give_the_cpus_times_and_energies,
        speeds::the_speed_spline_and_a_constant_speed_match_the_fixed_speed_scenario,
        parity::parity_on_random_populations_of_every_scheme_and_bundled_scenario,
        parity::parity_on_the_analytic_edge_cases,
        parity::stage_by_stage_parity_of_points_and_arrival_times,
        parity::the_shader_matches_its_cpu_port_stage_by_stage,
        parity::a_population_split_over_several_dispatches_matches_one_dispatch,
        parity::a_two_dimensional_grid_of_workgroups_covers_every_path_once,
        parity::gpu_results_are_deterministic,
        parity::a_plan_searched_on_the_gpu_is_confirmed_by_the_cpu,
        parity::a_new_scenario_on_the_same_device_costs_as_a_fresh_evaluator,
        parity::the_bench_splits_a_generation_into_host_and_device_time,
        parity::a_ga_run_on_the_gpu_is_close_to_the_cpu_run,
        parity::lockstep_runs_share_one_dispatch_and_match_runs_alone,
        parity::eval_through_the_binary_on_the_gpu_backend,
        parity::the_mission_limits_give_the_same_verdicts_on_the_gpu,
        parity::the_graph_baselines_spline_path_is_feasible_on_the_gpu_too,
        real_files::the_shader_its_port_and_the_reference_agree_on_every_corpus_file,
    ];
    let trials = trials
        .into_iter()
        .map(|t| t.with_ignored_flag(skip))
        .collect();
    libtest_mimic::run(&args, trials).exit_code()
}
