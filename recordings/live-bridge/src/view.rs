//! The live view's core, shared by the stand-alone bridge (`hmc bridge`) and the recorder's live option
//! (`hmc recorder --live`): a Foxglove WebSocket server on 127.0.0.1, one Foxglove channel per Zenoh key, and
//! the 3D scene of the lift built from the plant states.
//!
//! Cost model (what keeps a lockstep run at full speed, docs/BENCHMARKS.md "Live view"):
//! - a message whose channel has no subscribed viewer costs a hash-map lookup and an atomic load
//!   ([`foxglove::RawChannel::has_sinks`]); it is not parsed, copied or encoded;
//! - the scene for the viewers is built at most [`LiveViewOptions::scene_rate`] times per second of **wall**
//!   time (default 30 Hz, a display rate), and only while a viewer subscribes to `viz/tf` or `viz/scene`;
//!   the server's time message (Foxglove `Time` capability) is throttled the same way;
//! - the scene for the recording (or, in the stand-alone bridge, for the bus) is built on a fixed
//!   **simulation-time** grid, [`LiveViewOptions::viz_interval`] (default 0.05 s, 20 Hz of sim time), so the
//!   recording does not depend on how fast the run went;
//! - a slow viewer never blocks: the SDK keeps a bounded data queue per viewer
//!   ([`VIEWER_BACKLOG`] messages) and drops the oldest message when it is full (SDK 0.30
//!   `ConnectedClient::send_data_lossy`); its control queue (advertisements, time) disconnects the viewer
//!   when full instead of waiting.

use std::collections::HashMap;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::scene::{self as viz, SceneGeometry};
use anyhow::{anyhow, Context as _, Result};
use foxglove::websocket::Capability;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use hmc_messages::{PlantState, Topics};
use hmc_recordings::kpi::PIN_ACCURACY;

use crate::BridgeCounters;

/// Messages the Foxglove server buffers per viewer before it drops the oldest (≈ 5 s of a run at 100 Hz
/// exchanges with ~8 topics per exchange).
pub const VIEWER_BACKLOG: usize = 4096;
/// Default simulation-time interval between two recorded (or bus-published) scenes \[s\]: 20 Hz of sim time,
/// every 5th exchange at 100 Hz.
pub const DEFAULT_VIZ_INTERVAL: f64 = 0.05;
/// Default simulation-time interval between two scenes the recorder's live view writes into the MCAP \[s\]:
/// 10 Hz of sim time, every 10th exchange. Half the stand-alone bridge's rate, because the recorded scene is
/// the one part of the live view that costs a lockstep run measurably (docs/BENCHMARKS.md, "Live view").
pub const DEFAULT_RECORDED_VIZ_INTERVAL: f64 = 0.1;
/// Default maximum rate of scenes and time messages sent to the viewers [Hz of wall time]: a display rate.
pub const DEFAULT_SCENE_RATE: f64 = 30.0;

/// What the live view does besides forwarding the bus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveViewOptions {
    /// Simulation-time interval between two scenes returned for recording/publishing \[s\]: a scene is built for
    /// the first plant state at or after each multiple. 0: every plant state. `None`: never (viewers only).
    pub viz_interval: Option<f64>,
    /// Maximum rate of scenes and time messages to the viewers [Hz of wall time]; 0 or less: no limit.
    pub scene_rate: f64,
    /// Maximum rate of the messages of one bus topic forwarded to the viewers [Hz of wall time, per topic];
    /// 0 or less: every message. A lockstep run makes thousands of plant states per second, more than a
    /// viewer can draw; 30 Hz is a display rate.
    pub forward_rate: f64,
    /// Keep up to this many plant states due for a recorded scene and build their scenes only in
    /// [`LiveView::finish`], after the run (0: build every scene at once). Building and compressing a scene
    /// costs ≈ 55 µs and 9.6 kB on the recorder's CPU, which on a 2-core machine slows a lockstep run by
    /// ≈ 8 %; a kept state costs one copy of its JSON (≈ 2.5 kB). Beyond the cap the scenes are built at
    /// once again (with their proper log time), so memory stays bounded on very long runs.
    pub defer_recorded: usize,
}

