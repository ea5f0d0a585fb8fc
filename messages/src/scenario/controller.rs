//! `[controller]`: which controller runs, and the gains and limits of the study's HMC controller
//! (MODEL.md §6, study section 5.2, tables 3.5, 3.14, 3.17).
//!
//! The HMC controller has four loops (study figure 5.3):
//! - `xy_table`, `xy_table_y`: two PIDs, on the root error e₁ₓ and e₁ᵧ (rotated into the hook frame H) →
//!   XY-table cylinder stroke references d_x, d_y \[m\]. Gains: table 3.5 (error in m, output in m), retuned.
//! - `gyroscope`: a PID on the root error e₁z, converted to the equivalent blade roll angle
//!   e_φ = −e₁z / `root_lever_arm` \[rad\] (the 1-DOF model of study §3.4.5 / C.4 is a roll model), → gyroscope
//!   precession-rate reference [rad/s]. Gains: table 3.14 (error in rad, output in rad/s).
//! - `cog_shift`: a slow PI on the gyroscope precession angle (reference 0) → COG counterweight position
//!   reference along y^h \[m\], so that the counterweight carries the steady wind moment and the gyroscopes never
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
    /// A Functional Mock-up Unit (FMI 2.0 or 3.0 co-simulation, `controller.fmu`) run by the controller-node, its
    /// signals connected by `[controller.fmu_mapping]`. See docs/fmi.md.
    Fmu,
    /// The study's single-loop power-swivel controller (AM2, table 3.8, `[controller.power_swivel]`) for
    /// `plant.configuration = "power_swivel"`.
    PowerSwivel,
    /// The study's single-loop wind-vane controller (AM3, table 3.11, `[controller.wind_vanes]`) for
    /// `plant.configuration = "wind_vanes"`.
    WindVanes,
}

/// The error the COG-shift loop acts on (`controller.cog_shift_input`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CogShiftInput {
    /// The gyroscope precession angle (HMC): e₂ = 0 − θ_gy \[rad\].
    #[default]
    GyroAngle,
    /// The root height (COG shifting alone): e = e₁z/ℓ \[rad\].
    RootHeight,
}

/// Gains and limits of one PID loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PidParams {
    /// Proportional gain K_p [output unit / error unit, given per loop].
    pub kp: f64,
    /// Integral time T_i \[s\]; 0 means no integral action.
    pub ti: f64,
    /// Derivative time T_d \[s\]; 0 means no derivative action.
    pub td: f64,
    /// Derivative filter ratio N [-]: the derivative acts through 1/(1 + T_d s/N), a first-order low-pass with
    /// corner frequency N/(2π T_d) \[Hz\]. The study (eq. 3.90) used an ideal derivative; N = 10 is the usual
    /// textbook choice (Åström & Hägglund), placing the filter a decade above 1/T_d.
    pub derivative_filter: f64,
    /// Output limit: the reference stays within ±`output_limit` [output unit]. Must match the actuator limit
    /// the plant declares (the plant clamps and flags anything beyond it).
    pub output_limit: f64,
    /// Rate limit of the output [output unit / s].
    pub rate_limit: f64,
    /// Anti-windup tracking time T_t \[s\] (back-calculation: the integrator is driven by
    /// (u_applied − u_computed)/T_t while the output is limited); 0 ⇒ T_t = √(T_i·T_d), or T_i without D.
    pub tracking_time: f64,
}

/// A `[controller.<loop>]` table as written in a scenario: every key optional, missing keys keep the loop's
/// default (so `--set controller.cog_shift.ti=20` works on its own).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialPid {
    kp: Option<f64>,
    ti: Option<f64>,
    td: Option<f64>,
    derivative_filter: Option<f64>,
    output_limit: Option<f64>,
    rate_limit: Option<f64>,
    tracking_time: Option<f64>,
}

impl PartialPid {
    fn over(self, d: PidParams) -> PidParams {
        PidParams {
            kp: self.kp.unwrap_or(d.kp),
            ti: self.ti.unwrap_or(d.ti),
            td: self.td.unwrap_or(d.td),
            derivative_filter: self.derivative_filter.unwrap_or(d.derivative_filter),
            output_limit: self.output_limit.unwrap_or(d.output_limit),
            rate_limit: self.rate_limit.unwrap_or(d.rate_limit),
            tracking_time: self.tracking_time.unwrap_or(d.tracking_time),
        }
    }
}

