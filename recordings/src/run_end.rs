//! When the recorder closes its file: the end-of-run rule, as plain state without a network (the recorder's
//! writer thread feeds it what arrives and asks it after every message or timeout).
//!
//! - A terminal `sim/status` (finished, stopped, failed) is believed once sim-server's liveliness token is gone
//!   within [`hmc_bus::RUN_END_CONFIRM_MS`]; while the server stays on the bus longer, it is logged as suspect
//!   and ignored (any client of a bus without access control can publish `sim/status`, docs/security.md).
//! - With no server token ever seen (a recorder on a hub without sim-server), a terminal status is taken at once.
//! - sim-server gone without a final status, and not back within the same time: the run ended too.
//! - Then the recorder drains for `--drain`, and up to [`DRAIN_MAX_FOR_FINAL_S`] longer while a node that
//!   reported a status has not sent its final one (`seq` = [`hmc_bus::FINAL_STATUS_SEQ`]).
//! - `--no-stop-at-end`: none of this; the recorder runs until it is signalled.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use hmc_messages::{RunState, Status};

/// How much longer than `--drain` the recorder waits for a node's final status after the run ended \[s\].
pub const DRAIN_MAX_FOR_FINAL_S: f64 = 3.0;

/// What the writer does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// Go on recording.
    Record,
    /// The run ended and the drain is over: close the file.
    Close,
}

/// The end-of-run state of one recording.
#[derive(Debug, Clone)]
pub struct RunEnd {
    drain: Duration,
    stop_at_end: bool,
    confirm: Duration,
    /// The drain ends here (the run has ended).
    end_at: Option<Instant>,
    /// A terminal status waiting for sim-server to leave the bus: (state, step, since).
    terminal: Option<(RunState, u64, Instant)>,
    /// sim-server's token gone without a final status, since.
    gone_since: Option<Instant>,
    /// Nodes that reported a status: has their final one arrived?
    finals: BTreeMap<String, bool>,
}

impl RunEnd {
    /// The rule for a recorder draining `drain` after the end; `stop_at_end = false` never ends by itself.
    pub fn new(drain: Duration, stop_at_end: bool) -> Self {
        Self {
            drain,
            stop_at_end,
            confirm: Duration::from_millis(hmc_bus::RUN_END_CONFIRM_MS),
            end_at: None,
            terminal: None,
            gone_since: None,
            finals: BTreeMap::new(),
        }
    }

    /// A node's status (`node/<name>/status`) with sequence number `seq` arrived.
    pub fn node_status(&mut self, node: &str, seq: u64) {
        *self.finals.entry(node.to_string()).or_insert(false) |= seq == hmc_bus::FINAL_STATUS_SEQ;
    }

    /// A `sim/status` arrived at `now`; `server_seen`: sim-server's token was seen at some time.
    pub fn sim_status(&mut self, st: &Status, server_seen: bool, now: Instant) {
        if !self.stop_at_end || self.end_at.is_some() || self.terminal.is_some() {
            return;
        }
        if !matches!(st.state, RunState::Finished | RunState::Stopped | RunState::Failed) {
            return;
        }
        if let Some(why) = hmc_bus::contradiction(st) {
            tracing::warn!("suspect sim/status: {why}; waiting for sim-server to confirm by leaving the bus");
        }
        if server_seen {
            self.terminal = Some((st.state, st.step, now));
        } else {
            tracing::info!(state = ?st.state, "run ended; draining for {:?}", self.drain);
            self.end_at = Some(now + self.drain);
        }
    }

