//! Inputs of the plant (wind loads, commands): arrival, classification against the exchange, and the held
//! (zero-order-hold) value.
//!
//! Both Zenoh subscribers decode in their callback (counting rejections in the node's
//! [`hmc_bus::InputStats`]) and send the valid messages, stamped with their arrival time, into one channel
//! that the stepping thread reads. Classification by the `step` a message answers:
//!
//! | mode | message step `s` | verdict |
//! |---|---|---|
//! | lockstep, waiting for answers to state k | `s == k` (first) | fresh: used |
//! | | `s < k`, or a second answer to k | stale: ignored |
//! | | `s > k` | wrong step (rejected: from the future) |
//! | real time, advancing k−1 → k (answers to k−1 expected) | `s == k−1` | fresh: used |
//! | | `held < s < k−1` | late: used (newest information), counted |
//! | | `s <= held` | stale: ignored |
//! | | `s > k−1` | wrong step (rejected) |

use std::time::Instant;

use hmc_messages::{Command, WindLoads};

/// A valid message and when it arrived.
#[derive(Debug, Clone)]
pub struct Arrival<T> {
    /// The decoded, validated message.
    pub msg: T,
    /// When the subscriber callback received it.
    pub at: Instant,
}

/// What the subscribers send to the stepping thread.
#[derive(Debug, Clone)]
pub enum Input {
    /// `wind/loads`.
    Wind(Arrival<WindLoads>),
    /// `controller/command`.
    Command(Arrival<Command>),
}

/// Messages that answer a plant-state step.
pub trait Answer {
    /// The plant-state step the message answers.
    fn step(&self) -> u64;
}

impl Answer for WindLoads {
    fn step(&self) -> u64 {
        self.step
    }
}

impl Answer for Command {
    fn step(&self) -> u64 {
        self.step
    }
}

/// How a message fits the exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Answers the expected step: used.
    Fresh,
    /// Answers an older step than expected but newer than the held one (real time): used, counted late.
    Late,
    /// Older than (or a repeat of) what is held: ignored, counted stale.
    Stale,
    /// Answers a step that has not been published yet: rejected (`wrong_step`).
    Future,
}

/// The held value of one input (zero-order hold) and whether a fresh one came this exchange.
#[derive(Debug, Clone)]
pub struct Held<T> {
    msg: Option<T>,
    arrived: Option<Instant>,
    updated: bool,
}

impl<T> Default for Held<T> {
    fn default() -> Self {
        Self { msg: None, arrived: None, updated: false }
    }
}

impl<T: Answer + Clone> Held<T> {
    /// Nothing held.
    pub fn new() -> Self {
        Self::default()
    }

    /// The held message.
    pub fn get(&self) -> Option<&T> {
        self.msg.as_ref()
    }

    /// Step of the held message.
    pub fn step(&self) -> Option<u64> {
        self.msg.as_ref().map(Answer::step)
    }

    /// Arrival time of the held message.
    pub fn arrived(&self) -> Option<Instant> {
        self.arrived
    }

    /// Forget the held value (reset).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    fn hold(&mut self, a: Arrival<T>) {
        self.msg = Some(a.msg);
        self.arrived = Some(a.at);
        self.updated = true;
    }

    /// Lockstep: would [`Held::offer_lockstep`] use a message answering step `s` (verdict fresh)?
    pub fn would_use_lockstep(&self, s: u64, k: u64) -> bool {
        s == k && !(self.updated && self.step() == Some(k))
    }

    /// Real time: would [`Held::offer_realtime`] use a message answering step `s` (fresh or late)?
    pub fn would_use_realtime(&self, s: u64, k: u64) -> bool {
        s <= k && self.step().is_none_or(|h| s > h)
    }

    /// Lockstep: offer a message while waiting for the answers to state `k`.
    pub fn offer_lockstep(&mut self, a: Arrival<T>, k: u64) -> Verdict {
        let s = a.msg.step();
        if s > k {
            Verdict::Future
        } else if s < k || (self.updated && self.step() == Some(k)) {
            Verdict::Stale
        } else {
            self.hold(a);
            Verdict::Fresh
        }
    }

    /// Real time: offer a message while the plant is at step `k` (answers to `k` are the freshest possible).
    pub fn offer_realtime(&mut self, a: Arrival<T>, k: u64) -> Verdict {
        let s = a.msg.step();
        if s > k {
            return Verdict::Future;
        }
        if self.step().is_some_and(|h| s <= h) {
            return Verdict::Stale;
        }
        self.hold(a);
        if s == k {
            Verdict::Fresh
        } else {
            Verdict::Late
        }
    }

    /// True when a fresh (or late) value came since the last [`Held::take_updated`]; keeps the mark.
    pub fn is_updated(&self) -> bool {
        self.updated
    }

    /// True when this exchange got a fresh (or late) value since the last call; clears the mark.
    pub fn take_updated(&mut self) -> bool {
        std::mem::take(&mut self.updated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(step: u64) -> Arrival<Command> {
        Arrival { msg: Command { step, ..Default::default() }, at: Instant::now() }
    }

    #[test]
    fn would_use_agrees_with_the_offer() {
        for held in [None, Some(3u64), Some(4), Some(5)] {
            for updated in [false, true] {
                for s in 0..8u64 {
                    let k = 5;
                    let mut h: Held<Command> = Held::new();
                    if let Some(x) = held {
                        h.offer_realtime(cmd(x), x);
                        if !updated {
                            h.take_updated();
                        }
                    }
                    let (mut a, mut b) = (h.clone(), h.clone());
                    assert_eq!(
                        h.would_use_lockstep(s, k),
                        a.offer_lockstep(cmd(s), k) == Verdict::Fresh,
                        "lockstep {held:?} {updated} {s}"
                    );
                    assert_eq!(
                        h.would_use_realtime(s, k),
                        matches!(b.offer_realtime(cmd(s), k), Verdict::Fresh | Verdict::Late),
                        "real time {held:?} {updated} {s}"
                    );
                }
            }
        }
    }

    #[test]
    fn lockstep_takes_exactly_the_answer_to_the_current_step() {
        let mut h = Held::new();
        assert_eq!(h.offer_lockstep(cmd(3), 4), Verdict::Stale);
        assert_eq!(h.offer_lockstep(cmd(5), 4), Verdict::Future);
        assert_eq!(h.get().map(|c| c.step), None);
        assert_eq!(h.offer_lockstep(cmd(4), 4), Verdict::Fresh);
        // A repeat of the answer to 4 (a node that got state 4 twice) is ignored.
        assert_eq!(h.offer_lockstep(cmd(4), 4), Verdict::Stale);
        assert!(h.take_updated());
        assert!(!h.take_updated());
        assert_eq!(h.offer_lockstep(cmd(5), 5), Verdict::Fresh);
        assert_eq!(h.step(), Some(5));
    }

    #[test]
    fn real_time_holds_the_newest_answer_and_counts_late_and_stale() {
        let mut h = Held::new();
        assert_eq!(h.offer_realtime(cmd(7), 9), Verdict::Late);
        assert_eq!(h.offer_realtime(cmd(6), 9), Verdict::Stale);
        assert_eq!(h.offer_realtime(cmd(7), 9), Verdict::Stale);
        assert_eq!(h.offer_realtime(cmd(9), 9), Verdict::Fresh);
        assert_eq!(h.offer_realtime(cmd(10), 9), Verdict::Future);
        assert_eq!(h.step(), Some(9));
        assert!(h.take_updated());
        // Nothing new: the held command stays (zero-order hold), not marked updated.
        assert!(!h.take_updated());
        assert_eq!(h.step(), Some(9));
    }
}