fn de_xy<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidParams, D::Error> {
    Ok(PartialPid::deserialize(d)?.over(ControllerParams::default().xy_table))
}
fn de_xy_y<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidParams, D::Error> {
    Ok(PartialPid::deserialize(d)?.over(ControllerParams::default().xy_table_y))
}
fn de_gyro<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidParams, D::Error> {
    Ok(PartialPid::deserialize(d)?.over(ControllerParams::default().gyroscope))
}
fn de_cog<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidParams, D::Error> {
    Ok(PartialPid::deserialize(d)?.over(ControllerParams::default().cog_shift))
}
fn de_swivel<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidParams, D::Error> {
    Ok(PartialPid::deserialize(d)?.over(ControllerParams::default().power_swivel))
}
fn de_vanes<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidParams, D::Error> {
    Ok(PartialPid::deserialize(d)?.over(ControllerParams::default().wind_vanes))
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
    /// Which controller runs: `off`, `hmc`, `external`, `fmu`, or a single-method loop (`power_swivel`,
    /// `wind_vanes`).
    pub kind: ControllerKind,
    /// Controller identity written into every `Command.controller_id` (1..=128 characters).
    pub id: String,
    /// XY-table loop along x^h (`xy_table_y` holds the y^h loop). Error e₁ₓ in m (hook frame H), output
    /// stroke reference in m. Study table 3.5: K_p = 1, T_i = 0.2 s, T_d = 0.15 s (GM ∞, PM 60°, BW 3.67 Hz).
    /// Default here K_p = 3, T_i = 1 s, T_d = 0.1 s: with the study's T_i = 0.2 s (and up to 0.5 s) the x
    /// loop of the 6-DOF plant excites a growing yaw/x oscillation in steady 15 m/s wind (blade yaw ±5°,
    /// root error metres; docs/controller-design.md); T_i ≥ 1 s removes it, and K_p = 3 recovers the
    /// rejection of the yaw-driven root motion (1° of yaw moves the root 0.5 m in x) without driving the
    /// cylinder into its 100 kN force limit (K_p = 4 does, a quarter of the time). Tuning: docs/RESULTS.md.
    /// Output limit 0.5 m: the concept cylinders' 0.5 m stroke (study table 2.6 / §3.3.1). Rate limit
    /// 0.5 m/s: our choice (the study gives none): 0.5 m in 1 s, well above what the 0.1 Hz wind content needs.
    #[serde(deserialize_with = "de_xy")]
    pub xy_table: PidParams,
    /// XY-table loop along y^h (same units; keys absent keep these defaults). Default K_p = 1, T_i = 0.05 s,
    /// T_d = 0.15 s: the study's table-3.5 K_p and T_d with a 4× faster integral. The y loop rejects the
    /// slow sway of the whole suspended load along y (period ≈ 11 s, almost undamped); the XY table cannot
    /// damp that sway (table and counterweight move oppositely, the suspended COG stays put), only track it,
    /// so the rejection is the loop gain at the sway frequency: ≈ 9 with T_i = 0.2 s (axial error −80 %
    /// on the reference winds), ≈ 36 with T_i = 0.05 s (−92…97 %). The x loop cannot take that integral.
    #[serde(deserialize_with = "de_xy_y")]
    pub xy_table_y: PidParams,
    /// Gyroscope loop. Error e_φ = −e₁z/`root_lever_arm` \[rad\] (equivalent blade roll), output precession-rate
    /// reference [rad/s]. Study table 3.14: K_p = 9.5, T_i = 0.465 s, T_d = 0.8 s (GM 22.3 dB, PM 61°,
    /// BW 0.464 Hz). Output limit 1 rad/s and rate limit 2 rad/s²: our choice (the study gives none; the
    /// table-5.2 run never needs more than a few tenths of a rad/s).
    #[serde(deserialize_with = "de_gyro")]
    pub gyroscope: PidParams,
    /// COG-shift loop: error e₂ = 0 − θ_gy \[rad\] (gyroscope precession angle), output counterweight position
    /// reference along y^h \[m\]. Our tuning (docs/controller-design.md, docs/RESULTS.md): K_p = 1 m/rad,
    /// T_i = 15 s, no D, rate limit 0.15 m/s. The trade-off: every move of the 100 t counterweight pushes the
    /// rest of the 662 t load the other way and sets the ~11 s y sway going (axial error), while a slow
    /// counterweight leaves the gusts to the gyroscopes, which then run into the angle guard (radial
    /// error). K_p = 2, T_i = 10 s, 0.2 m/s (session 1) lost 80 → 20 % of the axial reduction to the sway.
    /// Output limit 4 m (the plant's COG-cylinder stroke; the study needed 3.43 m, table 5.2).
    #[serde(deserialize_with = "de_cog")]
    pub cog_shift: PidParams,
    /// Power-swivel loop (`kind = "power_swivel"`, AM2): error e_γ = e_h,x/`root_lever_arm` \[rad\] (the yaw
    /// that brings the root onto the hub along x^h; the 1-DOF model of §3.4.3 / C.4 is a yaw model), output
    /// the swivel motor angle reference θ_m^ref \[rad\] (eq. 3.23; `plant.power_swivel.inner_loop = "position"`).
    /// Study table 3.8: K_p = 0.45, T_i = 11.8 s, T_d = 2 s (GM 6.6 dB, PM 61°, BW 0.0043 Hz). Derivative
    /// filter N = 200: Simulink's PID default filter coefficient 100 rad/s (N = 100 s⁻¹ · T_d), the reading
    /// that reproduces table 3.14 (docs/controller-design.md §6.2, item 4). Output limit ±45° (the plant's
    /// reference limit), rate limit 0.1 rad/s: our choices (the study gives none).
    #[serde(deserialize_with = "de_swivel")]
    pub power_swivel: PidParams,
    /// Wind-vane loop (`kind = "wind_vanes"`, AM3): error e_γ = −γ, the measured blade yaw \[rad\] (eq. C.7
    /// closes the loop on the yaw, §3.4.4; docs/controller-design.md §8 says why not e_h,x/ℓ), output the vane
    /// angle reference θ_v^ref \[rad\], kept in 0 ≤ θ_v ≤ π/2 (§3.4.4: drag only, C_D = 4θ_v/π). Study table
    /// 3.11: K_p = 10, T_i = 0.5 s, T_d = 10 s (GM 55.5 dB, PM 62°, BW 0.102 Hz). Derivative filter
    /// N = 1000 (Simulink's 100 rad/s; with N = 10 the filter sits at the crossover and the loop is unstable,
    /// docs/controller-design.md §3). Output limit π/2; rate limit 1 rad/s: our choice.
    #[serde(deserialize_with = "de_vanes")]
    pub wind_vanes: PidParams,
    /// Lever arm converting the vertical root error into blade roll, ℓ \[m\]: the root's distance from the blade
    /// COG along y^b, 28.62 m (MODEL.md §2). e_φ = −e₁z/ℓ because a positive roll about x moves the root
    /// (at −y) down.
    pub root_lever_arm: f64,
    /// Gyroscope precession-angle guard \[rad\]: a precession-rate reference that would drive |θ_gy| beyond this
    /// is set to zero. 15° (issue #13, session 13): the pair's net angular momentum 2H_s sin θ couples the lower
    /// block's pitch and yaw (`plant.gyroscope.body_rotation_moment`). Without the x loop's yaw decoupling
    /// the loops are linearly unstable from θ ≈ 5° (0.39 Hz), and 12–16 of 60 winds diverge at a 20° guard.
    /// With the decoupling at 0.3 Hz, 15° keeps all 60 bounded (docs/controller-design.md §7.4). The study's
    /// 80° (5° below the 85° acceptance limit) is right for body_rotation_moment = false.
    pub gyro_angle_guard: f64,
    /// Braking time T_b of the gyroscope guard \[s\] (issue #13, session 18; 0 = the hard guard of sessions
    /// 1–17): the precession-rate reference is bounded by the distance to the guard it heads for,
    /// −(θ_g + θ)/T_b ≤ θ̇_ref ≤ (θ_g − θ)/T_b, so the pair slows exponentially with time constant T_b as it
    /// nears either guard instead of stopping within the speed loop's 0.1 s. A hard stop is a step of the
    /// pair's moment n·H_s·θ̇·cos θ on the lower block (0.4–1.7 MN m at 0.07–0.14 rad/s) that rings the COG
    /// counterweight's cylinder (≈ 2 Hz) and the XY cylinders: 80 kN peak COG force over seeds 1–60 at
    /// 15 m/s with the hard guard, 48 kN at T_b = 2 s, with a max radial error of 227 and 220 mm
    /// (docs/controller-design.md §7.7). 2 s costs no precision at 9–18 m/s (`hmc study S1`).
    pub gyro_guard_braking_time: f64,
    /// Corner frequency f_c of the x^h loop's yaw decoupling \[Hz\] (issue #13; 0 = off, the study's loop).
    /// The x^h PID acts on e_h,x + ℓ·HP(sin γ), HP(s) = s/(s + 2π f_c), ℓ = `root_lever_arm`, γ the measured
    /// blade yaw: the yaw-driven root motion (ℓ sin γ along x) reaches the x loop only below f_c. Why: with
    /// the precessed gyroscope pair's −ω × h on the lower block (`plant.gyroscope.body_rotation_moment`) the
    /// assembly's pitch rate drives yaw, and the x loop closing on that yaw destabilises the pitch/x mode at
    /// 0.39 Hz (linearised: σ > 0 for every θ ≳ 5° without it). 0.3 Hz (session 13) keeps the four loops
    /// stable up to the 15° guard and all 60 winds of seeds 1–60 bounded, at the cost of the yaw the x loop
    /// no longer follows above f_c (radial reduction 70.6 % on seeds 1–5 against 76.3 % without it, which
    /// diverged in 12–16 of 60 winds); docs/controller-design.md §7.4. 0 = off.
    pub x_yaw_decoupling_corner: f64,
    /// Notch frequency f_n of the x^h loop's yaw decoupling as a notch \[Hz\] (issue #13, session 22; 0 = off,
    /// the default): instead of the first-order high-pass above, the x^h PID acts on e_h,x + ℓ·BP(sin γ) with
    /// BP = 1 − N, N(s) = (s² + ω_n²)/(s² + 2ζ_n ω_n s + ω_n²), so the yaw-driven root motion reaches the x loop
    /// through the notch N: nothing of it at the 0.39 Hz pitch/yaw mode the x loop destabilises, and at the
    /// 0.1 Hz yaw mode almost all of it (0.387 Hz, ζ_n = 0.1: gain 0.998, 3.4° of lag, against 0.95 and 20° for
    /// the 0.3 Hz high-pass). Measured, not the default: docs/controller-design.md §7.9. Needs
    /// `x_yaw_decoupling_corner = 0` (one decoupling at a time). The built-in loops only: the Python example
    /// and the C FMU implement the first-order decoupling.
    pub x_yaw_notch_frequency: f64,
    /// Damping ratio ζ_n of the notch's poles (`x_yaw_notch_frequency`) [-]: its width, −3 dB at
    /// ω_n(√(1 + ζ_n²) ± ζ_n).
    pub x_yaw_notch_damping: f64,
    /// Corner frequency f_s of the COG-shift reference's smoothing \[Hz\] (issue #13, session 20; 0 = off, the
    /// study's PI): the COG-shift PI's output passes a critically damped second-order low-pass 1/(τs + 1)²,
    /// τ = 1/(2π f_s), before it becomes the counterweight reference, so the reference's rate never steps. A
    /// step Δv in that rate (the PI leaving its 4 m output limit at K_p·θ̇ ≈ 0.07 m/s, the rate limit letting
    /// go) rings the 100 t counterweight on its cylinder, a 1.95 Hz oscillator (table E.1's k_h, c_h), with
    /// ≈ Δv·√(k_h M_cw2) = 1.23e6 N s/m × Δv: 40 ± 26 kN peak COG force over seeds 1–5 without it, 13.4 kN
    /// at 0.5 Hz (table 5.2: 13 kN), the max radial error unchanged (212 mm; seeds 1–60: 220 ± 52 mm either
    /// way); docs/controller-design.md §7.8. 0.5 Hz (session 22; 0.3 Hz in sessions 20–21) is 3.9× below that
    /// mode (attenuated 16×) and leaves the load's 0.087 Hz sway along y damped (ζ +0.0011), which the lag
    /// of 0.3 Hz turned slightly unstable (ζ −0.0001).
    pub cog_shift_reference_corner: f64,
    /// Rotate the horizontal root error from G into the hook frame H by the measured blade yaw before the
    /// XY-table PIDs (the cylinders act along x^h, y^h). True by default.
    pub error_in_hook_frame: bool,
    /// What the COG-shift loop acts on: `gyro_angle` (the HMC, section 5.2: unload the gyroscopes, e₂ = 0 − θ_gy)
    /// or `root_height` (COG shifting alone, AM5/AM5.B, section 3.5.5: e = e₁z/ℓ, the blade roll error, with the
    /// table 3.17 gains K_p = 3 m/rad, T_i = 0.02 s; +shift raises the root).
    #[serde(default)]
    pub cog_shift_input: CogShiftInput,
    /// Wind-load feed-forward on top of the HMC loops (`[controller.feedforward]`, off by default; see
    /// [`FeedForwardParams`] and docs/STUDY.md). With `enabled = true` and `kind = "hmc"` the controller is
    /// `hmc_control::FeedForwardController`.
    pub feedforward: FeedForwardParams,
    /// Scheduled HMC (`[controller.scheduling]`, off by default; see [`SchedulingParams`] and docs/STUDY.md).
    /// With `enabled = true` and `kind = "hmc"` the controller is `hmc_control::ScheduledHmcController`
    /// (takes precedence over `feedforward`).
    pub scheduling: SchedulingParams,
    /// The FMU the controller-node runs with `kind = "fmu"`: path of an FMI 2.0 or 3.0 co-simulation `.fmu`
    /// file, relative to the working directory (empty: none). See docs/fmi.md.
    pub fmu: String,
    /// `[controller.fmu_mapping]`: which plant-state fields feed the FMU's inputs, which FMU outputs become
    /// which command fields, the FMU parameters to set, and the step timeout (`kind = "fmu"`).
    pub fmu_mapping: FmuMapping,
    /// `[controller.hub_tracking]`: following a moving hub (issue #20; docs/scenario.md `[hub]`).
    pub hub_tracking: super::hub::HubTrackingParams,
}

