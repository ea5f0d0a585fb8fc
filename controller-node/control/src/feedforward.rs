//! Wind-moment feed-forward on top of the study's HMC loops (`[controller.feedforward]`, docs/STUDY.md).
//!
//! The study's controller (§5.2) only reacts once the wind has moved the root. But the roll moment the
//! gyroscopes and the COG counterweight exist to carry is measured — it is the `wind/loads` message of the
//! same step — and the actuators' moment is known in closed form:
//! - counterweight at s along y^h: m_cw = −s · M_cw2 · g about x^h (hmc.rs sign conventions);
//! - gyroscope pair: m_gy = n H_s θ̇ cos θ about x^h (study eq. 4.65), θ̇ following its reference through
//!   the speed loop 1/(τ s + 1), τ = 0.098 s (table B.2).
//!
//! So the controller commands the moment directly (both signs: the actuators must produce −m_w):
//! - s_ff = k_cog · LP(m_w)/(M_cw2 g) — the slow part, first-order low-pass LP of time constant T_c;
//! - θ̇_ff = k_gy · lead(−(m_w − LP(m_w)))/(n H_s max(cos θ, c_min)) — the rest (the complementary
//!   high-pass part), through the lead (τ s + 1)/(τ s/N + 1) that cancels the speed loop's lag.
//!
//! The split does not rely on the counterweight's moment model: whatever the counterweight does not carry
//! yet (it lags its reference, or the plant needs more stroke than s = m/(M_cw2 g)) shows as gyroscope
//! angle, which the HMC's COG-shift PI turns into more stroke.
//!
//! and the HMC's PIDs ([`HmcController`]) stay as feedback on what is left (model error, the wind's force on
//! the pendulum, the yaw the HMC cannot act on). The commands are the sums, clamped to the PID output
//! limits and the gyroscope angle guard. The loads arrive with the state, through [`Controller::update`] (same step
//! in-process, same or previous step in the co-simulation); without them the controller is the HMC.
//!
//! Discretisation (exchange interval h): both filters by the bilinear (Tustin) transform, which keeps the
//! lead's DC gain 1 and its high-frequency gain N exactly.

use hmc_messages::scenario::controller::FeedForwardParams;
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, WindLoads};

use crate::filters::Tustin;
use crate::step_guard::{Exchange, StepGuard};
use crate::{ControlError, Controller, HmcController};

/// The HMC with wind-moment feed-forward to the gyroscopes and the COG counterweight.
#[derive(Debug, Clone)]
pub struct FeedForwardController {
    hmc: HmcController,
    p: FeedForwardParams,
    /// n H_s of the gyroscope pair [N m s].
    gyro_momentum: f64,
    /// M_cw2 g of the COG counterweight [N].
    cog_weight: f64,
    gyro_limit: f64,
    cog_limit: f64,
    /// Rate limits of the summed references (the PIDs' `rate_limit`) [rad/s², m/s].
    gyro_rate_limit: f64,
    cog_rate_limit: f64,
    h: f64,
    guard: crate::AngleGuard,
    lead: Tustin,
    low_pass: Tustin,
    loads: Option<WindLoads>,
    steps: StepGuard,
    /// Last feed-forward terms (θ̇_ff [rad/s], s_ff [m]), for inspection.
    terms: (f64, f64),
}

