//! The recorder, replay, re-simulation and MCAP files.
//!
//! Every file of this folder is a module of this one test binary (one release link instead of one per file).
//! Run one file's tests with its module as the filter:
//! `cargo test --release --workspace --test integration files::`.

mod support;

mod files;
mod hostile;
mod recorder;
mod replay;
mod resim;