/// A value given to an FMU parameter (`[controller.fmu_mapping.parameters]`): a TOML float or integer for an
/// FMI `Real` (FMI 3.0 `Float64`), an integer for an `Integer` or FMI 2.0 `Enumeration` (FMI 3.0 `Int32`),
/// true/false for a `Boolean`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum FmuValue {
    /// true / false, for a `Boolean` variable.
    Boolean(bool),
    /// An integer, for an `Integer`/`Enumeration` (FMI 3.0 `Int32`) variable (or a `Real`/`Float64` one).
    Integer(i64),
    /// A float, for a `Real` (FMI 3.0 `Float64`) variable.
    Real(f64),
}

/// `[controller.fmu_mapping]`: how the controller-node connects an FMU (`controller.kind = "fmu"`) to the bus.
///
/// Every key of `inputs`, `outputs` and `parameters` is an FMU variable name exactly as in the FMU's
/// `modelDescription.xml`. Plant-state fields are paths into the `plant/state` payload (docs/messages.md),
/// array elements by index: `measurement.root_position[0]`. Command fields are `xy_table[0]`, `xy_table[1]`,
/// `gyro_rate`, `cog_shift`, `power_swivel_angle`, `power_swivel_rate`, `wind_vane_angle`; a field no output
/// feeds is 0. Units are
/// the contract's (SI: m, rad, rad/s, s); the FMU must use the same.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FmuMapping {
    /// FMU input (causality `input`, type `Real`, FMI 3.0 `Float64`) → the plant-state field that feeds it at every step.
    pub inputs: std::collections::BTreeMap<String, String>,
    /// FMU output (causality `output`, type `Real`, FMI 3.0 `Float64`) → the command field it becomes.
    pub outputs: std::collections::BTreeMap<String, String>,
    /// FMU parameter (causality `parameter`) → the value set before initialisation (after every reset too).
    pub parameters: std::collections::BTreeMap<String, FmuValue>,
    /// Longest time one FMU call (a `DoStep`, the instantiation, the initialisation) may take before the
    /// controller-node gives up on the FMU and stops with an error \[s\]; 0 ⇒ `run.lockstep_timeout`.
    /// In real time a step longer than `run.exchange_interval` but shorter than this is a counted overrun.
    pub step_timeout: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Hmc,
            id: "hmc-pid".into(),
            xy_table: PidParams {
                kp: 3.0,
                ti: 1.0,
                td: 0.1,
                derivative_filter: 10.0,
                output_limit: 0.5,
                rate_limit: 0.5,
                tracking_time: 0.0,
            },
            xy_table_y: PidParams {
                kp: 1.0,
                ti: 0.05,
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
                kp: 1.0,
                ti: 15.0,
                td: 0.0,
                derivative_filter: 10.0,
                output_limit: 4.0,
                rate_limit: 0.15,
                tracking_time: 0.0,
            },
            power_swivel: PidParams {
                kp: 0.45,
                ti: 11.8,
                td: 2.0,
                derivative_filter: 200.0,
                output_limit: std::f64::consts::FRAC_PI_4,
                rate_limit: 0.1,
                tracking_time: 0.0,
            },
            wind_vanes: PidParams {
                kp: 10.0,
                ti: 0.5,
                td: 10.0,
                derivative_filter: 1000.0,
                output_limit: std::f64::consts::FRAC_PI_2,
                rate_limit: 1.0,
                tracking_time: 0.0,
            },
            root_lever_arm: 28.62,
            gyro_angle_guard: 15.0_f64.to_radians(),
            gyro_guard_braking_time: 2.0,
            x_yaw_decoupling_corner: 0.3,
            x_yaw_notch_frequency: 0.0,
            x_yaw_notch_damping: 0.1,
            cog_shift_reference_corner: 0.5,
            error_in_hook_frame: true,
            cog_shift_input: CogShiftInput::GyroAngle,
            feedforward: FeedForwardParams::default(),
            scheduling: SchedulingParams::default(),
            fmu: String::new(),
            fmu_mapping: FmuMapping::default(),
            hub_tracking: super::hub::HubTrackingParams::default(),
        }
    }
}

