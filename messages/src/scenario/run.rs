//! `[run]`: duration, time steps, pacing, timeouts, seed.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};
use crate::Pacing;

/// What a lockstep server does when a node stops answering.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum OnNodeLoss {
    /// Stop the run with an error naming the node and the step.
    #[default]
    Fail,
    /// Keep waiting (reporting it) until the node answers again.
    Wait,
}

/// `[run]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RunParams {
    /// Run name; also the default run id in topic keys (`hmc/<name>/...`) and the recording file name.
    pub name: String,
    /// Simulated duration \[s\]. Study: 600 s (10 min, table 5.2).
    pub duration: f64,
    /// Master seed: turbulence, sensor noise. Same scenario + seed ⇒ byte-identical plant states (lockstep).
    pub seed: u64,
    /// Pacing mode: `lockstep` or `real_time`.
    pub pacing: Pacing,
    /// Real-time factor for `real_time` pacing (sim seconds per wall second), e.g. 0.5 or 2.
    pub real_time_factor: f64,
    /// Plant integration step \[s\].
    pub plant_step: f64,
    /// Communication interval between exchanges \[s\] (default 0.01 s = 100 Hz). A whole multiple of `plant_step`.
    pub exchange_interval: f64,
    /// Lockstep: time to wait for a node's answer before `on_node_loss` applies \[s\].
    pub lockstep_timeout: f64,
    /// Lockstep: what to do when a node does not answer in time.
    pub on_node_loss: OnNodeLoss,
    /// Watchdog: no valid command for this long ⇒ actuators go to the safe state \[s\].
    pub watchdog_timeout: f64,
    /// Time to wait at start for the other nodes' liveliness tokens \[s\].
    pub startup_timeout: f64,
    /// Real time: SCHED_FIFO priority (1–49) of every thread of sim-server, wind-node and controller-node
    /// (their receive paths: Zenoh's I/O threads and the node's own), below sim-server's stepping thread at
    /// 50. 0: the normal scheduler. Needs root, CAP_SYS_NICE or an rtprio limit; logged when not granted.
    /// Lockstep ignores it.
    pub realtime_priority: i32,
    /// Real time: each of those processes keeps one CPU out of idle with a spinning thread of the lowest
    /// priority (SCHED_IDLE), so a message wakes its receive thread by preemption instead of from an idle
    /// CPU. Costs one core per process: for HIL rigs with cores to spare (docs/BENCHMARKS.md). Lockstep
    /// ignores it.
    pub busy_poll: bool,
}

impl Default for RunParams {
    fn default() -> Self {
        Self {
            name: "reference".into(),
            duration: 600.0,
            seed: 1,
            pacing: Pacing::Lockstep,
            real_time_factor: 1.0,
            plant_step: 0.002,
            exchange_interval: 0.01,
            lockstep_timeout: 5.0,
            on_node_loss: OnNodeLoss::Fail,
            watchdog_timeout: 0.1,
            startup_timeout: 30.0,
            realtime_priority: 40,
            busy_poll: false,
        }
    }
}

impl RunParams {
    /// Number of plant steps per exchange.
    pub fn substeps(&self) -> u32 {
        (self.exchange_interval / self.plant_step).round().max(1.0) as u32
    }
    /// Number of exchanges in the run.
    pub fn exchanges(&self) -> u64 {
        (self.duration / self.exchange_interval).round() as u64
    }

    /// Check ranges.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.name.is_empty() || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(ScenarioError::range(
                "run.name",
                &self.name,
                "must be non-empty ASCII letters, digits, '-' or '_' (it is a topic segment)",
            ));
        }
        check_range("run.duration", self.duration, 0.0, 86_400.0)?;
        check_range("run.real_time_factor", self.real_time_factor, 0.01, 100.0)?;
        check_range("run.plant_step", self.plant_step, 1e-5, 0.1)?;
        check_range("run.exchange_interval", self.exchange_interval, 1e-4, 1.0)?;
        let ratio = self.exchange_interval / self.plant_step;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(ScenarioError::range(
                "run.exchange_interval",
                self.exchange_interval,
                format!("must be a whole multiple of run.plant_step = {}", self.plant_step),
            ));
        }
        check_range("run.lockstep_timeout", self.lockstep_timeout, 0.001, 3600.0)?;
        check_range("run.watchdog_timeout", self.watchdog_timeout, 0.001, 60.0)?;
        check_range("run.startup_timeout", self.startup_timeout, 0.0, 3600.0)?;
        if !(0..=49).contains(&self.realtime_priority) {
            return Err(ScenarioError::range(
                "run.realtime_priority",
                self.realtime_priority,
                "must be 0 (normal scheduler) to 49 (below sim-server's stepping thread at 50)",
            ));
        }
        Ok(())
    }
}