/// Default [`LiveViewOptions::defer_recorded`]: 36 000 states (one hour of sim time on the 0.1 s grid,
/// ≈ 90 MB).
pub const DEFAULT_DEFER_RECORDED: usize = 36_000;

impl Default for LiveViewOptions {
    fn default() -> Self {
        Self {
            viz_interval: Some(DEFAULT_VIZ_INTERVAL),
            scene_rate: DEFAULT_SCENE_RATE,
            forward_rate: DEFAULT_SCENE_RATE,
            defer_recorded: 0,
        }
    }
}

/// Wall-clock time [ns since the Unix epoch], the recorder's log time.
fn wall_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// The live view's WebSocket server: the Foxglove SDK's server on a private loopback port behind the
/// [`crate::front`] door on the user's port, which accepts both subprotocol names (`foxglove.sdk.v1`,
/// `foxglove.websocket.v1`).
pub struct LiveServer {
    /// The SDK server (channels, viewers, time broadcast).
    pub handle: Arc<WebSocketServerHandle>,
    /// The port viewers connect to on 127.0.0.1.
    pub port: u16,
    front: crate::front::FrontDoor,
}

impl LiveServer {
    /// Close the port and stop the SDK server (once no [`LiveView`] holds its handle any more).
    pub async fn stop(self) {
        let LiveServer { handle, front, .. } = self;
        drop(front);
        if let Ok(server) = Arc::try_unwrap(handle) {
            server.stop().wait().await;
        }
    }
}

/// Start the live view's server on `127.0.0.1:port` (0: any free port) in the current Tokio runtime.
pub async fn start_server(ctx: &Arc<Context>, port: u16, name: &str) -> Result<LiveServer> {
    // Fail on a busy port before anything else starts.
    let probe = std::net::TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("cannot listen on 127.0.0.1:{port} for the live view (in use?)"))?;
    drop(probe);
    let handle = WebSocketServer::new()
        .name(name)
        .bind("127.0.0.1", 0)
        .capabilities([Capability::Time])
        .message_backlog_size(VIEWER_BACKLOG)
        .tokio_runtime(&tokio::runtime::Handle::current())
        .context(ctx)
        .start()
        .await
        .map_err(|e| anyhow!("cannot start the Foxglove WebSocket server on 127.0.0.1: {e}"))?;
    let front = crate::front::open(port, handle.port()).await?;
    Ok(LiveServer { port: front.port, handle: Arc::new(handle), front })
}

/// The `sim_time` of a payload, if it has one (parsed without building the whole message).
pub fn payload_sim_time(bytes: &[u8]) -> Option<f64> {
    #[derive(serde::Deserialize)]
    struct Head {
        sim_time: Option<f64>,
    }
    serde_json::from_slice::<Head>(bytes).ok().and_then(|h| h.sim_time).filter(|t| t.is_finite())
}

/// The top-level `sim_time` of a JSON payload, found quickly when it comes before any nested object or
/// array (as in every hmc-messages payload, where it is one of the first fields), else by
/// [`payload_sim_time`]. Only used to stamp and decimate; a plant state is fully decoded (and validated)
/// before a scene is built from it.
pub fn leading_sim_time(bytes: &[u8]) -> Option<f64> {
    const KEY: &[u8] = b"\"sim_time\":";
    let head = &bytes[..bytes.len().min(256)];
    let object = head.first() == Some(&b'{');
    let quick = head.windows(KEY.len()).filter(|_| object).position(|w| w == KEY).and_then(|i| {
        // Only when nothing nested precedes the key (so it is a top-level field).
        if head[1..i].iter().any(|&c| c == b'{' || c == b'[') {
            return None;
        }
        let rest = &head[i + KEY.len()..];
        let end = rest.iter().position(|&c| c == b',' || c == b'}').unwrap_or(rest.len());
        std::str::from_utf8(&rest[..end]).ok()?.trim().parse::<f64>().ok().filter(|t| t.is_finite())
    });
    quick.or_else(|| payload_sim_time(bytes))
}