impl ControllerParams {
    /// Check ranges; errors name the key (`controller.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.id.is_empty() || self.id.len() > 128 {
            return Err(ScenarioError::range("controller.id", &self.id, "must be 1..=128 characters"));
        }
        self.xy_table.validate("controller.xy_table")?;
        self.xy_table_y.validate("controller.xy_table_y")?;
        self.gyroscope.validate("controller.gyroscope")?;
        self.cog_shift.validate("controller.cog_shift")?;
        self.power_swivel.validate("controller.power_swivel")?;
        self.wind_vanes.validate("controller.wind_vanes")?;
        check_range("controller.root_lever_arm", self.root_lever_arm, 0.1, 200.0)?;
        check_range("controller.x_yaw_decoupling_corner", self.x_yaw_decoupling_corner, 0.0, 10.0)?;
        check_range("controller.x_yaw_notch_frequency", self.x_yaw_notch_frequency, 0.0, 10.0)?;
        check_range("controller.x_yaw_notch_damping", self.x_yaw_notch_damping, 0.01, 5.0)?;
        if self.x_yaw_notch_frequency > 0.0 && self.x_yaw_decoupling_corner > 0.0 {
            return Err(ScenarioError::range(
                "controller.x_yaw_notch_frequency",
                self.x_yaw_notch_frequency,
                "replaces the first-order yaw decoupling: set controller.x_yaw_decoupling_corner = 0 with it",
            ));
        }
        check_range("controller.cog_shift_reference_corner", self.cog_shift_reference_corner, 0.0, 10.0)?;
        // Above π/2 the guard never engages (the study's unsaturated gyroscope of table 4.6 precesses freely).
        check_range("controller.gyro_angle_guard", self.gyro_angle_guard, 0.0, 1e3)?;
        check_range("controller.gyro_guard_braking_time", self.gyro_guard_braking_time, 0.0, 1e3)?;
        self.feedforward.validate()?;
        self.scheduling.validate()?;
        self.hub_tracking.validate()?;
        check_range("controller.fmu_mapping.step_timeout", self.fmu_mapping.step_timeout, 0.0, 3600.0)?;
        if self.kind == ControllerKind::Fmu {
            if self.fmu.trim().is_empty() {
                return Err(ScenarioError::range(
                    "controller.fmu",
                    "\"\"",
                    "kind = \"fmu\" needs the path of an FMI 2.0 or 3.0 co-simulation .fmu file (docs/fmi.md)",
                ));
            }
            if self.fmu_mapping.outputs.is_empty() {
                return Err(ScenarioError::range(
                    "controller.fmu_mapping.outputs",
                    "{}",
                    "kind = \"fmu\" needs at least one FMU output mapped to a command field (docs/fmi.md)",
                ));
            }
        }
        Ok(())
    }
}

