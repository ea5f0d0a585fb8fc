//! The live bridge end to end.
//!
//! Every file of this folder is a module of this one test binary (one release link instead of one per file).
//! Run one file's tests with its module as the filter:
//! `cargo test --release --workspace --test integration bridge_e2e::`.

#[path = "support/foxglove_schema.rs"]
mod foxglove_schema;

mod bridge_e2e;
mod bridge_live;