/// Foxglove channels, one per key, created (advertised) when a key is first seen.
struct Channels {
    ctx: Arc<Context>,
    topics: Topics,
    by_key: HashMap<String, Arc<RawChannel>>,
}

impl Channels {
    fn get(&mut self, key: &str) -> Result<&Arc<RawChannel>> {
        if !self.by_key.contains_key(key) {
            let mut b = ChannelBuilder::new(key).message_encoding("json").context(&self.ctx);
            if let Some(name) = self.topics.payload_type(key) {
                if let Some(schema) = hmc_messages::schema_json(name) {
                    b = b.schema(Schema::new(name, "jsonschema", schema.into_bytes()));
                }
            }
            let ch = b.build_raw().map_err(|e| anyhow!("cannot create Foxglove channel {key}: {e}"))?;
            tracing::debug!(topic = key, "advertised channel");
            self.by_key.insert(key.to_string(), ch);
        }
        self.by_key.get(key).ok_or_else(|| anyhow!("channel {key} vanished"))
    }
}

/// The 3D scene of successive plant states, built incrementally: [`viz::scene_update`] builds a JSON tree
/// of ~300 nodes (≈ 150 µs); between two states only the time stamps, the cable end points and the root-error
/// line and label change, so the cached tree is patched in place (≈ 10 µs) and rebuilt in full only when
/// something else changes (slack flags, root within/outside the circle, target, geometry). The result equals
/// `viz::scene_update(state, geometry)` exactly (test `the_patched_scene_is_the_pure_function`).
#[derive(Default)]
pub struct SceneCache {
    cached: Option<(SceneKey, serde_json::Value)>,
}

#[derive(Clone, PartialEq)]
struct SceneKey {
    hoist_slack: bool,
    tugger_slack: [bool; 2],
    within: bool,
    target: [u64; 3],
    geometry: SceneGeometry,
}

fn set_vec3(v: &mut serde_json::Value, p: hmc_messages::Vec3) {
    v["x"] = p[0].into();
    v["y"] = p[1].into();
    v["z"] = p[2].into();
}

impl SceneCache {
    /// The `foxglove.SceneUpdate` of `state` (equal to `viz::scene_update(state, geometry)`).
    pub fn scene(&mut self, state: &PlantState, geometry: &SceneGeometry) -> &serde_json::Value {
        let key = SceneKey {
            hoist_slack: state.flags.hoist_slack,
            tugger_slack: state.flags.tugger_slack,
            within: state.blade_root.radial_error <= PIN_ACCURACY,
            target: state.blade_root.target.map(f64::to_bits),
            geometry: geometry.clone(),
        };
        let fresh =
            !matches!(&self.cached, Some((k, _)) if *k == key) || !Self::patch(self.cached.as_mut(), state, geometry);
        if fresh {
            self.cached = Some((key, viz::scene_update(state, geometry)));
        }
        match &self.cached {
            Some((_, v)) => v,
            None => unreachable!("the cache was just filled"),
        }
    }

    /// Patch the cached tree for `state`; false when its shape is not the expected one (then rebuilt).
    fn patch(cached: Option<&mut (SceneKey, serde_json::Value)>, state: &PlantState, geo: &SceneGeometry) -> bool {
        let Some((_, v)) = cached else { return false };
        let stamp = viz::foxglove_time(state.sim_time);
        let Some(entities) = v.get_mut("entities").and_then(|e| e.as_array_mut()) else { return false };
        for e in entities.iter_mut() {
            e["timestamp"] = stamp.clone();
            let id = e.get("id").and_then(|i| i.as_str()).unwrap_or_default().to_string();
            let segs =
                |pairs: [(hmc_messages::Vec3, hmc_messages::Vec3); 2]| [pairs[0].0, pairs[0].1, pairs[1].0, pairs[1].1];
            let points: Option<(usize, Vec<hmc_messages::Vec3>)> = match id.as_str() {
                "hoist" => Some((0, segs(viz::hoist_points(state, geo)).to_vec())),
                "tuggers" => Some((0, segs(viz::tugger_points(state, geo)).to_vec())),
                "hub_target" => Some((1, vec![state.blade_root.position, state.blade_root.target])),
                _ => None,
            };
            if let Some((line, pts)) = points {
                let Some(arr) = e
                    .get_mut("lines")
                    .and_then(|l| l.get_mut(line))
                    .and_then(|l| l.get_mut("points"))
                    .and_then(|p| p.as_array_mut())
                else {
                    return false;
                };
                if arr.len() != pts.len() {
                    return false;
                }
                for (a, p) in arr.iter_mut().zip(pts) {
                    set_vec3(a, p);
                }
            }
            if id == "hub_target" {
                let Some(t) = e.get_mut("texts").and_then(|t| t.get_mut(0)) else { return false };
                t["text"] = format!("radial error {:.0} mm", state.blade_root.radial_error * 1e3).into();
            }
        }
        true
    }
}

