//! The replay's control queryable `<prefix>/replay/control` as plain state: what each request does to the
//! playback, and the reply it gets (tested without a network).

use serde::{Deserialize, Serialize};

/// Request on `<prefix>/replay/control`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
///
/// The requests without arguments are empty struct variants, not unit variants: serde applies
/// `deny_unknown_fields` to the struct variants of an internally tagged enum only, so `{"request":"pause",
/// "extra":1}` is refused like any other unknown field. On the wire they are `{"request":"pause"}` either way.
#[serde(tag = "request", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReplayRequest {
    /// Stop publishing until `resume`.
    Pause {},
    /// Continue after `pause` (or a `--paused` start).
    Resume {},
    /// Jump to `time` seconds from the start of the timeline.
    Seek {
        /// Target \[s\].
        time: f64,
    },
    /// Report the state.
    Status {},
}

/// Reply on `<prefix>/replay/control`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayReply {
    /// The request was carried out.
    pub ok: bool,
    /// `playing`, `paused` or `finished`.
    pub state: String,
    /// Position on the timeline \[s\].
    pub time: f64,
    /// Messages published so far.
    pub published: u64,
    /// Why not, when `ok` is false.
    pub message: String,
}

/// The playback's state, shared between the publishing loop and the control queryable.
#[derive(Debug)]
pub(super) struct Control {
    /// Publishing stopped until `resume`.
    pub(super) paused: bool,
    /// A seek the loop has not carried out yet \[s\].
    pub(super) seek: Option<f64>,
    /// Position on the timeline \[s\].
    pub(super) time: f64,
    /// Messages published so far.
    pub(super) published: u64,
    /// The last message is out (and no `--loop`).
    pub(super) finished: bool,
}

impl Control {
    /// At `time` on the timeline, playing or (`--paused`) not.
    pub(super) fn new(paused: bool, time: f64) -> Self {
        Self { paused, seek: None, time, published: 0, finished: false }
    }

    /// Carry out a request (or refuse it: a bad request, a seek to a non-finite time) and say so.
    pub(super) fn answer(&mut self, request: Result<ReplayRequest, String>) -> ReplayReply {
        let done = match request {
            Ok(ReplayRequest::Pause {}) => {
                self.paused = true;
                Ok(())
            }
            Ok(ReplayRequest::Resume {}) => {
                self.paused = false;
                Ok(())
            }
            Ok(ReplayRequest::Seek { time }) if time.is_finite() => {
                self.seek = Some(time);
                self.time = time;
                Ok(())
            }
            Ok(ReplayRequest::Seek { .. }) => Err("seek time must be finite".to_string()),
            Ok(ReplayRequest::Status {}) => Ok(()),
            Err(e) => Err(e),
        };
        let state = if self.finished {
            "finished"
        } else if self.paused {
            "paused"
        } else {
            "playing"
        };
        ReplayReply {
            ok: done.is_ok(),
            state: state.into(),
            time: self.time,
            published: self.published,
            message: done.err().unwrap_or_default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pause_resume_and_seek_change_the_playback_and_the_reply_says_so() {
        let mut c = Control::new(false, 2.0);
        let r = c.answer(Ok(ReplayRequest::Status {}));
        assert!(r.ok && r.state == "playing" && r.time == 2.0 && r.message.is_empty(), "{r:?}");
        let r = c.answer(Ok(ReplayRequest::Pause {}));
        assert!(r.ok && r.state == "paused" && c.paused, "{r:?}");
        let r = c.answer(Ok(ReplayRequest::Seek { time: 12.5 }));
        assert!(r.ok && r.time == 12.5 && c.seek == Some(12.5) && r.state == "paused", "{r:?}");
        let r = c.answer(Ok(ReplayRequest::Resume {}));
        assert!(r.ok && r.state == "playing" && !c.paused, "{r:?}");
        c.finished = true;
        c.published = 7;
        let r = c.answer(Ok(ReplayRequest::Status {}));
        assert!(r.state == "finished" && r.published == 7, "{r:?}");
    }

    #[test]
    fn a_bad_request_or_a_non_finite_seek_is_refused_and_changes_nothing() {
        let mut c = Control::new(true, 1.0);
        let r = c.answer(Ok(ReplayRequest::Seek { time: f64::NAN }));
        assert!(!r.ok && r.message.contains("finite") && c.seek.is_none() && r.time == 1.0, "{r:?}");
        let r = c.answer(Err("bad request: unknown variant `rewind`".into()));
        assert!(!r.ok && r.message.contains("rewind") && r.state == "paused", "{r:?}");
    }

    #[test]
    fn requests_are_the_documented_json() {
        let seek: ReplayRequest = serde_json::from_str(r#"{"request":"seek","time":12.5}"#).unwrap();
        assert_eq!(seek, ReplayRequest::Seek { time: 12.5 });
        assert_eq!(serde_json::from_str::<ReplayRequest>(r#"{"request":"pause"}"#).ok(), Some(ReplayRequest::Pause {}));
        assert!(serde_json::from_str::<ReplayRequest>(r#"{"request":"rewind"}"#).is_err());
        assert!(serde_json::from_str::<ReplayRequest>(r#"{"request":"seek","time":1,"speed":2}"#).is_err());
        // Unknown fields are refused beside the requests without arguments too, and those stay bare on the wire.
        for bad in
            [r#"{"request":"pause","extra":1}"#, r#"{"request":"status","time":3}"#, r#"{"request":"resume","x":null}"#]
        {
            assert!(serde_json::from_str::<ReplayRequest>(bad).is_err(), "{bad} accepted");
        }
        assert_eq!(serde_json::to_string(&ReplayRequest::Status {}).ok().as_deref(), Some(r#"{"request":"status"}"#));
    }
}
