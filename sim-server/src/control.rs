//! Control over Zenoh: the `sim/control` queryable and the flags it sets for the stepping thread.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use std::sync::Arc;

use anyhow::{anyhow, Result};
use hmc_messages::{decode, encode, ControlReply, ControlRequest, RunState, Status, Topics, SCHEMA_VERSION};

/// Flags shared between the queryable (and the signal handler) and the stepping thread.
#[derive(Debug)]
pub struct ControlShared {
    /// Stepping may begin (set at start unless `--wait-start`, or by a `start` request).
    pub started: AtomicBool,
    /// Stepping is paused.
    pub paused: AtomicBool,
    /// The run must stop (control request, Ctrl-C, SIGTERM).
    pub stop: AtomicBool,
    /// A reset was requested; the stepping thread clears it when done.
    pub reset: AtomicBool,
    /// Latest status, for `get_status` replies.
    pub status: Mutex<Status>,
    /// The scenario in force, for `get_scenario` replies.
    pub scenario: serde_json::Value,
}

impl ControlShared {
    /// Flags for a run that starts at once (`started = !wait_start`).
    pub fn new(wait_start: bool, status: Status, scenario: serde_json::Value) -> Self {
        Self {
            started: AtomicBool::new(!wait_start),
            paused: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            reset: AtomicBool::new(false),
            status: Mutex::new(status),
            scenario,
        }
    }

    /// The latest status.
    pub fn status(&self) -> Status {
        self.status.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// Store the latest status.
    pub fn set_status(&self, status: &Status) {
        if let Ok(mut s) = self.status.lock() {
            s.clone_from(status);
        }
    }

    /// Request a stop.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// True once a stop was requested.
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// Carry out a control request and build the reply.
    pub fn handle(&self, request: &ControlRequest) -> ControlReply {
        let state = self.status().state;
        let terminal = matches!(state, RunState::Finished | RunState::Stopped | RunState::Failed);
        let (ok, message) = match request {
            ControlRequest::Start => {
                if terminal {
                    (false, format!("run already ended ({state:?})"))
                } else if self.started.swap(true, Ordering::SeqCst) {
                    (true, "already started".to_string())
                } else {
                    (true, "started".to_string())
                }
            }
            ControlRequest::Pause => {
                if terminal {
                    (false, format!("run already ended ({state:?})"))
                } else {
                    self.paused.store(true, Ordering::SeqCst);
                    (true, "paused".to_string())
                }
            }
            ControlRequest::Resume => {
                if terminal {
                    (false, format!("run already ended ({state:?})"))
                } else {
                    self.paused.store(false, Ordering::SeqCst);
                    self.started.store(true, Ordering::SeqCst);
                    (true, "resumed".to_string())
                }
            }
            ControlRequest::Stop => {
                self.request_stop();
                (true, "stopping".to_string())
            }
            ControlRequest::Reset => {
                if terminal {
                    (false, format!("run already ended ({state:?})"))
                } else {
                    self.paused.store(true, Ordering::SeqCst);
                    self.reset.store(true, Ordering::SeqCst);
                    (true, "reset to step 0 requested; paused until resume".to_string())
                }
            }
            ControlRequest::GetScenario => (true, "scenario".to_string()),
            ControlRequest::GetStatus => (true, "status".to_string()),
        };
        ControlReply {
            schema_version: SCHEMA_VERSION,
            ok,
            message,
            status: Some(self.status()),
            scenario: matches!(request, ControlRequest::GetScenario).then(|| self.scenario.clone()),
        }
    }
}

/// Answer `sim/control` queries (`{"request":"pause"}`, …) with `control` until the task is aborted; a
/// malformed request gets a reply saying what was expected, with the status.
pub async fn serve(
    session: &zenoh::Session,
    topics: &Topics,
    control: Arc<ControlShared>,
) -> Result<tokio::task::JoinHandle<()>> {
    let queryable = session
        .declare_queryable(topics.control())
        .await
        .map_err(|e| anyhow!("queryable {}: {e}", topics.control()))?;
    Ok(tokio::spawn(async move {
        while let Ok(query) = queryable.recv_async().await {
            let bytes = query.payload().map(|p| p.to_bytes().to_vec()).unwrap_or_default();
            let reply = match decode::<ControlRequest>(&bytes) {
                Ok(req) => {
                    tracing::info!("control request: {req:?}");
                    control.handle(&req)
                }
                Err(e) => ControlReply {
                    schema_version: SCHEMA_VERSION,
                    ok: false,
                    message: format!("{e}; expected e.g. {{\"request\":\"pause\"}}"),
                    status: Some(control.status()),
                    scenario: None,
                },
            };
            if let Err(e) = query.reply(query.key_expr().clone(), encode(&reply)).await {
                tracing::warn!("cannot reply to control query: {e}");
            }
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_set_the_flags_and_ended_runs_refuse_them() {
        let c = ControlShared::new(true, Status::default(), serde_json::json!({"run": {}}));
        assert!(!c.started.load(Ordering::SeqCst));
        assert!(c.handle(&ControlRequest::Start).ok);
        assert!(c.started.load(Ordering::SeqCst));
        c.handle(&ControlRequest::Pause);
        assert!(c.paused.load(Ordering::SeqCst));
        c.handle(&ControlRequest::Resume);
        assert!(!c.paused.load(Ordering::SeqCst));
        c.handle(&ControlRequest::Reset);
        assert!(c.reset.load(Ordering::SeqCst) && c.paused.load(Ordering::SeqCst));
        let r = c.handle(&ControlRequest::GetScenario);
        assert_eq!(r.scenario, Some(serde_json::json!({"run": {}})));
        assert!(c.handle(&ControlRequest::GetStatus).scenario.is_none());
        c.set_status(&Status { state: RunState::Finished, ..Default::default() });
        assert!(!c.handle(&ControlRequest::Resume).ok);
        assert!(c.handle(&ControlRequest::Stop).ok);
        assert!(c.stop_requested());
    }
}