/// A scene built for recording or publishing: (full key, JSON payload) of `viz/tf` and `viz/scene`.
pub type SceneMessages = [(String, Vec<u8>); 2];

/// The live view of one run: channels, scene builder, throttles. Not async; call [`LiveView::on_message`]
/// for every message of the run, in order.
pub struct LiveView {
    topics: Topics,
    channels: Channels,
    server: Arc<WebSocketServerHandle>,
    geometry: SceneGeometry,
    options: LiveViewOptions,
    counters: Arc<BridgeCounters>,
    tf_key: String,
    scene_key: String,
    /// Latest log time [ns of sim time], for messages without a `sim_time`.
    last_ns: u64,
    next_scene: Option<f64>,
    last_view_scene: Option<Instant>,
    last_time: Option<Instant>,
    scene_cache: SceneCache,
    /// Per bus topic: the wall time from which its next message is forwarded to the viewers.
    next_forward: HashMap<String, Instant>,
    /// Plant states due for a recorded scene, kept for [`LiveView::finish`]: (JSON, log time [ns]).
    deferred: Vec<(Vec<u8>, u64)>,
}

impl LiveView {
    /// A live view serving on `server` (created with `ctx`), drawing the scene with `geometry`. Advertises the
    /// run's main topics at once, so a viewer can subscribe before the run starts.
    pub fn new(
        ctx: Arc<Context>,
        server: Arc<WebSocketServerHandle>,
        topics: &Topics,
        geometry: SceneGeometry,
        options: LiveViewOptions,
        counters: Arc<BridgeCounters>,
    ) -> Result<Self> {
        let mut channels = Channels { ctx, topics: topics.clone(), by_key: HashMap::new() };
        for key in [
            topics.plant_state(),
            topics.wind_loads(),
            topics.hub_wind(),
            topics.command(),
            topics.status(),
            topics.clock(),
            topics.viz("tf"),
            topics.viz("scene"),
        ] {
            channels.get(&key)?;
        }
        Ok(Self {
            topics: topics.clone(),
            channels,
            server,
            geometry,
            options,
            counters,
            tf_key: topics.viz("tf"),
            scene_key: topics.viz("scene"),
            last_ns: 0,
            next_scene: None,
            last_view_scene: None,
            last_time: None,
            scene_cache: SceneCache::default(),
            next_forward: HashMap::new(),
            deferred: Vec::new(),
        })
    }

    /// Replace the scene geometry (e.g. once the scenario in force is known).
    pub fn set_geometry(&mut self, geometry: SceneGeometry) {
        self.geometry = geometry;
    }

    /// The counters this view updates.
    pub fn counters(&self) -> &Arc<BridgeCounters> {
        &self.counters
    }

    /// Whether a message of `key` is due for the viewers at `now` ([`LiveViewOptions::forward_rate`]).
    fn forward_due(&mut self, key: &str, now: Instant) -> bool {
        let rate = self.options.forward_rate;
        if !(rate > 0.0 && rate.is_finite()) {
            return true;
        }
        let period = Duration::from_secs_f64(1.0 / rate);
        match self.next_forward.get_mut(key) {
            Some(due) if now < *due => false,
            Some(due) => {
                *due = (*due + period).max(now);
                true
            }
            None => {
                self.next_forward.insert(key.to_string(), now + period);
                true
            }
        }
    }

