//! `[controller]`: which controller runs, and the gains and limits of the study's HMC controller
//! (MODEL.md §6, study section 5.2, tables 3.5, 3.14, 3.17).
//!
//! The HMC controller has four loops (study figure 5.3):
//! - `xy_table`: two PIDs, on the root error e₁ₓ and e₁ᵧ (rotated into the hook frame H) → XY-table cylinder
//!   stroke references d_x, d_y [m]. Gains: table 3.5 (error in m, output in m).
//! - `gyroscope`: a PID on the root error e₁z, converted to the equivalent blade roll angle
//!   e_φ = −e₁z / `root_lever_arm` [rad] (the 1-DOF model of study §3.4.5 / C.4 is a roll model), → gyroscope
//!   precession-rate reference [rad/s]. Gains: table 3.14 (error in rad, output in rad/s).
//! - `cog_shift`: a slow PI on the gyroscope precession angle (reference 0) → COG counterweight position
//!   reference along y^h [m], so that the counterweight carries the steady wind moment and the gyroscopes never
//!   saturate. Table 3.17 gives K_p = 3, T_i = 0.02 s for the stand-alone COG-shifting loop on the root error;
//!   the study slowed it down for the HMC without giving numbers: the defaults here are our tuning, see
//!   docs/controller-design.md.
//!
//! Every PID is C(s) = K_p (1 + 1/(T_i s) + T_d s / (1 + T_d s / N)) (study eq. 3.90 with a first-order
//! derivative filter of time constant T_d/N), discretised at the exchange interval, with output limits, rate
//! limits and back-calculation anti-windup.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// Which controller the controller-node runs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// No control: every command is "hold neutral" and the node publishes nothing (baseline configuration).
    Off,
    /// The study's HMC controller: XY-table PIDs, gyroscope PID, COG-shift PI (MODEL.md §6).
    #[default]
    Hmc,
    /// An external controller (yours, e.g. `examples/python/`) publishes `controller/command`; the built-in
    /// controller-node must not run. See docs/controller-contract.md.
    External,
}

/// Gains and limits of one PID loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PidParams {
    /// Proportional gain K_p [output unit / error unit, given per loop].
    pub kp: f64,
    /// Integral time T_i [s]; 0 means no integral action.
    pub ti: f64,
    /// Derivative time T_d [s]; 0 means no derivative action.
    pub td: f64,
    /// Derivative filter ratio N [-]: the derivative acts through 1/(1 + T_d s/N), a first-order low-pass with
    /// corner frequency N/(2π T_d) [Hz]. The study (eq. 3.90) used an ideal derivative; N = 10 is the usual
    /// textbook choice (Åström & Hägglund), placing the filter a decade above 1/T_d.
    pub derivative_filter: f64,
    /// Output limit: the reference stays within ±`output_limit` [output unit]. Must match the actuator limit
    /// the plant declares (the plant clamps and flags anything beyond it).
    pub output_limit: f64,
    /// Rate limit of the output [output unit / s].
    pub rate_limit: f64,
    /// Anti-windup tracking time T_t [s] (back-calculation: the integrator is driven by
    /// (u_applied − u_computed)/T_t while the output is limited); 0 ⇒ T_t = √(T_i·T_d), or T_i without D.
    pub tracking_time: f64,
}

impl PidParams {
    fn validate(&self, key: &str) -> Result<(), ScenarioError> {
        check_range(&format!("{key}.kp"), self.kp, -1e6, 1e6)?;
        check_range(&format!("{key}.ti"), self.ti, 0.0, 1e6)?;
        check_range(&format!("{key}.td"), self.td, 0.0, 1e6)?;
        check_range(&format!("{key}.derivative_filter"), self.derivative_filter, 1.0, 1e4)?;
        check_range(&format!("{key}.output_limit"), self.output_limit, 1e-9, 1e6)?;
        check_range(&format!("{key}.rate_limit"), self.rate_limit, 1e-9, 1e6)?;
        check_range(&format!("{key}.tracking_time"), self.tracking_time, 0.0, 1e6)?;
        Ok(())
    }
}

