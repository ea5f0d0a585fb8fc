//! The studies engine.
//!
//! Every file of this folder is a module of this one test binary (one release link instead of one per file).
//! Run one file's tests with its module as the filter:
//! `cargo test --release --workspace --test integration shards::`.

mod shards;
mod studies_quick;
mod tables;
