//! # hmc-live-bridge — watch a run live in Foxglove
//!
//! Serves a run over the Foxglove WebSocket protocol (Foxglove SDK; subprotocol `foxglove.sdk.v1`, or its
//! older name `foxglove.websocket.v1` for `@foxglove/ws-protocol` clients and Lichtblick, see [`front`]) on
//! `127.0.0.1:<port>` (default 8765, never another address), in one of two ways sharing the same core
//! ([`view::LiveView`]):
//!
//! - **inside the recorder** ([`mod@recorder`], `hmc recorder --live`, what `hmc run --live` starts): the recorder
//!   already receives every topic, so the live view costs no extra Zenoh subscriber, and the scene is written
//!   straight into the MCAP (no Zenoh round trip). This is the way that does not slow a lockstep run
//!   (docs/BENCHMARKS.md, "Live view");
//! - as **its own process** ([`run`], `hmc bridge` / `live-bridge`): subscribes to `<prefix>/**` and publishes
//!   the scene on Zenoh (`<prefix>/viz/tf`, `<prefix>/viz/scene`) so a recorder records it. One more
//!   subscriber of every plant state: it costs a lockstep run on a small machine about a quarter of its speed.
//!
//! Either way:
//! - one Foxglove channel per Zenoh key, **named like the recorder's MCAP channels** (the full key, e.g.
//!   `hmc/reference/plant/state`), message encoding `json`, schema encoding `jsonschema` with the same schemas
//!   (`hmc_messages::schema_json`), so one Foxglove layout works live and on a recording;
//! - the 3D scene of the lift ([`scene`]): `foxglove.FrameTransforms` on `<prefix>/viz/tf` and
//!   `foxglove.SceneUpdate` on `<prefix>/viz/scene`, to the viewers at most 30 times per wall second, and
//!   recorded (or published) on a fixed sim-time grid (by default every 0.1 s of sim time in the recorder,
//!   0.05 s in the stand-alone bridge);
//! - time: every message is logged with log time = its `sim_time` (messages without one: the latest sim time
//!   seen), and the server broadcasts the sim time (Foxglove `Time` capability), so plots follow the
//!   simulation clock, not the wall clock, also when a lockstep run goes faster than real time;
//! - a viewer that is absent costs nothing but a lookup per message; a slow viewer never blocks: the SDK
//!   queues at most [`VIEWER_BACKLOG`] messages for it and drops the oldest.

mod bridge;
pub mod client;
mod counters;
pub mod front;
pub mod recorder;
pub mod scene;
pub mod view;

/// The JSON-Schema validator of the tests (the scene's and the view's unit tests, and tests/bridge_e2e.rs).
#[cfg(test)]
#[path = "../tests/support/foxglove_schema.rs"]
mod foxglove_schema;

pub use bridge::{run, start, BridgeArgs, RunningBridge};
pub use counters::{BridgeCounters, BridgeSummary};
pub use recorder::{record_with_live, recorder, LiveArgs};
pub use view::{
    LiveView, LiveViewOptions, DEFAULT_RECORDED_VIZ_INTERVAL, DEFAULT_SCENE_RATE, DEFAULT_VIZ_INTERVAL, VIEWER_BACKLOG,
};

/// Name of the bridge on the bus (liveliness token, heartbeat, status).
pub const NODE_NAME: &str = "live-bridge";
/// Default WebSocket port (Foxglove's default for live connections).
pub const DEFAULT_PORT: u16 = 8765;
/// Samples the Zenoh callback may queue for the bridge before it drops (≈ 10 s of a run's topics at
/// 100 Hz exchanges with ~8 topics per exchange).
pub const QUEUE_CAPACITY: usize = 8192;