/// `[controller]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    /// Which controller runs: `off`, `hmc` or `external`.
    pub kind: ControllerKind,
    /// Controller identity written into every `Command.controller_id` (1..=128 characters).
    pub id: String,
    /// XY-table loops (one PID per axis, same gains). Error e₁ₓ, e₁ᵧ in m (hook frame H), output stroke
    /// reference in m. Study table 3.5: K_p = 1, T_i = 0.2 s, T_d = 0.15 s (GM ∞, PM 60°, BW 3.67 Hz).
    /// Output limit 0.5 m: the concept cylinders' 0.5 m stroke (study table 2.6 / §3.3.1). Rate limit
    /// 0.5 m/s: our choice (the study gives none): 0.5 m in 1 s, well above what the 0.1 Hz wind content needs.
    pub xy_table: PidParams,
    /// Gyroscope loop. Error e_φ = −e₁z/`root_lever_arm` [rad] (equivalent blade roll), output precession-rate
    /// reference [rad/s]. Study table 3.14: K_p = 9.5, T_i = 0.465 s, T_d = 0.8 s (GM 22.3 dB, PM 61°,
    /// BW 0.464 Hz). Output limit 1 rad/s and rate limit 2 rad/s²: our choice (the study gives none; the
    /// table-5.2 run never needs more than a few tenths of a rad/s).
    pub gyroscope: PidParams,
    /// COG-shift loop: error e₂ = 0 − θ_gy [rad] (gyroscope precession angle), output counterweight position
    /// reference along y^h [m]. Our tuning (see docs/controller-design.md): K_p = 2 m/rad, T_i = 10 s, no D —
    /// a loop about ten times slower than the gyroscope loop. Output limit 3.5 m (the study needed a
    /// 3.43 m stroke, table 5.2); rate limit 0.5 m/s (our choice).
    pub cog_shift: PidParams,
    /// Lever arm converting the vertical root error into blade roll, ℓ [m]: the root's distance from the blade
    /// COG along y^b, 28.62 m (MODEL.md §2). e_φ = −e₁z/ℓ because a positive roll about x moves the root
    /// (at −y) down.
    pub root_lever_arm: f64,
    /// Gyroscope precession-angle guard [rad]: a precession-rate reference that would drive |θ_gy| beyond this
    /// is set to zero. 85° (the acceptance limit, below the 90° saturation of eq. 4.65).
    pub gyro_angle_guard: f64,
    /// Rotate the horizontal root error from G into the hook frame H by the measured blade yaw before the
    /// XY-table PIDs (the cylinders act along x^h, y^h). True by default.
    pub error_in_hook_frame: bool,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Hmc,
            id: "hmc-pid".into(),
            xy_table: PidParams {
                kp: 1.0,
                ti: 0.2,
                td: 0.15,
                derivative_filter: 10.0,
                output_limit: 0.5,
                rate_limit: 0.5,
                tracking_time: 0.0,
            },
            gyroscope: PidParams {
                kp: 9.5,
                ti: 0.465,
                td: 0.8,
                derivative_filter: 10.0,
                output_limit: 1.0,
                rate_limit: 2.0,
                tracking_time: 0.0,
            },
            cog_shift: PidParams {
                kp: 2.0,
                ti: 10.0,
                td: 0.0,
                derivative_filter: 10.0,
                output_limit: 3.5,
                rate_limit: 0.5,
                tracking_time: 0.0,
            },
            root_lever_arm: 28.62,
            gyro_angle_guard: 85.0_f64.to_radians(),
            error_in_hook_frame: true,
        }
    }
}

impl ControllerParams {
    /// Check ranges; errors name the key (`controller.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.id.is_empty() || self.id.len() > 128 {
            return Err(ScenarioError::Range {
                key: "controller.id".into(),
                value: self.id.clone(),
                message: "must be 1..=128 characters".into(),
            });
        }
        self.xy_table.validate("controller.xy_table")?;
        self.gyroscope.validate("controller.gyroscope")?;
        self.cog_shift.validate("controller.cog_shift")?;
        check_range("controller.root_lever_arm", self.root_lever_arm, 0.1, 200.0)?;
        check_range("controller.gyro_angle_guard", self.gyro_angle_guard, 0.0, std::f64::consts::FRAC_PI_2)?;
        Ok(())
    }
}
