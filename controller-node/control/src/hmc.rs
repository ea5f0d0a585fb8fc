//! The study's HMC controller (MODEL.md §6, study §5.2, figure 5.3).
//!
//! Inputs (from `PlantState.measurement` and `blade_root.target` only):
//! e₁ = p_hub − p_root (G) [m]; θ_gy gyroscope precession angle [rad]; γ measured blade yaw [rad].
//!
//! Loops and signs (frames MODEL.md §1; actuator conventions of `hmc_messages::Actuators`):
//! - XY table: e_h = R₃(γ) [e₁ₓ, e₁ᵧ] (the study's passive R₃ of eq. 5.5, G → H); d_ref = PID(e_h). A positive
//!   stroke moves the table (and the blade) along +x^h / +y^h relative to the frame, so the sign is +1.
//! - Gyroscopes: a positive precession rate gives a positive moment about x^h (n H_s θ̇ cos θ, eq. 4.65);
//!   a positive roll about x moves the root (at −y) down. So the root error maps to the roll error
//!   e_φ = −e₁z/ℓ (ℓ = `root_lever_arm`) and θ̇_ref = PID(e_φ).
//! - COG shift: e₂ = 0 − θ_gy; s_ref = PI(e₂). A gyroscope that has precessed to θ > 0 has been delivering a
//!   positive moment about x, i.e. it fights a steady negative wind moment; a counterweight at s < 0 along y^h
//!   adds the positive gravity moment −s·M_cw2·g about x^h and lets the gyroscope PID bring θ back to 0.
//! - COG shift alone (`controller.cog_shift_input = "root_height"`, AM5/AM5.B): e = e₁z/ℓ; +shift raises the root.
//! - COG-shift reference smoothing: s_ref passes 1/(τs + 1)² (`cog_shift_reference_corner`, 0.5 Hz; 0 = the
//!   study's PI output as is), so its rate never steps ([`crate::filters::CriticallyDamped`]).
//! - Angle guard: the rate reference stays within [`AngleGuard::bounds`] (`gyro_angle_guard`, braking over
//!   `gyro_guard_braking_time`; the PID's anti-windup sees it as a limit).

use hmc_messages::scenario::controller::{CogShiftInput, ControllerParams};
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, WindLoads, SCHEMA_VERSION};

use crate::filters::{CriticallyDamped, LowPass, Notch};
use crate::step_guard::{Exchange, StepGuard};
use crate::{AngleGuard, ControlError, Controller, Pid};

/// The HMC controller: XY-table PIDs, gyroscope PID, COG-shift PI.
#[derive(Debug, Clone)]
pub struct HmcController {
    loops: HmcLoops,
    steps: StepGuard,
    seq: u64,
}

impl HmcController {
    /// Build from the `[controller]` section, stepping every `exchange_interval` \[s\].
    pub fn new(p: &ControllerParams, exchange_interval: f64) -> Result<Self, ControlError> {
        Ok(Self { loops: HmcLoops::new(p, exchange_interval)?, steps: StepGuard::new(exchange_interval), seq: 0 })
    }

    /// Build from a whole scenario: the `[controller]` gains with every output limit clipped to the
    /// actuator limit the plant declares (`plant.xy_table.stroke_limit`, `plant.cog_shift.stroke_limit`,
    /// `plant.gyroscope.rate_limit`), so the controller never asks for what the plant would clamp.
    pub fn from_scenario(s: &Scenario) -> Result<Self, ControlError> {
        Self::new(&clipped_to_the_plant(s), s.run.exchange_interval)
    }

    /// The loop errors for a state: ([e_x^h, e_y^h] \[m\], e_φ \[rad\], e₂ \[rad\]).
    pub fn errors(&self, state: &PlantState) -> ([f64; 2], f64, f64) {
        self.loops.errors(state)
    }

    /// The PIDs (x, y, gyroscope, COG shift), for inspection.
    pub fn loops(&self) -> (&[Pid; 2], &Pid, &Pid) {
        (&self.loops.xy, &self.loops.gyro, &self.loops.cog)
    }
}

