//! Real-time pacing: step starts on the wall clock (sleep, then spin), the newest answers held, the watchdog
//! that trips the safe state when the controller falls silent.

use super::*;

impl Stepper {
    pub(super) fn run_realtime(&mut self) -> Result<(), Halt> {
        set_timer_slack();
        match set_thread_priority(STEPPER_PRIORITY) {
            Ok(()) => tracing::info!("stepping thread: SCHED_FIFO priority {STEPPER_PRIORITY}"),
            Err(e) => {
                tracing::info!("stepping thread: no real-time priority ({e}); jitter depends on the machine's load")
            }
        }
        let n = self.scenario.run.exchanges();
        let period = Duration::from_secs_f64(self.dt() / self.scenario.run.real_time_factor);
        let watchdog = Duration::from_secs_f64(self.scenario.run.watchdog_timeout);
        self.publish_state();
        // The first exchange starts like a lockstep one: the wall clock starts once state 0 is answered
        // (up to run.startup_timeout, state 0 re-sent every second), so a controller that comes up late
        // finds the plant at step 0, not in the safe state hundreds of steps later. Its answers are then
        // used (fresh) by the first exchange.
        self.wait_for_answers(true, false)?;
        let mut origin = Instant::now();
        let mut origin_step = self.step;
        let mut last_command = Instant::now();
        self.stepping_since = Some((origin, self.step));
        while self.step < n {
            let due = origin + period * ((self.step + 1 - origin_step) as u32);
            sleep_until(due);
            let start = Instant::now();
            let late = start.saturating_duration_since(due);
            self.jitter.record(late);
            self.lag_s = late.as_secs_f64();
            self.lag_max_s = self.lag_max_s.max(self.lag_s);
            if late > period {
                self.overruns += 1;
            }
            // Take every input that arrived since the last exchange (zero-order hold of the newest).
            let k = self.step;
            while let Ok(input) = self.inputs.try_recv() {
                match input {
                    Input::Wind(a) => {
                        let s = a.msg.step;
                        let v = self.wind.offer_realtime(a, k);
                        self.count(WIND_TOPIC, v, s);
                    }
                    Input::Command(a) => {
                        if !self.admit_command(&a) {
                            continue;
                        }
                        let s = a.msg.step;
                        self.record_latency(&a);
                        let v = self.command.offer_realtime(a, k);
                        self.count(COMMAND_TOPIC, v, s);
                        self.lock_controller(v);
                        if matches!(v, Verdict::Fresh | Verdict::Late) {
                            last_command = self.command.arrived().unwrap_or(start);
                        }
                    }
                }
            }
            if !self.wind.take_updated() {
                self.stats.missing(WIND_TOPIC);
            }
            if self.expect.commands {
                if !self.command.take_updated() {
                    self.stats.missing(COMMAND_TOPIC);
                }
                let silent = start.saturating_duration_since(last_command);
                let safe = silent > watchdog;
                if safe != self.safe_state {
                    if safe {
                        tracing::warn!(
                            "watchdog: no valid command for {:.0} ms at step {k}: actuators to the safe state",
                            silent.as_secs_f64() * 1e3
                        );
                    } else {
                        tracing::info!("watchdog: commands resumed at step {k}: back to normal control");
                    }
                    self.safe_state = safe;
                }
            }
            self.advance()?;
            self.publish_state();
            self.publish_status(RunState::Running, false);
            if self.control.stop_requested() {
                return Err(Halt::Stop);
            }
            if self.control.paused.load(Ordering::SeqCst) || self.control.reset.load(Ordering::SeqCst) {
                if !self.hold_while_paused() {
                    return Err(Halt::Stop);
                }
                // Re-anchor the schedule: the wall clock does not count the pause.
                origin = Instant::now();
                origin_step = self.step;
                last_command = Instant::now();
            }
        }
        Ok(())
    }
}
