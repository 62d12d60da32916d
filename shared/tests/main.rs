//! The shared crate's integration tests in one test binary (one link instead of one per file).
//! `json_contract` stays a binary of its own: it is also run with the front end's
//! `lean-decode` feature, which the others do not need.

mod iaga_fixture;
mod vector_support;

mod comparison_coverage;
mod comparison_through_conversion;
mod comparison_time_shift;
mod iaga_real_files;
mod vector_figures;
mod vector_fit;
