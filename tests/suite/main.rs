//! The integration tests, one module per area, linked into a single test binary (one link of
//! polars instead of one per file). Shared helpers: `common` (study parsing, single runs, the
//! real binary, tmp dirs) and `theodolite_common` (gyro-theodolite studies and closed forms).

mod common;
mod theodolite_common;

mod bounded_memory;
mod checks_gates;
mod chunk_integrity;
mod cli_end_to_end;
mod compare_ks;
mod compare_proportions;
mod compass_control;
mod compliance_verdicts;
mod config_errors;
mod configs_parse;
mod dead_reckoning_closed_forms;
mod design_references;
mod design_studies;
mod disk_space;
mod faults;
mod fourth_system;
mod fuzz_loader;
mod golden_tables;
mod gyrocompass_closed_forms;
mod input_refusals;
mod ishlinsky_closed_forms;
mod junit_report;
mod kernel_allocations;
mod kernel_paths;
mod lanes_equal_runs;
mod layering;
mod memory_estimate;
mod navstats_intervals;
mod navstats_position;
mod navstats_sensitivity;
mod out_dir_safety;
mod readme_tables;
mod report_layout;
mod report_smoke;
mod reproducibility;
mod rolling_error;
mod sensitivity_intervals;
mod series_table;
mod shards;
mod specifications;
mod statistics_hand_computed;
mod stats_interval;
mod step_convergence;
mod sweep_refinement;
mod sweep_specifications;
mod theodolite_closed_forms;
mod theodolite_config;
mod theodolite_observation;
mod top_up;
mod typed_records;
mod what_was_simulated;
