//! Discrete PID with a filtered derivative, output and rate limits, back-calculation anti-windup and
//! bumpless start.
//!
//! Continuous law (study eq. 3.90 plus a derivative filter):
//!
//! C(s) = K_p (1 + 1/(T_i s) + T_d s / (1 + T_d s / N))
//!
//! Discretisation at interval h (the exchange interval):
//! - proportional: P_k = K_p e_k;
//! - integral, forward Euler (s ≈ (z − 1)/h), so the output at k does not depend on an integral of e_k:
//!   I_{k+1} = I_k + K_p h/T_i · e_k + h/T_t · (v_k − u_k), the last term being the anti-windup
//!   back-calculation (v = limited output, u = unlimited output, T_t the tracking time);
//! - derivative, backward Euler (s ≈ (1 − z⁻¹)/h), stable for every h:
//!   D_k = τ/(τ + h) · D_{k−1} + K_p T_d/(τ + h) · (e_k − e_{k−1}), τ = T_d/N;
//! - u_k = P_k + I_k + D_k, then v_k = clamp(u_k) to ±output limit and to v_{k−1} ± rate limit · h.
//!
//! [`Pid::discrete_response`] is the exact transfer function of this recursion (used by the tests) and
//! [`Pid::continuous_response`] the continuous law (used by the design toolkit).

use hmc_messages::scenario::controller::PidParams;
use nalgebra::Complex;

use crate::ControlError;

/// The continuous PID response C(jω) (the linear-systems crate's, so the design toolkit and [`Pid`] agree).
pub use hmc_linear::pid_response;

/// The three terms of the last update, before limiting [output unit].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PidTerms {
    /// Proportional term K_p e_k.
    pub p: f64,
    /// Integral term I_k.
    pub i: f64,
    /// Filtered derivative term D_k.
    pub d: f64,
}

/// A discrete PID controller (see the module docs for the recursion).
#[derive(Debug, Clone)]
pub struct Pid {
    kp: f64,
    ti: f64,
    td: f64,
    n: f64,
    limit: f64,
    rate_limit: f64,
    tracking_time: f64,
    h: f64,
    integral: f64,
    derivative: f64,
    e_prev: f64,
    v_prev: f64,
    started: bool,
    saturated: bool,
    terms: PidTerms,
}

impl Pid {
    /// A PID from scenario parameters, stepping at the nominal interval `h` \[s\].
    pub fn new(p: &PidParams, h: f64) -> Result<Self, ControlError> {
        let bad = |field: &str, v: f64| ControlError::Parameter(format!("PID {field} = {v} is invalid"));
        if !(h.is_finite() && h > 0.0) {
            return Err(bad("interval h", h));
        }
        for (name, v, lo) in [
            ("kp", p.kp, f64::NEG_INFINITY),
            ("ti", p.ti, 0.0),
            ("td", p.td, 0.0),
            ("derivative_filter", p.derivative_filter, 1.0),
            ("output_limit", p.output_limit, 0.0),
            ("rate_limit", p.rate_limit, 0.0),
            ("tracking_time", p.tracking_time, 0.0),
        ] {
            if !v.is_finite() || v < lo {
                return Err(bad(name, v));
            }
        }
        let tracking_time = if p.tracking_time > 0.0 {
            p.tracking_time
        } else if p.td > 0.0 && p.ti > 0.0 {
            (p.ti * p.td).sqrt()
        } else if p.ti > 0.0 {
            p.ti
        } else {
            1.0
        };
        Ok(Self {
            kp: p.kp,
            ti: p.ti,
            td: p.td,
            n: p.derivative_filter,
            limit: p.output_limit,
            rate_limit: p.rate_limit,
            tracking_time: tracking_time.max(h),
            h,
            integral: 0.0,
            derivative: 0.0,
            e_prev: 0.0,
            v_prev: 0.0,
            started: false,
            saturated: false,
            terms: PidTerms::default(),
        })
    }