impl FeedForwardController {
    /// Build from the scenario: the `[controller]` loops and feed-forward gains, the gyroscope momentum
    /// n I_s ω_s and the COG counterweight weight M_cw2 g of `[plant]` (the model the feed-forward inverts).
    pub fn new(s: &Scenario) -> Result<Self, ControlError> {
        let c = &s.controller;
        let p = c.feedforward.clone();
        p.validate().map_err(|e| ControlError::Parameter(e.to_string()))?;
        let h = s.run.exchange_interval;
        let gyro_momentum = s.plant.gyroscope.pair_momentum();
        let cog_weight = s.plant.cog_counterweight_weight();
        if !(gyro_momentum > 0.0 && cog_weight > 0.0) {
            return Err(ControlError::Parameter(format!(
                "controller.feedforward needs gyroscopes and a COG counterweight (n H_s = {gyro_momentum} N m s, M_cw2 g = {cog_weight} N)"
            )));
        }
        let lead = if p.gyro_lead > 0.0 {
            Tustin::new(p.gyro_lead, p.gyro_lead / p.gyro_lead_ratio, h)
        } else {
            Tustin::new(0.0, 0.0, h)
        };
        Ok(Self {
            hmc: HmcController::new(c, h)?,
            gyro_momentum,
            cog_weight,
            gyro_limit: c.gyroscope.output_limit,
            cog_limit: c.cog_shift.output_limit,
            gyro_rate_limit: c.gyroscope.rate_limit,
            cog_rate_limit: c.cog_shift.rate_limit,
            h,
            guard: crate::AngleGuard { angle: c.gyro_angle_guard, braking_time: c.gyro_guard_braking_time },
            lead,
            low_pass: Tustin::new(0.0, p.cog_time_constant, h),
            p,
            loads: None,
            steps: StepGuard::new(h),
            terms: (0.0, 0.0),
        })
    }

    /// The wind roll moment about x^h for a state: m_w = M_x cos γ + M_y sin γ [N m] (G → H by the measured
    /// yaw, the rotation [`HmcController::errors`] uses).
    pub fn roll_moment(loads: &WindLoads, state: &PlantState) -> f64 {
        let (s, c) = state.measurement.blade_yaw.sin_cos();
        c * loads.moment[0] + s * loads.moment[1]
    }

    /// The last feed-forward terms: (θ̇_ff [rad/s], s_ff \[m\]).
    pub fn terms(&self) -> (f64, f64) {
        self.terms
    }
}

impl Controller for FeedForwardController {
    fn id(&self) -> &str {
        self.hmc.id()
    }

    fn reset(&mut self) {
        self.hmc.reset();
        self.lead.reset();
        self.low_pass.reset();
        self.loads = None;
        self.steps.reset();
        self.terms = (0.0, 0.0);
    }

    fn uses_wind_loads(&self) -> bool {
        true
    }