/// `[controller.feedforward]`: wind-load feed-forward added to the HMC loops (our design, docs/STUDY.md).
///
/// The wind moment about the roll axis x^h, m_w = M_x cos γ + M_y sin γ (the blade-COG moment of `wind/loads`
/// rotated into H by the measured yaw γ), is what the gyroscopes and the COG counterweight exist to carry
/// (study §5.1). Instead of waiting for it to show as a root error, the controller commands it directly:
/// - COG shift: s_ff = k_cog · LP(m_w) / (M_cw2 g), LP a first-order low-pass of time constant
///   `cog_time_constant` — the counterweight carries the slow part of the moment (a counterweight at s adds
///   −s M_cw2 g about x^h);
/// - gyroscopes: θ̇_ff = k_gy · lead(−(m_w − LP(m_w))) / (n H_s cos θ): the gyroscopes carry the rest
///   (eq. 4.65 inverted), through a lead (τ s + 1)/(τ s/N + 1) that cancels the precession speed loop's
///   lag τ (table B.2: 0.098 s).
///
/// The HMC's PIDs stay in place as feedback on what the feed-forward leaves. The loads come from the
/// `wind/loads` topic (same step as the plant state); in-process runners pass them directly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FeedForwardParams {
    /// Use the feed-forward controller (with `kind = "hmc"`).
    pub enabled: bool,
    /// Gain k_gy on the gyroscopes' share of the roll moment, relative to the rigid model 1/(n H_s) [-].
    /// 1.65: from the 6-DOF linearisation at 0.1 Hz (`hmc-study --design-ff`, docs/STUDY.md) — the wind
    /// moment acts on the blade, the gyroscopes on the lower block, and the locked UQC / XY-table joints
    /// (5e8 N m/rad, eq. 4.37) deflect in between, so holding the root height takes ~1.65–1.84× the moment.
    pub gyro_gain: f64,
    /// Lead time constant τ cancelling the gyroscope speed loop \[s\] (table B.2: 0.098 s); 0 = no lead.
    pub gyro_lead: f64,
    /// Lead ratio N of (τ s + 1)/(τ s/N + 1) [-] (5: the lead's own lag τ/N = 0.02 s, two exchange steps).
    pub gyro_lead_ratio: f64,
    /// Gain k_cog on the low-passed roll moment sent to the COG counterweight, relative to the rigid model
    /// 1/(M_cw2 g) [-]. The 6-DOF linearisation's low-frequency ratio is 1.84 (`hmc-study --design-ff`), but
    /// moving the 100 t counterweight with the wind excites the pendulum in y (study §4.4.5): over the
    /// reference case's 5 seeds it made the radial error worse (max 314 → 353 mm), so the default is 0 —
    /// the HMC's COG-shift PI on the gyroscope angle carries the slow moment (docs/STUDY.md).
    pub cog_gain: f64,
    /// Time constant of the low-pass LP of the roll moment carried by the counterweight \[s\]. Slow, like
    /// the study's slowed-down COG loop (§4.4.5): a fast counterweight excites the pendulum in y.
    pub cog_time_constant: f64,
    /// Smallest cos θ_gy the feed-forward divides by [-] (keeps it finite towards the 90° saturation).
    pub min_cos: f64,
}

