//! Lockstep pacing: publish state k, wait for the wind loads and the command of step k (or the node-loss
//! policy), advance; a silent node fails the run naming it and the step.

use super::*;

impl Stepper {
    pub(super) fn run_lockstep(&mut self) -> Result<(), Halt> {
        let n = self.scenario.run.exchanges();
        let pb = self.progress_bar();
        let mut last_bar = Instant::now();
        self.publish_state();
        let first = self.step;
        loop {
            self.wait_for_answers(self.step == first, true)?;
            if self.step >= n {
                // The answers to the last state are in: every node has seen the whole run.
                break;
            }
            self.advance()?;
            self.publish_state();
            self.publish_status(RunState::Running, false);
            if let Some(pb) = &pb {
                if last_bar.elapsed() >= Duration::from_millis(100) {
                    last_bar = Instant::now();
                    let wall = self.run_start.elapsed().as_secs_f64();
                    pb.set_position(self.step);
                    pb.set_message(format!(
                        "{:.1}/{:.0} s  ×{:.1} real time",
                        self.sim_time(),
                        self.scenario.run.duration,
                        if wall > 0.0 { self.sim_time() / wall } else { 0.0 }
                    ));
                }
            }
            if self.control.stop_requested() {
                return Err(Halt::Stop);
            }
            if (self.control.paused.load(Ordering::SeqCst) || self.control.reset.load(Ordering::SeqCst))
                && !self.hold_while_paused()
            {
                return Err(Halt::Stop);
            }
        }
        if let Some(pb) = pb {
            pb.set_position(n);
            pb.finish();
        }
        Ok(())
    }

    /// Wait for the answers to the current state (lockstep, and the first exchange of a real-time run).
    /// `first`: the first exchange of the run, which may take up to `run.startup_timeout` (a node
    /// subscribing late, an external controller started by hand), republishes the state every
    /// [`REPUBLISH_MS`] until answered, and reports the run `idle` meanwhile (it is not stepping yet).
    /// `consume`: clear the "fresh" marks of the answers (lockstep); real time keeps them for its first
    /// exchange, which then uses the answers to state 0 as fresh ones.
    pub(super) fn wait_for_answers(&mut self, first: bool, consume: bool) -> Result<(), Halt> {
        let k = self.step;
        let run = &self.scenario.run;
        let timeout = Duration::from_secs_f64(if first {
            run.startup_timeout.max(run.lockstep_timeout)
        } else {
            run.lockstep_timeout
        });
        let on_loss = run.on_node_loss;
        // An in-process node that failed answering this state will not answer it: say why now, not after
        // the timeout as a silent node.
        if let Some(e) = self.local_failure.take() {
            return Err(Halt::Fail(e));
        }
        let shown = if first { RunState::Idle } else { RunState::Running };
        let before = self.stats.snapshot();
        let mut deadline = Instant::now() + timeout;
        let mut republish_at = Instant::now() + Duration::from_millis(REPUBLISH_MS);
        let mut have_wind = self.wind.step() == Some(k) && self.wind.is_updated();
        let mut have_cmd = !self.expect.commands || (self.command.step() == Some(k) && self.command.is_updated());
        while !(have_wind && have_cmd) {
            let now = Instant::now();
            let slice = deadline.saturating_duration_since(now).min(Duration::from_millis(50));
            match self.inputs.recv_timeout(slice) {
                Ok(input) => match self.offer_lockstep(input, k) {
                    Offered::Wind(v) => have_wind |= v == Verdict::Fresh,
                    Offered::Command(v) => have_cmd |= v == Verdict::Fresh || !self.expect.commands,
                    Offered::Refused => {}
                },
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(Halt::Fail("input channel closed (subscribers gone)".into()));
                }
            }
            if self.control.stop_requested() {
                return Err(Halt::Stop);
            }
            self.publish_status(shown, false);
            let now = Instant::now();
            if first && now >= republish_at {
                self.republish_state();
                republish_at = now + Duration::from_millis(REPUBLISH_MS);
            }
            if now >= deadline {
                let text = self.no_answer_text(have_wind, have_cmd, &before, timeout);
                match on_loss {
                    OnNodeLoss::Fail => return Err(Halt::Fail(format!("{text} (run.on_node_loss = fail)"))),
                    OnNodeLoss::Wait => {
                        tracing::warn!("{text}; waiting (run.on_node_loss = wait), state republished");
                        self.republish_state();
                        deadline = now + timeout;
                    }
                }
            }
        }
        if consume {
            self.wind.take_updated();
            self.command.take_updated();
        }
        if self.stepping_since.is_none() {
            self.stepping_since = Some((Instant::now(), self.step));
        }
        Ok(())
    }

    /// Why the answers to the current state did not come, naming the nodes: "did not answer" for a node
    /// that sent nothing since the wait began, what became of its messages for one whose every message
    /// was refused (rejected, or valid but answering another step).
    pub(super) fn no_answer_text(
        &self,
        have_wind: bool,
        have_cmd: bool,
        before: &[hmc_messages::InputCounters],
        timeout: Duration,
    ) -> String {
        let now = self.stats.snapshot();
        let find = |list: &[hmc_messages::InputCounters], topic: &str| {
            list.iter().find(|c| c.topic == topic).cloned().unwrap_or_default()
        };
        let mut silent: Vec<&str> = Vec::new();
        let mut refused: Vec<String> = Vec::new();
        for (have, topic, name) in
            [(have_wind, WIND_TOPIC, "wind-node"), (have_cmd, COMMAND_TOPIC, self.expect.controller_name.as_str())]
        {
            if have {
                continue;
            }
            let (a, b) = (find(&now, topic), find(before, topic));
            let received = a.received.saturating_sub(b.received);
            if received == 0 {
                silent.push(name);
                continue;
            }
            let mut why: Vec<String> = a
                .rejected
                .iter()
                .map(|(reason, n)| (reason, n.saturating_sub(b.rejected.get(reason).copied().unwrap_or(0))))
                .filter(|(_, n)| *n > 0)
                .map(|(reason, n)| format!("rejected {reason} {n}"))
                .collect();
            let stale = a.stale.saturating_sub(b.stale);
            if stale > 0 {
                why.push(format!("stale {stale} (an older step, or a second answer)"));
            }
            refused.push(format!(
                "{name} sent {received} message{} on {topic}, none a valid answer ({})",
                if received == 1 { "" } else { "s" },
                why.join(", ")
            ));
        }
        let pacing = match self.scenario.run.pacing {
            Pacing::Lockstep => "lockstep",
            Pacing::RealTime => "real time, first exchange",
        };
        let what = format!(
            "plant state step {} (t = {:.3} s) within {:.3} s",
            self.step,
            self.sim_time(),
            timeout.as_secs_f64()
        );
        let mut text = if silent.is_empty() {
            format!("{pacing}: no valid answer to {what}: {}", refused.join("; "))
        } else {
            let mut t = format!("{pacing}: {} did not answer {what}", silent.join(" and "));
            for r in &refused {
                t.push_str(&format!("; {r}"));
            }
            t
        };
        if !refused.is_empty() {
            text.push_str(" (every field is checked: docs/controller-contract.md, \"Rejections\")");
        }
        text
    }

    // --------------------------------------------------------------------------------------------
    // Real time
    // --------------------------------------------------------------------------------------------
}
