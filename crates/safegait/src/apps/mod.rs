//! Applications built on the library: latency benchmarks, the lever study, the comparison
//! with the paper's baselines, the straightforward check of the planner, result files and
//! plots. Behind the `apps` feature (on for the CLI).

pub mod bench;
pub mod bench_push;
pub mod compare;
pub mod compare_walks;
pub mod html;
pub mod output;
pub mod pages;
pub mod paper;
pub mod push_sweep;
#[cfg(feature = "plots")]
pub mod report;
pub mod straightforward;
pub mod study;
pub mod walk_output;
