//! The controllers closed around the plant, and the design audit.
//!
//! Every file of this folder is a module of this one test binary (one release link instead of one per file).
//! Run one file's tests with its module as the filter:
//! `cargo test --release --workspace --test integration closed_loop_with_plant::`.

mod closed_loop_with_plant;
mod design_audit;
mod single_methods_with_plant;