impl Default for FeedForwardParams {
    fn default() -> Self {
        Self {
            enabled: false,
            gyro_gain: 1.65,
            gyro_lead: 0.098,
            gyro_lead_ratio: 5.0,
            cog_gain: 0.0,
            cog_time_constant: 20.0,
            min_cos: 0.3,
        }
    }
}

impl FeedForwardParams {
    /// Check ranges; errors name the key (`controller.feedforward.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("controller.feedforward.gyro_gain", self.gyro_gain, 0.0, 10.0)?;
        check_range("controller.feedforward.gyro_lead", self.gyro_lead, 0.0, 10.0)?;
        check_range("controller.feedforward.gyro_lead_ratio", self.gyro_lead_ratio, 1.0, 100.0)?;
        check_range("controller.feedforward.cog_gain", self.cog_gain, 0.0, 10.0)?;
        check_range("controller.feedforward.cog_time_constant", self.cog_time_constant, 0.01, 1e4)?;
        check_range("controller.feedforward.min_cos", self.min_cos, 0.01, 1.0)?;
        Ok(())
    }
}

/// `[controller.scheduling]`: the HMC's four loops with five additions (our design, docs/STUDY.md),
/// `hmc_control::ScheduledHmcController`. Every addition is off at its zero value; with all of them at zero the
/// controller is the HMC, command for command.
///
/// - **Gyroscope parking** (`park_angle`, `park_start`): the COG-shift PI drives the precession angle to
///   θ_park = park_angle · sign(s) · ramp((|s| − park_start)/(s_lim − park_start)) instead of 0, s the measured
///   counterweight stroke, s_lim its stroke limit. Near the stroke limit the counterweight can carry no more of
///   a growing roll moment and the gyroscopes must take the gust; the angular impulse they can give is
///   n H_s (sin θ_start − sin θ_guard) (eq. 4.65 integrated), so a gyroscope parked on the far side of zero has
///   up to twice the impulse of one parked at 0. The steady state is unchanged (the gyroscopes carry no steady
///   moment; the counterweight sits where the HMC would put it).
/// - **Gain scheduling on the gyroscope angle** (`gyro_min_cos`): the gyroscope PID commands the moment-
///   equivalent rate u and the reference is θ̇ = u/max(cos θ, c_min) (the pair's moment is n H_s θ̇ cos θ,
///   eq. 4.65), so the roll loop's gain does not fall with the angle; 0 = off (the HMC's constant gain).
/// - **Yaw compensation of the x^h table loop** (`yaw_gain`, `yaw_rate_gain`): the root's displacement by the
///   measured blade yaw γ, ℓ sin γ along x (ℓ = `root_lever_arm`; 1° moves the root 0.5 m), is added to the
///   x^h stroke reference with gain k_γ, and its rate ℓ γ̇ cos γ with k_γ̇ \[s\]: the yaw part of the error is
///   cancelled kinematically, without the x loop's integral that excites the yaw/x oscillation.
/// - **Gyroscope feed-forward** (`feedforward`): the gyroscope share of `[controller.feedforward]`.
/// - **Soft angle guard** (`soft_guard_angle`, `soft_guard_gain`): see the fields.
///
/// Recommended (docs/STUDY.md, the `controllers` study case `hmc-sched`, max radial error −34 % against the
/// retuned PIDs over 5 seeds at U = 15 m/s): `enabled = true`, `feedforward = true`, `yaw_gain = 0.5`,
/// `yaw_limit = 0.2`,
/// `soft_guard_angle = 0.698` (40°), `soft_guard_gain = 0.01`; parking and gain scheduling stay 0 (tried, worse).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SchedulingParams {
    /// Use the scheduled HMC (with `kind = "hmc"`).
    pub enabled: bool,
    /// Largest parking angle of the gyroscopes, reached at the counterweight's stroke limit \[rad\]; 0 = off.
    pub park_angle: f64,
    /// Counterweight stroke |s| from which the parking angle ramps up \[m\] (below: θ_park = 0, the HMC).
    pub park_start: f64,
    /// Smallest cos θ the gyroscope gain scheduling divides by [-]; 0 = no scheduling.
    pub gyro_min_cos: f64,
    /// Gain k_γ on the yaw displacement of the root added to the x^h stroke reference [-]; 0 = off.
    pub yaw_gain: f64,
    /// Gain k_γ̇ on the yaw velocity of the root, ℓ γ̇ cos γ, added to the x^h stroke reference \[s\]; 0 = off.
    pub yaw_rate_gain: f64,
    /// Largest magnitude of the yaw compensation along x^h \[m\]; 0 = no cap (it is always within the stroke).
    pub yaw_limit: f64,
    /// Add the gyroscope share of the wind-moment feed-forward of `[controller.feedforward]` (its `gyro_gain`,
    /// `gyro_lead`, `gyro_lead_ratio`, `cog_time_constant`; the counterweight share stays with the COG PI) to
    /// the scheduled gyroscope loop, in the same moment-equivalent rate. False = off.
    pub feedforward: bool,
    /// Soft angle guard: beyond |θ| = `soft_guard_angle` \[rad\] the gyroscope loop's roll error becomes
    /// e_φ − k_s sign(θ)(|θ| − θ_s), so that a roll moment the counterweight cannot carry leaves a root error
    /// (k_s ℓ per rad beyond θ_s) instead of driving the pair into the hard guard, where it has no authority
    /// left in that direction; 0 = off.
    pub soft_guard_angle: f64,
    /// Gain k_s of the soft angle guard [rad of blade roll per rad of precession beyond `soft_guard_angle`].
    pub soft_guard_gain: f64,
}