/// The `[controller]` section of `s` with every output limit clipped to the plant's actuator limit.
pub(crate) fn clipped_to_the_plant(s: &Scenario) -> ControllerParams {
    let mut c = s.controller.clone();
    c.xy_table.output_limit = c.xy_table.output_limit.min(s.plant.xy_table.stroke_limit);
    c.xy_table_y.output_limit = c.xy_table_y.output_limit.min(s.plant.xy_table.stroke_limit);
    c.cog_shift.output_limit = c.cog_shift.output_limit.min(s.plant.cog_shift.stroke_limit);
    c.gyroscope.output_limit = c.gyroscope.output_limit.min(s.plant.gyroscope.rate_limit);
    c
}

impl Controller for HmcController {
    fn id(&self) -> &str {
        &self.loops.id
    }

    fn reset(&mut self) {
        self.loops.reset();
        self.steps.reset();
    }

    fn update(&mut self, state: &PlantState, _loads: Option<&WindLoads>) -> Option<Command> {
        // A re-delivered state: the same command; a step from the past (a plant reset): start again bumpless.
        let Exchange::Step { dt, first, restart } = self.steps.begin(state.step) else { return self.steps.repeat() };
        if restart {
            self.reset();
        }
        let out = self.loops.step(state, dt, first, &Adjust::NONE);
        let cmd = hmc_command(&self.loops.id, self.seq, state.step, out.xy_table, out.gyro_rate, out.cog_shift);
        self.seq += 1;
        self.steps.answered(state.step, &cmd);
        Some(cmd)
    }
}

/// The HMC's four loops and their errors, without the step bookkeeping: what [`HmcController`] and the
/// controllers built on it ([`crate::ScheduledHmcController`]) step once per answered state.
#[derive(Debug, Clone)]
pub(crate) struct HmcLoops {
    pub(crate) id: String,
    pub(crate) lever_arm: f64,
    pub(crate) guard: AngleGuard,
    hook_frame: bool,
    cog_input: CogShiftInput,
    /// Output limits of the x^h, y^h stroke references \[m\] (the PIDs').
    pub(crate) xy_limits: [f64; 2],
    /// Output limit of the precession-rate reference \[rad/s\] (the gyroscope PID's).
    pub(crate) gyro_limit: f64,
    /// Output limit of the counterweight reference \[m\] (the COG-shift PI's).
    pub(crate) cog_limit: f64,
    xy: [Pid; 2],
    gyro: Pid,
    cog: Pid,
    yaw: YawDecoupling,
    /// The COG-shift reference's smoothing (`controller.cog_shift_reference_corner`).
    cog_smoothing: CriticallyDamped,
    hub: crate::HubTracking,
}

/// What a controller built on the HMC loops changes in one step; [`Adjust::NONE`] is the HMC itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Adjust {
    /// Added to the roll error e_φ \[rad\] (the scheduled HMC's soft guard).
    pub(crate) roll_error: f64,
    /// Added to the COG-shift error e₂ \[rad\]: the precession angle the PI drives θ to (gyroscope parking).
    pub(crate) park: f64,
    /// c in θ̇ = u/c: the gyroscope PID works in the moment-equivalent rate u = θ̇ c (gain scheduling) [-].
    pub(crate) gyro_cos: f64,
    /// Added to the x^h, y^h stroke references after their PIDs, which are bounded so that the sums stay
    /// within the limits \[m\] (yaw compensation).
    pub(crate) xy_offset: [f64; 2],
    /// Added to the gyroscope PID's output u, which is bounded so that the sum stays within the limits and
    /// the angle guard \[rad/s\] (the scheduled HMC's feed-forward).
    pub(crate) gyro_offset: f64,
}

impl Adjust {
    /// No change: the study's HMC.
    pub(crate) const NONE: Self =
        Self { roll_error: 0.0, park: 0.0, gyro_cos: 1.0, xy_offset: [0.0; 2], gyro_offset: 0.0 };
}

/// The references of one step of the loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LoopOutput {
    /// x^h, y^h stroke references \[m\] (with the hub feed-forward; not clamped to the limits).
    pub(crate) xy_table: [f64; 2],
    /// Precession-rate reference \[rad/s\].
    pub(crate) gyro_rate: f64,
    /// Counterweight reference \[m\].
    pub(crate) cog_shift: f64,
}