    /// What to do at `now`, with sim-server's token gone (`server_gone`) or not.
    pub fn poll(&mut self, now: Instant, server_gone: bool) -> Next {
        if let Some(t) = self.end_at {
            let waiting = self.finals.values().any(|done| !done);
            if now >= t && (!waiting || now >= t + Duration::from_secs_f64(DRAIN_MAX_FOR_FINAL_S)) {
                if waiting {
                    let missing: Vec<&String> = self.finals.iter().filter(|(_, d)| !**d).map(|(n, _)| n).collect();
                    tracing::warn!(?missing, "no final status from these nodes; closing the recording");
                }
                return Next::Close;
            }
        }
        if !server_gone {
            self.gone_since = None;
        }
        if self.end_at.is_none() && server_gone && (self.terminal.is_some() || self.stop_at_end) {
            match self.terminal.take() {
                Some((state, _, _)) => {
                    tracing::info!(?state, "run ended; draining for {:?}", self.drain);
                    self.end_at = Some(now + self.drain);
                }
                None => {
                    let since = *self.gone_since.get_or_insert(now);
                    if now.saturating_duration_since(since) >= self.confirm {
                        tracing::warn!(
                            "sim-server left the bus without a final status and is not back after {:.1} s; draining for {:?}",
                            self.confirm.as_secs_f64(),
                            self.drain
                        );
                        self.end_at = Some(now + self.drain);
                    }
                }
            }
        }
        if let Some((state, step, since)) = self.terminal {
            if now.saturating_duration_since(since) >= self.confirm {
                tracing::warn!(
                    ?state,
                    step,
                    "suspect sim/status ignored: sim-server is still on the bus {:.1} s later; recording goes on \
                     (any client of a bus without access control can publish sim/status: docs/security.md)",
                    self.confirm.as_secs_f64()
                );
                self.terminal = None;
            }
        }
        Next::Record
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(state: RunState) -> Status {
        Status { state, step: 6000, sim_time: 60.0, duration: 60.0, ..Default::default() }
    }

    const DRAIN: Duration = Duration::from_millis(500);

    fn ms(t0: Instant, ms: u64) -> Instant {
        t0 + Duration::from_millis(ms)
    }

    #[test]
    fn a_final_status_closes_once_the_server_leaves_and_the_drain_is_over() {
        let t0 = Instant::now();
        let mut r = RunEnd::new(DRAIN, true);
        r.sim_status(&status(RunState::Finished), true, t0);
        assert_eq!(r.poll(ms(t0, 100), false), Next::Record, "sim-server still on the bus");
        assert_eq!(r.poll(ms(t0, 300), true), Next::Record, "gone: the drain starts");
        assert_eq!(r.poll(ms(t0, 799), true), Next::Record);
        assert_eq!(r.poll(ms(t0, 800), true), Next::Close);
    }

    #[test]
    fn a_final_status_while_the_server_stays_is_ignored_and_a_later_real_end_still_counts() {
        let t0 = Instant::now();
        let confirm = hmc_bus::RUN_END_CONFIRM_MS;
        let mut r = RunEnd::new(DRAIN, true);
        r.sim_status(&status(RunState::Finished), true, t0);
        assert_eq!(r.poll(ms(t0, confirm), false), Next::Record, "suspect: ignored");
        // The server leaves later without any new status: that is the real end (after the confirmation time).
        let t1 = ms(t0, confirm + 1000);
        assert_eq!(r.poll(t1, true), Next::Record);
        assert_eq!(r.poll(t1 + Duration::from_millis(confirm - 1), true), Next::Record, "may come back");
        let t2 = t1 + Duration::from_millis(confirm);
        assert_eq!(r.poll(t2, true), Next::Record, "gone for good: the drain starts");
        assert_eq!(r.poll(t2 + DRAIN, true), Next::Close);
    }

    #[test]
    fn a_server_that_leaves_and_comes_back_does_not_end_the_run() {
        let t0 = Instant::now();
        let confirm = hmc_bus::RUN_END_CONFIRM_MS;
        let mut r = RunEnd::new(DRAIN, true);
        assert_eq!(r.poll(t0, true), Next::Record);
        assert_eq!(r.poll(ms(t0, confirm - 1), false), Next::Record, "back (a TLS link that reconnects)");
        assert_eq!(r.poll(ms(t0, confirm + 10), true), Next::Record, "gone again: the time starts again");
        assert_eq!(r.poll(ms(t0, 2 * confirm + 10) + DRAIN, true), Next::Record, "the drain has only started");
    }

    #[test]
    fn without_a_server_token_a_final_status_drains_at_once() {
        let t0 = Instant::now();
        let mut r = RunEnd::new(DRAIN, true);
        r.sim_status(&status(RunState::Stopped), false, t0);
        assert_eq!(r.poll(ms(t0, 499), false), Next::Record);
        assert_eq!(r.poll(ms(t0, 500), false), Next::Close);
    }

    #[test]
    fn the_drain_waits_for_final_node_statuses_up_to_its_limit() {
        let t0 = Instant::now();
        let mut r = RunEnd::new(DRAIN, true);
        r.node_status("wind-node", 7);
        r.node_status("controller-node", 9);
        r.node_status("controller-node", hmc_bus::FINAL_STATUS_SEQ);
        r.sim_status(&status(RunState::Finished), false, t0);
        assert_eq!(r.poll(ms(t0, 600), false), Next::Record, "wind-node's final status is missing");
        r.node_status("wind-node", hmc_bus::FINAL_STATUS_SEQ);
        assert_eq!(r.poll(ms(t0, 700), false), Next::Close);
        // Never sent: closed at drain + DRAIN_MAX_FOR_FINAL_S.
        let mut r = RunEnd::new(DRAIN, true);
        r.node_status("wind-node", 7);
        r.sim_status(&status(RunState::Failed), false, t0);
        let limit = DRAIN + Duration::from_secs_f64(DRAIN_MAX_FOR_FINAL_S);
        assert_eq!(r.poll(t0 + limit - Duration::from_millis(1), false), Next::Record);
        assert_eq!(r.poll(t0 + limit, false), Next::Close);
    }

    #[test]
    fn running_statuses_and_no_stop_at_end_never_close() {
        let t0 = Instant::now();
        let mut r = RunEnd::new(DRAIN, true);
        r.sim_status(&status(RunState::Running), true, t0);
        assert_eq!(r.poll(ms(t0, 10_000), false), Next::Record);
        let mut r = RunEnd::new(DRAIN, false);
        r.sim_status(&status(RunState::Finished), false, t0);
        assert_eq!(r.poll(ms(t0, 60_000), true), Next::Record, "--no-stop-at-end: only a signal ends it");
    }
}
