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

/// A first-order low-pass 1/(τs + 1), τ = 1/(2π f_c), by backward Euler at the interval of each step:
/// y_k = y_{k−1} + Δt/(τ + Δt)·(u_k − y_{k−1}). It starts at rest on its first input. Corner 0: off (the input
/// passes unchanged). The x loop's yaw decoupling and [`CriticallyDamped`] are built on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LowPass {
    tau: f64,
    /// The last output; `None` before the first input.
    y: Option<f64>,
}

impl LowPass {
    /// The section of corner `corner_hz` \[Hz\] (0: off).
    pub(crate) fn new(corner_hz: f64) -> Self {
        let tau = if corner_hz > 0.0 { 1.0 / (2.0 * std::f64::consts::PI * corner_hz) } else { 0.0 };
        Self { tau, y: None }
    }

    /// True for corner 0 (the input passes unchanged).
    pub(crate) fn is_off(&self) -> bool {
        self.tau <= 0.0
    }

    /// The next output for input `u`, `dt` \[s\] after the last.
    pub(crate) fn update(&mut self, u: f64, dt: f64) -> f64 {
        if self.is_off() {
            return u;
        }
        let y = match self.y {
            Some(y) => y + dt / (self.tau + dt) * (u - y),
            None => u,
        };
        self.y = Some(y);
        y
    }

    /// Forget the past: the next input starts the section at rest again.
    pub(crate) fn reset(&mut self) {
        self.y = None;
    }
}

/// A critically damped second-order low-pass 1/(τs + 1)²: two [`LowPass`] sections of the same corner in
/// series. Its impulse response is non-negative, so the output is a weighted mean of past inputs and never
/// leaves their range (a reference within the stroke limits stays within them), and a step in the input's
/// rate leaves the output's rate continuous (the COG-shift reference, `controller.cog_shift_reference_corner`).
/// It starts at rest on its first input. Corner 0: off (the input passes unchanged).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CriticallyDamped {
    sections: [LowPass; 2],
}

impl CriticallyDamped {
    /// The filter of corner `corner_hz` \[Hz\] (0: off).
    pub(crate) fn new(corner_hz: f64) -> Self {
        Self { sections: [LowPass::new(corner_hz); 2] }
    }

    /// The next output for input `u`, `dt` \[s\] after the last.
    pub(crate) fn update(&mut self, u: f64, dt: f64) -> f64 {
        let first = self.sections[0].update(u, dt);
        self.sections[1].update(first, dt)
    }

    /// Forget the past: the next input starts the filter at rest again.
    pub(crate) fn reset(&mut self) {
        self.sections.iter_mut().for_each(LowPass::reset);
    }
}

/// A notch N(s) = (s² + ω_n²)/(s² + 2ζ_n ω_n s + ω_n²), ω_n = 2π f_n, by the bilinear transform prewarped
/// at ω_n (K = ω_n / tan(ω_n Δt/2) for s = K(1 − z⁻¹)/(1 + z⁻¹), so the discrete zero sits exactly at f_n) at
/// the interval of each step. DC and high-frequency gain 1, gain 0 at f_n, −3 dB at f_n(√(1 + ζ_n²) ± ζ_n).
/// It starts at rest on its first input (the output starts at it). The x loop's yaw decoupling as a notch
/// (`controller.x_yaw_notch_frequency`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Notch {
    omega: f64,
    zeta: f64,
    /// (u_{k−1}, u_{k−2}, y_{k−1}, y_{k−2}); `None` before the first input.
    state: Option<[f64; 4]>,
}

impl Notch {
    /// The notch at `freq_hz` \[Hz\] (> 0) with pole damping `zeta` [-].
    pub(crate) fn new(freq_hz: f64, zeta: f64) -> Self {
        Self { omega: 2.0 * std::f64::consts::PI * freq_hz, zeta, state: None }
    }

    /// The next output for input `u`, `dt` \[s\] after the last.
    pub(crate) fn update(&mut self, u: f64, dt: f64) -> f64 {
        let [u1, u2, y1, y2] = self.state.unwrap_or([u, u, u, u]);
        let w = self.omega;
        let k = w / (w * dt / 2.0).tan();
        let (kk, ww, zk) = (k * k, w * w, 2.0 * self.zeta * w * k);
        let a0 = kk + zk + ww;
        // b0 = b2 = K² + ω², b1 = a1 = 2(ω² − K²), a2 = K² − 2ζωK + ω².
        let (b0, b1, a2) = (kk + ww, 2.0 * (ww - kk), kk - zk + ww);
        let y = (b0 * (u + u2) + b1 * (u1 - y1) - a2 * y2) / a0;
        self.state = Some([u, u1, y, y1]);
        y
    }