impl HmcLoops {
    pub(crate) fn new(p: &ControllerParams, exchange_interval: f64) -> Result<Self, ControlError> {
        if p.id.is_empty() || p.id.len() > 128 {
            return Err(ControlError::Parameter("controller.id must be 1..=128 characters".into()));
        }
        if !(p.root_lever_arm.is_finite() && p.root_lever_arm > 0.0) {
            return Err(ControlError::Parameter(format!("controller.root_lever_arm = {}", p.root_lever_arm)));
        }
        let ctx =
            |name: &'static str| move |e: ControlError| ControlError::Parameter(format!("controller.{name}: {e}"));
        Ok(Self {
            id: p.id.clone(),
            lever_arm: p.root_lever_arm,
            guard: AngleGuard { angle: p.gyro_angle_guard, braking_time: p.gyro_guard_braking_time },
            hook_frame: p.error_in_hook_frame,
            cog_input: p.cog_shift_input,
            xy_limits: [p.xy_table.output_limit, p.xy_table_y.output_limit],
            gyro_limit: p.gyroscope.output_limit,
            cog_limit: p.cog_shift.output_limit,
            xy: [
                Pid::new(&p.xy_table, exchange_interval).map_err(ctx("xy_table"))?,
                Pid::new(&p.xy_table_y, exchange_interval).map_err(ctx("xy_table_y"))?,
            ],
            gyro: Pid::new(&p.gyroscope, exchange_interval).map_err(ctx("gyroscope"))?,
            cog: Pid::new(&p.cog_shift, exchange_interval).map_err(ctx("cog_shift"))?,
            yaw: YawDecoupling::new(
                p.x_yaw_decoupling_corner,
                p.x_yaw_notch_frequency,
                p.x_yaw_notch_damping,
                p.root_lever_arm,
            ),
            cog_smoothing: CriticallyDamped::new(p.cog_shift_reference_corner),
            hub: crate::HubTracking::new(&p.hub_tracking),
        })
    }

    pub(crate) fn reset(&mut self) {
        for p in self.xy.iter_mut() {
            p.reset();
        }
        self.gyro.reset();
        self.cog.reset();
        self.yaw.reset();
        self.cog_smoothing.reset();
    }