    fn update(&mut self, state: &PlantState, loads: Option<&WindLoads>) -> Option<Command> {
        // Taken before the step guard: a restart (a step from the past) forgets them with the rest.
        if let Some(l) = loads {
            self.loads = Some(l.clone());
        }
        // A re-delivered state: the same command; a step from the past (a plant reset): start again bumpless.
        let Exchange::Step { restart, .. } = self.steps.begin(state.step) else { return self.steps.repeat() };
        if restart {
            self.reset();
        }
        let mut cmd = self.hmc.update(state, None)?;
        let m = &state.measurement;
        // Loads of this step (in-process runners) or of the previous one (a co-simulation node may see
        // `wind/loads` k only after `plant/state` k, since the wind node answers state k in parallel): a
        // 10 ms older load is immaterial for the ≤ 1 Hz wind content; anything older is stale and ignored.
        let loads = self.loads.as_ref().filter(|l| l.step <= state.step && l.step + 1 >= state.step);
        if let Some(l) = loads {
            let m_w = Self::roll_moment(l, state);
            // Counterweight: the slow part of the moment; gyroscopes: the rest (complementary split).
            let slow = self.low_pass.update(m_w);
            let s_ff = self.p.cog_gain * slow / self.cog_weight;
            let need = self.lead.update(-(m_w - slow));
            let cos = m.gyro_angle.cos().max(self.p.min_cos);
            let rate_ff = self.p.gyro_gain * need / (self.gyro_momentum * cos);
            // The sums keep the PIDs' output and rate limits (a 100 t counterweight moved faster than the
            // COG loop's rate limit needs more than the cylinder's 100 kN).
            let (prev_rate, prev_shift) = match self.steps.last_command() {
                Some(c) => (c.gyro_rate, c.cog_shift),
                None => (m.gyro_rate, m.cog_shift_stroke),
            };
            let (dr, ds) = (self.gyro_rate_limit * self.h, self.cog_rate_limit * self.h);
            cmd.cog_shift =
                (cmd.cog_shift + s_ff).clamp(-self.cog_limit, self.cog_limit).clamp(prev_shift - ds, prev_shift + ds);
            let rate = (cmd.gyro_rate + rate_ff)
                .clamp(-self.gyro_limit, self.gyro_limit)
                .clamp(prev_rate - dr, prev_rate + dr);
            cmd.gyro_rate = self.guard.clamp(m.gyro_angle, rate);
            self.terms = (rate_ff, s_ff);
        }
        self.steps.answered(state.step, &cmd);
        Some(cmd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HUB: [f64; 3] = [41.87, -28.62, 150.0];

    /// The feed-forward on the rigid model (gains 1): the tests check its algebra; the defaults scale it by
    /// the linearisation's ratios (docs/STUDY.md).
    fn scenario() -> Scenario {
        let mut s = Scenario::default();
        s.controller.feedforward.enabled = true;
        s.controller.feedforward.gyro_gain = 1.0;
        s.controller.feedforward.cog_gain = 1.0;
        s
    }

    fn state(step: u64) -> PlantState {
        let mut s = PlantState { step, sim_time: step as f64 * 0.01, ..Default::default() };
        s.blade_root.target = HUB;
        s.measurement.root_position = HUB;
        s
    }

    fn loads(step: u64, mx: f64) -> WindLoads {
        WindLoads { step, moment: [mx, 0.0, 0.0], ..Default::default() }
    }

    #[test]
    fn without_loads_it_is_the_hmc() {
        let s = scenario();
        let mut ff = FeedForwardController::new(&s).unwrap();
        let mut hmc = HmcController::new(&s.controller, s.run.exchange_interval).unwrap();
        for k in 0..50 {
            let mut st = state(k);
            st.measurement.root_position[2] = HUB[2] - 0.01 * k as f64 / 50.0;
            assert_eq!(ff.update(&st, None), hmc.update(&st, None));
        }
    }

    #[test]
    fn a_roll_moment_step_moves_to_the_counterweight_with_the_low_pass_time_constant() {
        // m_w steps from 0 to 200 kN m (the order of the study's gusts) at t = 1 s. Reference: the actuators
        // must produce −m_w. With T_c = 20 s the low-pass gives LP = m (1 − e^{−t'/T_c}) (Tustin: exact up to
        // (h/T_c)² ≈ 2.5e-7 relative), so one T_c after the step the counterweight feed-forward is
        // m (1 − e^{−1})/(M_cw2 g) and the gyroscopes carry the rest −m e^{−1}/(n H_s) (the lead has settled:
        // its own time constant is 0.02 s; its DC gain 1 is exact under Tustin).
        let s = scenario();
        let mut ff = FeedForwardController::new(&s).unwrap();
        let mx = 2e5;
        let (nh, mg, tc) = (2.0 * 14.8e3 * 400.0, 1e5 * 9.81, 20.0);
        let step_at = 100u64;
        let steps = step_at + (tc / 0.01) as u64;
        for k in 0..=steps {
            ff.update(&state(k), Some(&loads(k, if k >= step_at { mx } else { 0.0 }))).unwrap();
        }
        let (rate, shift) = ff.terms();
        let decay = (-1.0f64).exp();
        // 1 % of the value: the Tustin step response of the low-pass differs from the continuous one by half
        // a step at the jump (h/(2 T_c) = 2.5e-4 relative) and by the trapezoid error; 1 % is generous.
        assert!((shift - mx * (1.0 - decay) / mg).abs() < 0.01 * mx / mg, "s_ff = {shift}");
        assert!((rate + mx * decay / nh).abs() < 0.01 * mx / nh, "θ̇_ff = {rate}");
        // Signs: a positive roll moment puts the counterweight at +y^h (its gravity moment −s M_cw2 g opposes
        // it) and asks a negative precession rate (n H_s θ̇ cos θ opposes it).
        assert!(shift > 0.0 && rate < 0.0);
    }

    #[test]
    fn the_lead_cancels_the_speed_loop_lag() {
        // Analytic check of the design: a sinusoidal roll moment m_w = M sin ωt (0.2 Hz, a gust period
        // of 5 s) through the feed-forward and a first-order speed loop 1/(τ s + 1), τ = 0.098 s, gives the
        // gyroscope moment n H_s θ̇. Without the lead the residual m_w + m_gy has amplitude |τ jω/(τ jω + 1)| M
        // = 0.122 M; with the lead (N = 5) |1 − (τ jω + 1)/((τ jω/N + 1)(τ jω + 1))| = |τ jω/N /(τ jω/N + 1)|
        // = 0.0246 M. The discrete loops match these within 0.005 M (the Tustin warping and the one-step
        // delay of the exchange at 0.2 Hz, h = 0.01 s, are below that).
        for (lead, expected) in [(0.0, 0.1222), (0.098, 0.0246)] {
            let mut s = scenario();
            s.controller.feedforward.gyro_lead = lead;
            s.controller.feedforward.cog_gain = 0.0;
            // A low-pass so slow that the gyroscopes take the whole 0.2 Hz moment (LP gain 1/(ω T_c) = 8e-5).
            s.controller.feedforward.cog_time_constant = 1e4;
            // Feedback off: only the feed-forward acts.
            s.controller.gyroscope.kp = 0.0;
            s.controller.gyroscope.ti = 0.0;
            s.controller.gyroscope.td = 0.0;
            let mut ff = FeedForwardController::new(&s).unwrap();
            let nh = 2.0 * 14.8e3 * 400.0;
            let (h, tau, w, amp) = (0.01, 0.098, 2.0 * std::f64::consts::PI * 0.2, 2e5);
            let mut rate = 0.0;
            let mut worst: f64 = 0.0;
            for k in 0..6000u64 {
                let t = k as f64 * h;
                let m_w = amp * (w * t).sin();
                // The gyroscope moment now (from the rate reached so far), then the next command.
                let residual = m_w + nh * rate;
                if t > 20.0 {
                    worst = worst.max(residual.abs());
                }
                let cmd = ff.update(&state(k), Some(&loads(k, m_w))).unwrap();
                // Speed loop, exact discretisation of 1/(τ s + 1) over h with the command held.
                let a = (-h / tau).exp();
                rate = a * rate + (1.0 - a) * cmd.gyro_rate;
            }
            assert!(
                (worst / amp - expected).abs() < 0.005 + 0.5 * w * h,
                "lead {lead}: residual {} M, expected {expected} M",
                worst / amp
            );
        }
    }

    #[test]
    fn the_moment_is_rotated_into_the_hook_frame_and_stale_loads_are_ignored() {
        let mut st = state(3);
        st.measurement.blade_yaw = std::f64::consts::FRAC_PI_2;
        let l = WindLoads { step: 3, moment: [0.0, 5.0, 0.0], ..Default::default() };
        // R₃(90°): M_y in G is M_x in H.
        assert!((FeedForwardController::roll_moment(&l, &st) - 5.0).abs() < 1e-12);
        let s = scenario();
        let mut ff = FeedForwardController::new(&s).unwrap();
        ff.update(&state(3), Some(&loads(1, 1e6))).unwrap();
        assert_eq!(ff.terms(), (0.0, 0.0), "loads of step 1 do not drive step 3");
        // The previous step's loads are used (the co-simulation's ordering), a future step's are not.
        ff.update(&state(4), Some(&loads(3, 1e6))).unwrap();
        assert!(ff.terms().1 != 0.0, "loads of step 3 drive step 4");
        let mut ff = FeedForwardController::new(&s).unwrap();
        ff.update(&state(4), Some(&loads(9, 1e6))).unwrap();
        assert_eq!(ff.terms(), (0.0, 0.0), "loads from a later step (a reset plant) are ignored");
    }

    #[test]
    fn a_plant_without_gyroscopes_or_counterweight_is_refused() {
        let mut s = scenario();
        s.plant.gyroscope.count = 0;
        assert!(matches!(FeedForwardController::new(&s), Err(ControlError::Parameter(_))));
    }
}
