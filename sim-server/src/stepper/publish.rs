//! Publishing from the stepping thread: the plant state of each step (and its repeats), the status and the
//! clock at 10 Hz and on every change of run state.

use super::*;

/// Where the stepping thread's messages go, as encoded payloads: sim-server's Zenoh publishers
/// ([`Publishers`]), or a test's capture (the pacing rules are unit-tested without a network).
pub trait Outputs: Send {
    /// A `plant/state` payload (express; blocking under congestion in lockstep).
    fn state(&mut self, payload: Vec<u8>) -> Result<(), String>;
    /// A `sim/status` payload.
    fn status(&mut self, payload: Vec<u8>);
    /// A `sim/clock` payload.
    fn clock(&mut self, payload: Vec<u8>);
}

/// Publishers the stepping thread uses.
pub struct Publishers {
    /// `plant/state`.
    pub state: zenoh::pubsub::Publisher<'static>,
    /// `sim/status`.
    pub status: zenoh::pubsub::Publisher<'static>,
    /// `sim/clock`.
    pub clock: zenoh::pubsub::Publisher<'static>,
}

/// Build the publishers: plant state express (no batching) and, in lockstep, blocking under congestion so
/// that a slow subscriber (the recorder) never loses a state; in real time dropping, so the server never
/// blocks on a peer.
pub fn publishers(
    session: &zenoh::Session,
    topics: &hmc_messages::Topics,
    pacing: Pacing,
) -> anyhow::Result<Publishers> {
    let cc = hmc_bus::data_congestion(pacing);
    let declare = |key: String, express: bool| {
        session
            .declare_publisher(key.clone())
            .congestion_control(cc)
            .express(express)
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot declare publisher {key}: {e}"))
    };
    Ok(Publishers {
        state: declare(topics.plant_state(), true)?,
        status: declare(topics.status(), false)?,
        clock: declare(topics.clock(), false)?,
    })
}

impl Outputs for Publishers {
    fn state(&mut self, payload: Vec<u8>) -> Result<(), String> {
        self.state.put(payload).wait().map_err(|e| e.to_string())
    }

    fn status(&mut self, payload: Vec<u8>) {
        let _ = self.status.put(payload).wait();
    }

    fn clock(&mut self, payload: Vec<u8>) {
        let _ = self.clock.put(payload).wait();
    }
}

impl Stepper {
    /// Publish status and clock if due (10 Hz) or if the run state changed; `force` publishes anyway.
    pub(super) fn publish_status(&mut self, state: RunState, force: bool) {
        let due = self.last_status.is_none_or(|t| t.elapsed() >= Duration::from_millis(STATUS_PERIOD_MS));
        if !(due || force || state != self.last_state) {
            return;
        }
        self.last_status = Some(Instant::now());
        self.last_state = state;
        let status = self.status(state);
        self.status_seq += 1;
        self.control.set_status(&status);
        self.pubs.status(encode(&status));
        let wall = self.run_start.elapsed().as_secs_f64();
        let clock = Clock {
            schema_version: SCHEMA_VERSION,
            seq: self.clock_seq,
            step: self.step,
            sim_time: self.sim_time(),
            wall_time: wall,
            real_time_factor: if wall > 0.0 { self.sim_time() / wall } else { 0.0 },
        };
        self.clock_seq += 1;
        self.pubs.clock(encode(&clock));
    }

    /// Observe, stamp and publish the plant state of the current step.
    pub(super) fn publish_state(&mut self) {
        let mut msg: PlantState = self.sim.observe();
        msg.schema_version = SCHEMA_VERSION;
        msg.seq = self.state_seq;
        msg.step = self.step;
        msg.sim_time = self.sim_time();
        // The server owns the watchdog, so it owns this flag (whatever the plant reported).
        msg.flags.safe_state = self.safe_state;
        self.state_seq += 1;
        self.last_published = encode(&msg);
        self.republish_state();
        if let Some(local) = self.local.as_mut() {
            if let Err(e) = local.answer(&msg) {
                self.local_failure.get_or_insert(format!("in-process node at step {}: {e}", msg.step));
            }
        }
    }

    /// Send the last published state again (same bytes, same seq): startup and `on_node_loss = wait`.
    pub(super) fn republish_state(&mut self) {
        self.published_at[(self.step as usize) % PUBLISHED_RING] = Some(Instant::now());
        if let Err(e) = self.pubs.state(self.last_published.clone()) {
            tracing::warn!("cannot publish plant state {}: {e}", self.step);
        }
    }
}