    /// G → H by the measured yaw γ (the study's passive R₃ of eq. 5.5), when `error_in_hook_frame`.
    pub(crate) fn to_hook(&self, v: [f64; 2], yaw: f64) -> [f64; 2] {
        if self.hook_frame {
            let (s, c) = yaw.sin_cos();
            [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
        } else {
            v
        }
    }

    /// The loop errors for a state: ([e_x^h, e_y^h] \[m\], e_φ \[rad\], e₂ \[rad\]).
    pub(crate) fn errors(&self, state: &PlantState) -> ([f64; 2], f64, f64) {
        let m = &state.measurement;
        // e₁ = p_hub − p̂_root; with a moving hub the measured root-to-hub error (`[controller.hub_tracking]`).
        let e = self.hub.error(state);
        let exy = self.to_hook([e[0], e[1]], m.blade_yaw);
        let e2 = match self.cog_input {
            CogShiftInput::GyroAngle => -m.gyro_angle,
            // COG shifting alone (AM5/AM5.B): +shift raises the root, so the loop acts on +e₁z/ℓ.
            CogShiftInput::RootHeight => e[2] / self.lever_arm,
        };
        (exy, -e[2] / self.lever_arm, e2)
    }

    /// One step of the four loops `dt` \[s\] after the last; `first`: initialise them bumpless from the
    /// actuators' present positions and rate.
    pub(crate) fn step(&mut self, state: &PlantState, dt: f64, first: bool, a: &Adjust) -> LoopOutput {
        let (mut exy, ephi, e2) = self.errors(state);
        let m = &state.measurement;
        exy[0] += self.yaw.update(m.blade_yaw, dt);
        let ephi = ephi + a.roll_error;
        let e2 = e2 + a.park;
        let cos = a.gyro_cos;
        if first {
            self.xy[0].initialise(exy[0], m.xy_strokes[0]);
            self.xy[1].initialise(exy[1], m.xy_strokes[1]);
            self.gyro.initialise(ephi, m.gyro_rate * cos);
            self.cog.initialise(e2, m.cog_shift_stroke);
        }
        let inf = f64::INFINITY;
        // The PIDs' bounds leave room for the offsets, so the sums stay within the limits and the anti-windup
        // sees the limit.
        let (l, off) = (self.xy_limits, a.xy_offset);
        let mut dx = self.xy[0].update_bounded(exy[0], dt, -l[0] - off[0], l[0] - off[0]) + off[0];
        let mut dy = self.xy[1].update_bounded(exy[1], dt, -l[1] - off[1], l[1] - off[1]) + off[1];
        // Feed-forward of the measured hub motion (`[controller.hub_tracking]`), in H.
        let ff = self.hub.feedforward(state);
        if ff != [0.0; 2] {
            let f = self.to_hook(ff, m.blade_yaw);
            dx += f[0];
            dy += f[1];
        }
        let (lo, hi) = self.guard.bounds(m.gyro_angle);
        let (gl, u_ff) = (self.gyro_limit, a.gyro_offset);
        let (lo_u, hi_u) = (lo.max(-gl) * cos, hi.min(gl) * cos);
        let u = self.gyro.update_bounded(ephi, dt, lo_u - u_ff, hi_u - u_ff) + u_ff;
        let gyro_rate = (u / cos).clamp(-gl, gl);
        // The PI's reference through the critically damped low-pass: its rate never steps, so the 100 t
        // counterweight does not ring on its cylinder when the PI leaves a limit (controller-design §7.8).
        let cog_shift = self.cog_smoothing.update(self.cog.update_bounded(e2, dt, -inf, inf), dt);
        LoopOutput { xy_table: [dx, dy], gyro_rate, cog_shift }
    }
}

/// The x^h loop's yaw decoupling (`controller.x_yaw_decoupling_corner`, issue #13): ℓ·HP(sin γ) with
/// HP(s) = s/(s + ω_c), added to e_h,x so that the x PID sees the yaw-driven root motion ℓ sin γ only below
/// ω_c. The low-pass LP = 1 − HP is a [`LowPass`] (backward Euler, LP_k = LP_{k−1} + h/(τ + h)(u_k − LP_{k−1}),
/// τ = 1/ω_c), which starts at the first input (no step). Corner 0: off (output 0). With
/// `controller.x_yaw_notch_frequency` > 0 the term is ℓ·(1 − N)(sin γ) instead, N a [`Notch`] (session 22,
/// docs/controller-design.md §7.9): the x PID sees the yaw-driven motion through the notch.
#[derive(Debug, Clone)]
pub(crate) struct YawDecoupling {
    /// LP of sin γ.
    low: LowPass,
    /// The notch form, when chosen.
    notch: Option<Notch>,
    lever_arm: f64,
}

impl YawDecoupling {
    pub(crate) fn new(corner_hz: f64, notch_hz: f64, notch_zeta: f64, lever_arm: f64) -> Self {
        let notch = (notch_hz > 0.0).then(|| Notch::new(notch_hz, notch_zeta));
        Self { low: LowPass::new(corner_hz), notch, lever_arm }
    }

    pub(crate) fn reset(&mut self) {
        self.low.reset();
        if let Some(n) = self.notch.as_mut() {
            n.reset();
        }
    }