    /// Forget the past: the next input starts the notch at rest again.
    pub(crate) fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gain and phase [rad] of a filter's steady response to sin(2π f t) at interval h: the last ten periods
    /// of a 60-period run, fitted by correlation with sin and cos.
    fn response(mut step: impl FnMut(f64) -> f64, f: f64, h: f64) -> (f64, f64) {
        let w = 2.0 * std::f64::consts::PI * f;
        let n = (60.0 / f / h).round() as usize;
        let m = (10.0 / f / h).round() as usize;
        let (mut s, mut c) = (0.0, 0.0);
        for k in 0..n {
            let t = k as f64 * h;
            let y = step((w * t).sin());
            if k >= n - m {
                s += y * (w * t).sin();
                c += y * (w * t).cos();
            }
        }
        let (s, c) = (2.0 * s / m as f64, 2.0 * c / m as f64);
        (s.hypot(c), c.atan2(s))
    }

    #[test]
    fn the_notch_has_the_analytic_frequency_response() {
        // f_n = 0.387 Hz, ζ_n = 0.1, h = 0.01 s: the steady response to a sine against
        // |N| = |1 − r²| / √((1 − r²)² + (2ζ r)²), ∠N = −atan2(2ζ r, 1 − r²) (r = f/f_n; +180° above f_n for
        // the numerator's sign), within 2e-3 in gain and 0.3° in phase (the fit over ten periods; the bilinear
        // map's warping at 0.1–1 Hz is below 1e-4); at f_n the gain is 0 to 2e-3.
        let (fn_, z, h) = (0.387, 0.1, 0.01);
        for f in [0.05, 0.107, 0.2, 0.387, 0.6, 1.0, 2.0] {
            let mut n = Notch::new(fn_, z);
            let (g, p) = response(|u| n.update(u, h), f, h);
            let r = f / fn_;
            let (re, im) = (1.0 - r * r, 2.0 * z * r);
            let want_g = re.abs() / re.hypot(im);
            assert!((g - want_g).abs() < 2e-3, "{f} Hz: gain {g}, analytic {want_g}");
            if want_g > 0.05 {
                let want_p = -(im.atan2(re)) + if re < 0.0 { std::f64::consts::PI } else { 0.0 };
                let d =
                    (p - want_p + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
                assert!(d.abs() < 0.3f64.to_radians(), "{f} Hz: phase {p}, analytic {want_p}");
            }
        }
        // At rest on its first input, DC gain 1 exactly, and a reset starts it at rest again.
        let mut n = Notch::new(fn_, z);
        assert_eq!(n.update(2.5, h), 2.5);
        let mut y = 0.0;
        for _ in 0..5000 {
            y = n.update(2.5, h);
        }
        assert!((y - 2.5).abs() < 1e-12, "{y}");
        n.reset();
        assert_eq!(n.update(-1.0, h), -1.0);
    }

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

    #[test]
    fn the_critically_damped_low_pass_has_the_analytic_step_response_and_stays_within_its_inputs() {
        // f_c = 0.3 Hz (τ = 0.531 s) at h = 0.01 s, at rest on 0, then a unit step: the continuous response is
        // 1 − (1 + t/τ)·e^{−t/τ}. Backward Euler lags it by about one sample per section; measured: 2.9e-3
        // at most over 5 s, tolerance 4e-3. The output's rate starts near 0 (0.034 1/s in the first sample),
        // not at the step's.
        let (h, fc) = (0.01, 0.3);
        let tau = 1.0 / (2.0 * std::f64::consts::PI * fc);
        let mut f = CriticallyDamped::new(fc);
        assert_eq!(f.update(0.0, h), 0.0);
        let (mut worst, mut prev, mut first_rate) = (0.0f64, 0.0, None);
        for k in 1..=500 {
            let t = k as f64 * h;
            let y = f.update(1.0, h);
            let exact = 1.0 - (1.0 + t / tau) * (-t / tau).exp();
            worst = worst.max((y - exact).abs());
            first_rate.get_or_insert((y - prev) / h);
            prev = y;
        }
        assert!(worst < 4e-3, "largest deviation from the analytic step response: {worst}");
        assert!(first_rate.unwrap() < 0.05, "the rate does not step: {first_rate:?} 1/s after the step");
        // A ramp to a limit (0.2 m/s to 4 m), held, and back down at 0.4 m/s, with one step three intervals
        // long: the output never leaves [0, 4], so it never overshoots the hold.
        let mut f = CriticallyDamped::new(fc);
        for k in 0..3000 {
            let t = k as f64 * h;
            let u = if t < 20.0 { (0.2 * t).min(4.0) } else { (4.0 - 0.4 * (t - 20.0)).max(0.0) };
            let y = f.update(u, if k == 1000 { 3.0 * h } else { h });
            assert!((0.0..=4.0).contains(&y), "{y} at t = {t}");
        }
        // Corner 0: off.
        let mut off = CriticallyDamped::new(0.0);
        assert_eq!(off.update(1.5, h), 1.5);
        assert_eq!(off.update(-2.0, h), -2.0);
    }
}