impl Default for SchedulingParams {
    fn default() -> Self {
        Self {
            enabled: false,
            park_angle: 0.0,
            park_start: 0.0,
            gyro_min_cos: 0.0,
            yaw_gain: 0.0,
            yaw_rate_gain: 0.0,
            yaw_limit: 0.0,
            feedforward: false,
            soft_guard_angle: 0.0,
            soft_guard_gain: 0.0,
        }
    }
}

impl SchedulingParams {
    /// Check ranges; errors name the key (`controller.scheduling.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("controller.scheduling.park_angle", self.park_angle, 0.0, std::f64::consts::FRAC_PI_2)?;
        check_range("controller.scheduling.park_start", self.park_start, 0.0, 1e3)?;
        check_range("controller.scheduling.gyro_min_cos", self.gyro_min_cos, 0.0, 1.0)?;
        check_range("controller.scheduling.yaw_gain", self.yaw_gain, -10.0, 10.0)?;
        check_range("controller.scheduling.yaw_rate_gain", self.yaw_rate_gain, -100.0, 100.0)?;
        check_range("controller.scheduling.yaw_limit", self.yaw_limit, 0.0, 10.0)?;
        check_range("controller.scheduling.soft_guard_angle", self.soft_guard_angle, 0.0, std::f64::consts::FRAC_PI_2)?;
        check_range("controller.scheduling.soft_guard_gain", self.soft_guard_gain, 0.0, 1.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;

    #[test]
    fn a_single_loop_key_can_be_overridden_and_bad_keys_are_named() {
        let s = Scenario::from_toml_with("", &["controller.cog_shift.ti=20".into()]).unwrap();
        assert_eq!(s.controller.cog_shift.ti, 20.0);
        assert_eq!(s.controller.cog_shift.kp, super::ControllerParams::default().cog_shift.kp);
        assert_eq!(s.controller.xy_table, super::ControllerParams::default().xy_table);
        let e = Scenario::from_toml_with("", &["controller.xy_table.kpp=1".into()]).unwrap_err().to_string();
        assert!(e.contains("controller.xy_table") && e.contains("kpp"), "{e}");
        let e = Scenario::from_toml_with("", &["controller.gyroscope.ti=-1".into()]).unwrap_err().to_string();
        assert!(e.contains("controller.gyroscope.ti"), "{e}");
        let e = Scenario::from_toml_with("", &["controller.kind=\"nope\"".into()]).unwrap_err().to_string();
        assert!(e.contains("controller.kind"), "{e}");
    }

    #[test]
    fn the_yaw_notch_replaces_the_first_order_decoupling_and_says_so() {
        // One decoupling at a time: the notch with the default 0.3 Hz corner is refused, naming the fix.
        let e =
            Scenario::from_toml_with("", &["controller.x_yaw_notch_frequency=0.387".into()]).unwrap_err().to_string();
        assert!(e.contains("controller.x_yaw_notch_frequency") && e.contains("x_yaw_decoupling_corner = 0"), "{e}");
        let s = Scenario::from_toml_with(
            "",
            &["controller.x_yaw_notch_frequency=0.387".into(), "controller.x_yaw_decoupling_corner=0".into()],
        )
        .unwrap();
        assert_eq!((s.controller.x_yaw_notch_frequency, s.controller.x_yaw_notch_damping), (0.387, 0.1));
        let e = Scenario::from_toml_with("", &["controller.x_yaw_notch_damping=0".into()]).unwrap_err().to_string();
        assert!(e.contains("controller.x_yaw_notch_damping"), "{e}");
    }
}
