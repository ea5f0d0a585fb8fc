//! The step bookkeeping every built-in controller shares (issue #15: it was written three times): a state
//! delivered again gets the same command again, a state from before the last answered one (the plant was
//! reset) restarts the controller bumpless, and the steps since the last answered state set the loops' dt.

use hmc_messages::Command;

/// What a controller does with the plant state of a step.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Exchange {
    /// The state answered last, delivered again: answer with the same command ([`StepGuard::repeat`]).
    Repeat,
    /// A state to compute: `dt` [s] since the last answered one (one exchange interval after a start or a
    /// restart); `first`: nothing answered since the start or the last reset (initialise the loops bumpless
    /// from the actuators); `restart`: the step went back (reset the loops first).
    Step { dt: f64, first: bool, restart: bool },
}

/// The last answered step and command, and the exchange interval.
#[derive(Debug, Clone)]
pub(crate) struct StepGuard {
    h: f64,
    last_step: Option<u64>,
    last_command: Option<Command>,
}

impl StepGuard {
    /// A guard for exchange interval `h` [s].
    pub(crate) fn new(h: f64) -> Self {
        Self { h, last_step: None, last_command: None }
    }

    /// Forget the last answered step (the controller's reset).
    pub(crate) fn reset(&mut self) {
        self.last_step = None;
        self.last_command = None;
    }

    /// What to do with the state of `step`.
    pub(crate) fn begin(&self, step: u64) -> Exchange {
        match self.last_step {
            Some(k) if k == step => Exchange::Repeat,
            Some(k) if step < k => Exchange::Step { dt: self.h, first: true, restart: true },
            Some(k) => Exchange::Step { dt: (step - k) as f64 * self.h, first: false, restart: false },
            None => Exchange::Step { dt: self.h, first: true, restart: false },
        }
    }

    /// The command answering `step` was sent.
    pub(crate) fn answered(&mut self, step: u64, command: &Command) {
        self.last_step = Some(step);
        self.last_command = Some(command.clone());
    }

    /// The answer to a repeated state: the last command again.
    pub(crate) fn repeat(&self) -> Option<Command> {
        self.last_command.clone()
    }

    /// The last command sent, if any since the start or the last reset.
    pub(crate) fn last_command(&self) -> Option<&Command> {
        self.last_command.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeats_restarts_and_the_time_since_the_last_answer() {
        let mut g = StepGuard::new(0.01);
        assert_eq!(g.begin(5), Exchange::Step { dt: 0.01, first: true, restart: false });
        let c = Command { step: 5, ..Default::default() };
        g.answered(5, &c);
        assert_eq!(g.begin(5), Exchange::Repeat, "the same state again …");
        assert_eq!(g.repeat(), Some(c.clone()), "… gets the same command");
        match g.begin(8) {
            Exchange::Step { dt, first: false, restart: false } => assert!((dt - 0.03).abs() < 1e-15),
            other => panic!("{other:?}"),
        }
        assert_eq!(g.begin(2), Exchange::Step { dt: 0.01, first: true, restart: true }, "a step back: restart");
        g.reset();
        assert_eq!(g.begin(5), Exchange::Step { dt: 0.01, first: true, restart: false });
        assert!(g.last_command().is_none());
    }
}