    /// Forget all state (integral, derivative filter, last output).
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.e_prev = 0.0;
        self.v_prev = 0.0;
        self.started = false;
        self.saturated = false;
        self.terms = PidTerms::default();
    }

    /// Bumpless start: set the state so that the first output for error `e` equals `u_now` (the actuator's
    /// present reference or position) and the derivative sees no step.
    pub fn initialise(&mut self, e: f64, u_now: f64) {
        let u = u_now.clamp(-self.limit, self.limit);
        self.integral = if self.ti > 0.0 { u - self.kp * e } else { 0.0 };
        self.derivative = 0.0;
        self.e_prev = e;
        self.v_prev = u;
        self.started = true;
    }

    /// One update at the nominal interval.
    pub fn update(&mut self, e: f64) -> f64 {
        self.update_bounded(e, self.h, f64::NEG_INFINITY, f64::INFINITY)
    }

    /// One update after `dt` \[s\], with an extra output bound `[lo, hi]` on top of the configured limits
    /// (e.g. the gyroscope angle guard). The anti-windup sees the bound like any other limit.
    pub fn update_bounded(&mut self, e: f64, dt: f64, lo: f64, hi: f64) -> f64 {
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { self.h };
        if !self.started {
            // First call without `initialise`: start from rest, with e_{-1} = e_0 (no derivative kick).
            self.e_prev = e;
            self.started = true;
        }
        let p = self.kp * e;
        let d = if self.td > 0.0 {
            let tau = self.td / self.n;
            tau / (tau + dt) * self.derivative + self.kp * self.td / (tau + dt) * (e - self.e_prev)
        } else {
            0.0
        };
        let i = self.integral;
        let u = p + i + d;
        let mut v = u.clamp(-self.limit, self.limit);
        let step = self.rate_limit * dt;
        v = v.clamp(self.v_prev - step, self.v_prev + step);
        let (lo, hi) = (lo.max(-self.limit), hi.min(self.limit));
        if lo <= hi {
            v = v.clamp(lo, hi);
        }
        self.saturated = v != u;
        if self.ti > 0.0 {
            self.integral += self.kp * dt / self.ti * e + dt / self.tracking_time * (v - u);
        }
        self.derivative = d;
        self.e_prev = e;
        self.v_prev = v;
        self.terms = PidTerms { p, i, d };
        v
    }

    /// The terms of the last update.
    pub fn terms(&self) -> PidTerms {
        self.terms
    }

    /// Integral state I [output unit].
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// True when the last output was limited (output, rate or extra bound).
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// Last output [output unit].
    pub fn output(&self) -> f64 {
        self.v_prev
    }

    /// Anti-windup tracking time in use T_t \[s\].
    pub fn tracking_time(&self) -> f64 {
        self.tracking_time
    }

    /// Corner frequency of the derivative filter, N/T_d [rad/s] (∞ without derivative action).
    pub fn derivative_corner(&self) -> f64 {
        if self.td > 0.0 {
            self.n / self.td
        } else {
            f64::INFINITY
        }
    }

    /// Continuous C(jω) = K_p (1 + 1/(T_i jω) + T_d jω/(1 + T_d jω/N)), ω in rad/s.
    pub fn continuous_response(&self, omega: f64) -> Complex<f64> {
        pid_response(self.kp, self.ti, self.td, self.n, omega)
    }

    /// Exact frequency response of the discrete recursion at interval h, z = e^{jωh}:
    /// C(z) = K_p + K_p h/(T_i (z − 1)) + K_p T_d s_b/(1 + τ s_b), s_b = (1 − z⁻¹)/h.
    pub fn discrete_response(&self, omega: f64) -> Complex<f64> {
        let h = self.h;
        let z = Complex::new(0.0, omega * h).exp();
        let one = Complex::new(1.0, 0.0);
        let mut c = Complex::new(self.kp, 0.0);
        if self.ti > 0.0 {
            c += Complex::new(self.kp * h / self.ti, 0.0) / (z - one);
        }
        if self.td > 0.0 {
            let sb = (one - one / z) / h;
            let tau = self.td / self.n;
            c += sb * (self.kp * self.td) / (one + sb * tau);
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn params(kp: f64, ti: f64, td: f64) -> PidParams {
        PidParams { kp, ti, td, derivative_filter: 10.0, output_limit: 1e9, rate_limit: 1e12, tracking_time: 0.0 }
    }

    /// Steady-state response to e = sin(ω t): complex amplitude from a DFT over whole periods after the
    /// transients died out (the integral's constant offset is orthogonal to the DFT bin).
    fn measured_response(pid: &mut Pid, omega: f64, h: f64, settle: usize, periods: usize) -> Complex<f64> {
        let steps_per_period = (2.0 * PI / (omega * h)).round() as usize;
        let omega = 2.0 * PI / (steps_per_period as f64 * h); // exact bin
        for k in 0..settle {
            pid.update((omega * k as f64 * h).sin());
        }
        let n = steps_per_period * periods;
        let mut acc = Complex::new(0.0, 0.0);
        for j in 0..n {
            let k = settle + j;
            let t = k as f64 * h;
            let u = pid.update((omega * t).sin());
            acc += Complex::new(0.0, -omega * t).exp() * u;
        }
        // e = sin(ωt) = Im(e^{jωt}) has complex amplitude −j; output amplitude U = 2/n Σ u e^{−jωt}.
        acc * (2.0 / n as f64) / Complex::new(0.0, -1.0)
    }

    #[test]
    fn step_response_matches_the_discrete_and_the_continuous_law() {
        // Step e = 1 from rest (e_{-1} = 0, i.e. not bumpless): exact discrete sequence
        // u_k = K_p (1 + k h/T_i) + K_p T_d/(τ+h) · (τ/(τ+h))^k.
        let (kp, ti, td, h) = (1.0, 0.2, 0.15, 0.01);
        let mut pid = Pid::new(&params(kp, ti, td), h).unwrap();
        pid.initialise(0.0, 0.0);
        let tau = td / 10.0;
        for k in 0..200 {
            let u = pid.update(1.0);
            let exact = kp * (1.0 + k as f64 * h / ti) + kp * td / (tau + h) * (tau / (tau + h)).powi(k);
            // Same recursion evaluated in closed form: only rounding differs.
            assert!((u - exact).abs() < 1e-9 * exact.abs().max(1.0), "k={k}: {u} vs {exact}");
        }
        // Against the continuous step response u(t) = K_p (1 + t/T_i + N e^{−N t/T_d}) with a fine step
        // h = 1e-5 s: the first-order discretisation error is O(h/τ) = 1e-5/0.015 ≈ 7e-4 relative on the
        // derivative term and O(h/T_i) on the ramp, so 1 % of K_p·N is a safe bound at t ≥ 5 ms.
        let h = 1e-5;
        let mut pid = Pid::new(&params(kp, ti, td), h).unwrap();
        pid.initialise(0.0, 0.0);
        for k in 0..20_000 {
            let u = pid.update(1.0);
            let t = k as f64 * h;
            if t >= 0.005 {
                let cont = kp * (1.0 + t / ti + 10.0 * (-10.0 * t / td).exp());
                assert!((u - cont).abs() < 0.01 * kp * 10.0, "t={t}: {u} vs {cont}");
            }
        }
    }

    #[test]
    fn frequency_response_matches_the_transfer_functions() {
        let h = 0.01;
        for &(kp, ti, td) in &[(1.0, 0.2, 0.15), (9.5, 0.465, 0.8), (2.0, 10.0, 0.0)] {
            for &f in &[0.02, 0.1, 0.5, 2.0, 5.0] {
                let omega = 2.0 * PI * f;
                let mut pid = Pid::new(&params(kp, ti, td), h).unwrap();
                let steps_per_period = (2.0 * PI / (omega * h)).round() as usize;
                let omega_bin = 2.0 * PI / (steps_per_period as f64 * h);
                // Settle for 1 s beyond 20 filter time constants τ = T_d/10 ≤ 0.08 s: transient < e^-20.
                let measured = measured_response(&mut pid, omega_bin, h, 200, 4);
                let exact = pid.discrete_response(omega_bin);
                // Exact discrete transfer function: agreement to rounding, 1e-6 relative.
                assert!((measured - exact).norm() < 1e-6 * exact.norm(), "kp={kp} f={f}: {measured} vs {exact}");
                // Continuous C(jω): forward-Euler integral and backward-Euler derivative each err by a
                // relative ≈ ωh/2 on their own term, so |C_d − C| ≤ ωh/2 · (|P| + |I| + |D|) to first order;
                // the bound below takes ωh · Σ|term| (a factor 2 for the second-order remainder), checked
                // where ωh ≤ 0.035 (f ≤ 0.5 Hz at h = 0.01 s).
                if omega_bin * h <= 0.035 {
                    let cont = pid.continuous_response(omega_bin);
                    let s = Complex::new(0.0, omega_bin);
                    let i_term = if ti > 0.0 { kp / (ti * omega_bin) } else { 0.0 };
                    let d_term = if td > 0.0 { (s * (kp * td) / (s * (td / 10.0) + 1.0)).norm() } else { 0.0 };
                    let tol = omega_bin * h * (kp.abs() + i_term + d_term);
                    assert!(
                        (measured - cont).norm() < tol,
                        "kp={kp} f={f}: {measured} vs continuous {cont} (tol {tol})"
                    );
                }
            }
        }
    }

    #[test]
    fn derivative_filter_corner_is_at_n_over_td() {
        // D-only path K_p T_d s/(1 + T_d s/N): at ω_c = N/T_d its gain is K_p N/√2 (−3 dB of the
        // high-frequency gain K_p N). Measured on the recursion with h = 1e-4 s, so ω_c h = 0.0125 and the
        // backward-Euler error ≈ ω_c h/2 ≈ 0.6 %: tolerance 2 %.
        let (kp, td, n, h) = (1.0, 0.8, 10.0, 1e-4);
        let p = PidParams { derivative_filter: n, ..params(kp, 0.0, td) };
        let wc = n / td;
        let mut pid = Pid::new(&p, h).unwrap();
        assert!((pid.derivative_corner() - wc).abs() < 1e-12);
        let steps_per_period = (2.0 * PI / (wc * h)).round() as usize;
        let omega = 2.0 * PI / (steps_per_period as f64 * h);
        for k in 0..20_000 {
            pid.update((omega * k as f64 * h).sin());
        }
        let mut acc = Complex::new(0.0, 0.0);
        let nsteps = steps_per_period * 4;
        for j in 0..nsteps {
            let t = (20_000 + j) as f64 * h;
            pid.update((omega * t).sin());
            acc += Complex::new(0.0, -omega * t).exp() * pid.terms().d;
        }
        let gain = (acc * (2.0 / nsteps as f64)).norm();
        let expected = kp * n / 2f64.sqrt();
        assert!((gain - expected).abs() < 0.02 * expected, "{gain} vs {expected}");
    }

    #[test]
    fn anti_windup_limits_the_integrator_when_the_output_saturates() {
        // e = 10 for 5 s with limit 1: u_k = K_p e + I wants 10+; output sits at 1. With back-calculation
        // the integrator settles where K_p e/T_i + (v − u)/T_t = 0, i.e. I = v − K_p e + T_t K_p e/T_i
        // = 1 − 10 + √(0.2·0.15)/0.2·10 ≈ −0.34 — bounded; without anti-windup it grows to K_p e t/T_i = 250.
        let h = 0.01;
        let mut p = params(1.0, 0.2, 0.15);
        p.output_limit = 1.0;
        let mut pid = Pid::new(&p, h).unwrap();
        pid.initialise(10.0, 0.0);
        for _ in 0..500 {
            let v = pid.update(10.0);
            assert!(v <= 1.0 + 1e-12);
        }
        assert!(pid.saturated());
        let tt = pid.tracking_time();
        let equilibrium = 1.0 - 10.0 + tt / 0.2 * 10.0;
        assert!((pid.integral() - equilibrium).abs() < 0.05, "I = {} vs {equilibrium}", pid.integral());
        // Error reverses: with the integrator bounded the output leaves the +1 limit at once (the
        // proportional term −1 plus I ≈ −0.34 is already below the limit), instead of after ~50 s of unwinding.
        let mut left_after = None;
        for k in 0..100 {
            if pid.update(-1.0) < 0.99 {
                left_after = Some(k);
                break;
            }
        }
        assert!(left_after.is_some_and(|k| k <= 2), "left saturation after {left_after:?} steps");
    }

    #[test]
    fn rate_limit_and_bumpless_start_hold() {
        let h = 0.01;
        let mut p = params(1.0, 0.2, 0.15);
        p.rate_limit = 0.5;
        let mut pid = Pid::new(&p, h).unwrap();
        // Bumpless: the first output equals the present actuator reference whatever the error.
        pid.initialise(0.3, 0.2);
        let first = pid.update(0.3);
        assert!((first - 0.2).abs() <= 0.5 * h + 1e-12, "first output {first}");
        let mut prev = first;
        for _ in 0..100 {
            let v = pid.update(5.0);
            assert!((v - prev).abs() <= 0.5 * h + 1e-12);
            prev = v;
        }
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert!(Pid::new(&params(f64::NAN, 0.2, 0.1), 0.01).is_err());
        assert!(Pid::new(&params(1.0, -1.0, 0.1), 0.01).is_err());
        assert!(Pid::new(&params(1.0, 0.2, 0.1), 0.0).is_err());
    }
}