    /// The term to add to e_h,x [m] for the measured yaw γ [rad] after `dt` [s].
    pub(crate) fn update(&mut self, yaw: f64, dt: f64) -> f64 {
        let u = yaw.sin();
        if let Some(n) = self.notch.as_mut() {
            return self.lever_arm * (u - n.update(u, dt));
        }
        if self.low.is_off() {
            return 0.0;
        }
        self.lever_arm * (u - self.low.update(u, dt))
    }
}

/// The command of the HMC's actuators (XY table, gyroscopes, COG shift; power swivel and wind vanes held).
pub(crate) fn hmc_command(
    id: &str,
    seq: u64,
    step: u64,
    xy_table: [f64; 2],
    gyro_rate: f64,
    cog_shift: f64,
) -> Command {
    Command {
        schema_version: SCHEMA_VERSION,
        seq,
        step,
        controller_id: id.to_string(),
        xy_table,
        gyro_rate,
        cog_shift,
        ..Command::default() // the swivel and vane references: not HMC actuators
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmc_messages::scenario::Scenario;

    const HUB: [f64; 3] = [41.87, -28.62, 150.0];

    fn state(step: u64, root: [f64; 3]) -> PlantState {
        let mut s = PlantState { step, ..Default::default() };
        s.blade_root.target = HUB;
        s.measurement.root_position = root;
        s
    }

    fn controller() -> HmcController {
        let s = Scenario::default();
        HmcController::new(&s.controller, s.run.exchange_interval).unwrap()
    }

    #[test]
    fn errors_drive_the_actuators_the_right_way() {
        let mut c = controller();
        // Root 5 cm short in +x, 2 cm too far in +y, 3 cm too low: steady errors for 1 s.
        let root = [HUB[0] - 0.05, HUB[1] + 0.02, HUB[2] - 0.03];
        let mut cmd = None;
        for k in 0..100 {
            cmd = c.update(&state(k, root), None);
        }
        let cmd = cmd.unwrap();
        assert!(cmd.xy_table[0] > 0.0, "+x error ⇒ +x stroke: {cmd:?}");
        assert!(cmd.xy_table[1] < 0.0, "−y error ⇒ −y stroke: {cmd:?}");
        assert!(cmd.gyro_rate < 0.0, "root low ⇒ negative roll ⇒ negative precession rate: {cmd:?}");
        assert_eq!(cmd.step, 99);
        assert_eq!(cmd.seq, 99);
        // Bumpless start: the integrator starts at −K_p e₀ so the first output is 0; afterwards only the
        // integral grows for a constant error (the derivative of a constant is zero):
        // d = K_p e t/T_i with t = 99 updates · 0.01 s (rate 0.0025 m/step stays under the 0.005 m/step limit).
        let g = Scenario::default().controller.xy_table;
        let expected = g.kp * 0.05 * 0.99 / g.ti;
        assert!((cmd.xy_table[0] - expected).abs() < 1e-9, "{} vs {expected}", cmd.xy_table[0]);
    }

    #[test]
    fn the_horizontal_error_is_rotated_into_the_hook_frame() {
        let mut c = controller();
        let mut s = state(0, [HUB[0] - 0.05, HUB[1], HUB[2]]);
        s.measurement.blade_yaw = std::f64::consts::FRAC_PI_2;
        let (exy, _, _) = c.errors(&s);
        // R₃(90°) maps +x^G to −y^h: e = (0.05, 0) in G is (0, −0.05) in H.
        assert!(exy[0].abs() < 1e-12 && (exy[1] + 0.05).abs() < 1e-12, "{exy:?}");
        assert!(c.update(&s, None).is_some());
    }

    #[test]
    fn cog_shift_moves_against_a_precessed_gyroscope_and_the_guard_holds() {
        let mut c = controller();
        let mut s = state(0, HUB);
        s.measurement.gyro_angle = 0.3;
        let mut last = None;
        for k in 0..500 {
            s.step = k;
            last = c.update(&s, None);
        }
        let cmd = last.unwrap();
        assert!(cmd.cog_shift < 0.0, "θ > 0 ⇒ counterweight to −y^h: {cmd:?}");
        // Guard: at θ beyond 85° a root-high error (which asks for a positive rate) gets rate 0.
        let mut c = controller();
        let mut s = state(0, [HUB[0], HUB[1], HUB[2] + 0.2]);
        s.measurement.gyro_angle = 86f64.to_radians();
        for k in 0..50 {
            s.step = k;
            let cmd = c.update(&s, None).unwrap();
            assert!(cmd.gyro_rate <= 0.0, "rate {} would push past the guard", cmd.gyro_rate);
        }
    }

    #[test]
    fn repeated_and_past_steps_are_handled_and_reset_is_bumpless() {
        let mut c = controller();
        let root = [HUB[0] - 0.1, HUB[1], HUB[2]];
        let a = c.update(&state(0, root), None).unwrap();
        let b = c.update(&state(1, root), None).unwrap();
        let again = c.update(&state(1, root), None).unwrap();
        assert_eq!(b, again, "a re-delivered state gets the same command");
        assert!(b.xy_table[0] > a.xy_table[0]);
        // Step 0 again (plant reset): start from scratch, same as the very first answer (bar seq).
        let restarted = c.update(&state(0, root), None).unwrap();
        assert_eq!(restarted.xy_table, a.xy_table);
        assert!(restarted.seq > b.seq, "seq keeps increasing across resets");
        c.reset();
        let mut s = state(5, root);
        s.measurement.xy_strokes = [0.2, 0.0];
        let after_reset = c.update(&s, None).unwrap();
        // Bumpless: the first command equals the present stroke (within one rate-limit step).
        assert!((after_reset.xy_table[0] - 0.2).abs() < 1e-12, "{after_reset:?}");
    }
}
