//! The discrete filters of the built-in controllers (issue #15: the first-order section was written twice, in
//! the feed-forward and the scheduled HMC).

/// A first-order section (t_num s + 1)/(t_den s + 1) discretised by the bilinear (Tustin) transform at
/// interval h: y_k = b0 u_k + b1 u_{k−1} − a1 y_{k−1}. t_num = 0 gives a low-pass; its DC gain 1 is exact.
/// It starts at rest on its first input (u_{−1} = y_{−1} = u_0, so the output starts at u_0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tustin {
    b0: f64,
    b1: f64,
    a1: f64,
    /// (u_{k−1}, y_{k−1}); `None` before the first input.
    state: Option<(f64, f64)>,
}

impl Tustin {
    /// (t_num s + 1)/(t_den s + 1) at interval `h` [s].
    pub(crate) fn new(t_num: f64, t_den: f64, h: f64) -> Self {
        let k = 2.0 / h;
        let d = t_den * k + 1.0;
        Self { b0: (t_num * k + 1.0) / d, b1: (1.0 - t_num * k) / d, a1: (1.0 - t_den * k) / d, state: None }
    }

    /// The next output for input `u`.
    pub(crate) fn update(&mut self, u: f64) -> f64 {
        let (u1, y1) = self.state.unwrap_or((u, u));
        let y = self.b0 * u + self.b1 * u1 - self.a1 * y1;
        self.state = Some((u, y));
        y
    }

    /// Forget the past: the next input starts the filter at rest again.
    pub(crate) fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_rest_keeps_its_dc_gain_and_has_the_low_pass_step_response() {
        // A low-pass of T = 1 s at h = 0.01 s: at rest on its first input, then a unit step.
        let mut lp = Tustin::new(0.0, 1.0, 0.01);
        assert_eq!(lp.update(0.0), 0.0);
        let mut y = 0.0;
        for _ in 0..100 {
            y = lp.update(1.0);
        }
        // After 1 s: the continuous 1 − e^{−t/T} half a sample late (the bilinear transform averages the step's
        // first sample), 1 − e^{−(1 − 0.005)} = 0.63027, within 1e-5 at h/T = 0.01.
        assert!((y - (1.0 - (-(1.0f64 - 0.005)).exp())).abs() < 1e-5, "{y}");
        for _ in 0..5000 {
            y = lp.update(1.0);
        }
        assert!((y - 1.0).abs() < 1e-12, "DC gain 1: {y}");
        // A lead (τ s + 1)/(τ s/N + 1), τ = 1 s, N = 10.
        let mut lead = Tustin::new(1.0, 0.1, 0.01);
        assert!((lead.update(2.0) - 2.0).abs() < 1e-12, "starts at rest on its input");
        assert!(lead.update(3.0) > 2.0 + 1.0, "a step through the lead overshoots (high-frequency gain > 1)");
        lead.reset();
        assert!((lead.update(-3.0) + 3.0).abs() < 1e-12, "a reset starts it at rest again");
    }
}