    fn wall_due(&self, last: Option<Instant>, now: Instant) -> bool {
        if !(self.options.scene_rate > 0.0 && self.options.scene_rate.is_finite()) {
            return true;
        }
        last.is_none_or(|l| now.saturating_duration_since(l) >= Duration::from_secs_f64(1.0 / self.options.scene_rate))
    }

    /// Handle one message of the run (full key, JSON payload) received at wall time `now`: forward it to the
    /// viewers subscribed to its channel (log time = its `sim_time`), and for a plant state build the scene
    /// when it is due. Returns the scene when it is due for recording/publishing
    /// ([`LiveViewOptions::viz_interval`]). Messages on `viz/**` are ignored (a scene of another bridge).
    pub fn on_message(&mut self, key: &str, bytes: &[u8], now: Instant) -> Option<SceneMessages> {
        let rel = self.topics.relative(key)?;
        if rel.starts_with("viz/") {
            return None;
        }
        let is_state = rel == "plant/state";
        // Without a viewer the channel has no sink: only advertise it, do not even parse the time.
        let viewer = match self.channels.get(key) {
            Ok(ch) => ch.has_sinks().then(|| ch.clone()),
            Err(e) => {
                tracing::warn!("{e:#}");
                None
            }
        };
        let viewer = match viewer {
            Some(ch) if self.forward_due(key, now) => Some(ch),
            _ => None,
        };
        let record_due = is_state && self.options.viz_interval.is_some();
        let clients = is_state && self.server.client_count() > 0;
        let sim_time = if viewer.is_some() || record_due || clients { leading_sim_time(bytes) } else { None };
        let t = sim_time.map(viz::sim_time_nanos).unwrap_or(self.last_ns);
        self.last_ns = self.last_ns.max(t);
        if let Some(ch) = viewer {
            ch.log_with_meta(bytes, PartialMetadata { log_time: Some(t) });
            self.counters.logged.fetch_add(1, Ordering::Relaxed);
        }
        if !is_state {
            return None;
        }
        // Foxglove's playback clock follows the simulation (Time capability), at a display rate.
        if clients && self.wall_due(self.last_time, now) {
            self.server.broadcast_time(t);
            self.last_time = Some(now);
        }
        let record_due = record_due && self.next_scene.is_none_or(|next| sim_time.is_none_or(|st| st >= next - 1e-9));
        let view_due = self.wall_due(self.last_view_scene, now) && {
            let has = |k: &str| self.channels.by_key.get(k).is_some_and(|c| c.has_sinks());
            has(&self.tf_key) || has(&self.scene_key)
        };
        if !(record_due || view_due) {
            return None;
        }
        if record_due && !view_due && self.deferred.len() < self.options.defer_recorded {
            if let Some(st) = sim_time {
                self.deferred.push((bytes.to_vec(), wall_ns()));
                self.advance_scene_grid(st);
                return None;
            }
        }
        let state = match hmc_messages::decode::<PlantState>(bytes) {
            Ok(s) => s,
            Err(e) => {
                tracing::debug!("plant state rejected for the scene: {e:?}");
                self.counters.rejected.fetch_add(1, Ordering::Relaxed);
                return None;
            }
        };
        let tf = viz::frame_transforms(&state);
        let scene = self.scene_cache.scene(&state, &self.geometry);
        let mut out: Vec<(String, Vec<u8>)> = Vec::with_capacity(2);
        for (key, msg) in [(&self.tf_key, &tf), (&self.scene_key, scene)] {
            let bytes = match serde_json::to_vec(msg) {
                Ok(b) => b,
                Err(e) => {
                    tracing::warn!("cannot encode {key}: {e}");
                    return None;
                }
            };
            out.push((key.clone(), bytes));
        }
        if view_due {
            for (key, bytes) in &out {
                if let Ok(ch) = self.channels.get(key) {
                    if ch.has_sinks() {
                        ch.log_with_meta(bytes, PartialMetadata { log_time: Some(t) });
                        self.counters.logged.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
        }
        if view_due {
            self.last_view_scene = Some(now);
        }
        if !record_due {
            return None;
        }
        self.advance_scene_grid(state.sim_time);
        let scene = out.pop()?;
        let tf = out.pop()?;
        Some([tf, scene])
    }

    /// A recorded scene was made (or kept for later) at sim time `t`: the next one is due at the next
    /// multiple of the interval.
    fn advance_scene_grid(&mut self, t: f64) {
        let interval = self.options.viz_interval.unwrap_or(0.0);
        self.next_scene =
            Some(if interval > 0.0 { ((t / interval + 1e-9).floor() + 1.0) * interval } else { f64::NEG_INFINITY });
        self.counters.scenes.fetch_add(1, Ordering::Relaxed);
    }

    /// The recorded scenes of the states kept during the run ([`LiveViewOptions::defer_recorded`]), with the
    /// log times of their states: (full key, JSON, log time \[ns\]). Call once, after the last message.
    pub fn finish(&mut self) -> Vec<(String, Vec<u8>, u64)> {
        let mut out = Vec::with_capacity(2 * self.deferred.len());
        for (bytes, log_time) in std::mem::take(&mut self.deferred) {
            let state = match hmc_messages::decode::<PlantState>(&bytes) {
                Ok(s) => s,
                Err(e) => {
                    tracing::debug!("plant state rejected for the scene: {e:?}");
                    self.counters.rejected.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
            };
            let tf = viz::frame_transforms(&state);
            let scene = self.scene_cache.scene(&state, &self.geometry);
            for (key, msg) in [(&self.tf_key, &tf), (&self.scene_key, scene)] {
                match serde_json::to_vec(msg) {
                    Ok(b) => out.push((key.clone(), b, log_time)),
                    Err(e) => tracing::warn!("cannot encode {key}: {e}"),
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmc_messages::scenario::Scenario;

    fn state(k: u64) -> PlantState {
        let mut s = PlantState {
            seq: k,
            step: k,
            sim_time: k as f64 * 0.01,
            configuration: "hmc".into(),
            ..Default::default()
        };
        s.schema_version = hmc_messages::SCHEMA_VERSION;
        for b in [&mut s.bodies.crane_tip, &mut s.bodies.lower_block, &mut s.bodies.blade] {
            b.quaternion = [1.0, 0.0, 0.0, 0.0];
        }
        s.bodies.xy_counterweight.quaternion = [1.0, 0.0, 0.0, 0.0];
        s.bodies.cog_counterweight.quaternion = [1.0, 0.0, 0.0, 0.0];
        s
    }

    #[test]
    fn the_quick_sim_time_is_the_parsed_one() {
        // Exact equality: both read the same decimal text with Rust's correctly rounded f64 parser.
        for k in [0u64, 1, 7, 12_345, 60_000] {
            let bytes = hmc_messages::encode(&state(k));
            assert_eq!(leading_sim_time(&bytes), payload_sim_time(&bytes), "step {k}");
            assert_eq!(leading_sim_time(&bytes), Some(k as f64 * 0.01));
        }
        // A nested `sim_time` before the top-level one is not taken; the full parse answers.
        let nested = br#"{"inner":{"sim_time":9.0},"sim_time":1.5}"#;
        assert_eq!(leading_sim_time(nested), Some(1.5));
        assert_eq!(leading_sim_time(br#""sim_time":2"#), None, "not a JSON object");
        assert_eq!(leading_sim_time(br#"{"seq":1}"#), None);
        assert_eq!(leading_sim_time(br#"{"sim_time":"x"}"#), None);
    }

    #[test]
    fn the_patched_scene_is_the_pure_function() {
        // Exact equality (Value ==): the cache must produce what viz::scene_update produces, for states
        // that move, go slack, leave the circle and change target, in any order.
        let geo = SceneGeometry::from_scenario(&Scenario::default()).expect("default plant");
        let mut cache = SceneCache::default();
        for k in 0..60u64 {
            let mut s = state(k);
            let t = k as f64 * 0.37;
            s.bodies.crane_tip.position = [41.87 + 0.1 * t.sin(), 0.05 * t.cos(), 193.3];
            s.bodies.lower_block.position = [41.87 + 0.2 * t.cos(), 0.1 * t.sin(), 159.4];
            s.bodies.lower_block.quaternion = [(0.01 * t).cos(), 0.0, 0.0, (0.01 * t).sin()];
            s.blade_root.position = [41.87 + 0.03 * t.sin(), -28.62, 150.0 + 0.02 * t.cos()];
            s.blade_root.target = if k < 40 { [41.87, -28.62, 150.0] } else { [41.9, -28.6, 150.1] };
            s.blade_root.radial_error = 0.001 * k as f64;
            if k % 7 == 3 {
                s.blade_root.radial_error = 0.2;
            }
            s.flags.hoist_slack = k % 11 == 5;
            s.flags.tugger_slack = [k % 13 == 2, k % 17 == 9];
            let patched = cache.scene(&s, &geo).clone();
            assert_eq!(patched, viz::scene_update(&s, &geo), "step {k}");
        }
        // A geometry change rebuilds.
        let mut other = geo.clone();
        other.tuggers = None;
        let s = state(3);
        assert_eq!(cache.scene(&s, &other).clone(), viz::scene_update(&s, &other));
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn without_a_viewer_nothing_is_encoded_and_the_scene_follows_the_sim_time_grid() {
        let ctx = Context::new();
        let live = start_server(&ctx, 0, "test").await.expect("server");
        let server = live.handle.clone();
        let topics = Topics::for_run("viewtest");
        let counters = Arc::new(BridgeCounters::default());
        let geo = SceneGeometry::from_scenario(&Scenario::default()).expect("default plant");
        let mut view = LiveView::new(ctx, server.clone(), &topics, geo, LiveViewOptions::default(), counters.clone())
            .expect("view");
        let now = Instant::now();
        let mut at = Vec::new();
        for k in 0..=100u64 {
            let bytes = hmc_messages::encode(&state(k));
            if let Some([tf, scene]) = view.on_message(&topics.plant_state(), &bytes, now) {
                assert_eq!(tf.0, topics.viz("tf"));
                assert_eq!(scene.0, topics.viz("scene"));
                let v: serde_json::Value = serde_json::from_slice(&scene.1).expect("JSON");
                crate::foxglove_schema::validate_foxglove(hmc_messages::foxglove::SCENE_UPDATE_SCHEMA, &v)
                    .expect("valid scene");
                at.push(k);
            }
            // Other topics are only advertised.
            assert!(view.on_message(&topics.command(), br#"{"seq":1,"sim_time":0.0}"#, now).is_none());
        }
        // 0.05 s grid over steps of 0.01 s: every 5th step, 0..=100 → 21 scenes.
        assert_eq!(at, (0..=100).step_by(5).collect::<Vec<_>>());
        let s = counters.summary();
        assert_eq!((s.logged, s.scenes, s.rejected), (0, 21, 0), "no viewer: nothing logged to the server");
        // No recording grid (viewers only) and no viewer: no scene is built at all.
        let opts = LiveViewOptions { viz_interval: None, ..Default::default() };
        let c2 = Arc::new(BridgeCounters::default());
        let ctx2 = Context::new();
        let live2 = start_server(&ctx2, 0, "test2").await.expect("server");
        let server2 = live2.handle.clone();
        let mut v2 = LiveView::new(
            ctx2,
            server2.clone(),
            &topics,
            SceneGeometry::from_scenario(&Scenario::default()).expect("default plant"),
            opts,
            c2.clone(),
        )
        .expect("view");
        for k in 0..50u64 {
            assert!(v2.on_message(&topics.plant_state(), &hmc_messages::encode(&state(k)), now).is_none());
        }
        assert_eq!(c2.summary().scenes, 0);
        drop((view, v2, server, server2));
        for s in [live, live2] {
            s.stop().await;
        }
    }
}
