//! Payload types of every topic. Units and frames are in each field's doc comment.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A vector `[x, y, z]`; unit and frame given by the field that holds it.
pub type Vec3 = [f64; 3];

// ------------------------------------------------------------------------------------------------
// Plant state
// ------------------------------------------------------------------------------------------------

/// Pose and velocity of one rigid body, in the global frame G.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BodyState {
    /// Position of the body's reference point (its COG; the crane tip for the crane) in G \[m\].
    pub position: Vec3,
    /// Orientation as Euler angles `[roll α, pitch β, yaw γ]` \[rad\], R = R3(γ)·R1(α)·R2(β) (eq. 5.5).
    pub euler: Vec3,
    /// Orientation as a unit quaternion `[w, x, y, z]` (body → G); the same rotation as `euler`.
    pub quaternion: [f64; 4],
    /// Linear velocity of the reference point in G [m/s].
    pub velocity: Vec3,
    /// Angular velocity in G [rad/s].
    pub angular_velocity: Vec3,
}

/// The five bodies of the 6-DOF model (MODEL.md §2), all in G.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bodies {
    /// Crane tip (equivalent mass/stiffness/damping), reference point at the tip.
    pub crane_tip: BodyState,
    /// Lower block with XY frame and gyroscopes, at its COG.
    pub lower_block: BodyState,
    /// Blade + yoke, at its COG.
    pub blade: BodyState,
    /// XY-table counterweight, at its COG (present in every configuration; fixed to the frame when unused).
    pub xy_counterweight: BodyState,
    /// COG-shifting counterweight, at its COG (fixed to the frame when unused).
    pub cog_counterweight: BodyState,
}

/// Position and velocity of the blade root (guide pin, y^b = −28.62 m from the COG) in G.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BladeRoot {
    /// Root position in G \[m\].
    pub position: Vec3,
    /// Root velocity in G [m/s].
    pub velocity: Vec3,
    /// Target (hub) position p_hub in G \[m\] (MODEL.md §2: (41.87, −28.62, 150.00)).
    pub target: Vec3,
    /// e₁ = p_hub − p_root in G \[m\].
    pub error: Vec3,
    /// Radial error e_rad = |p_root,xz − p_hub,xz| \[m\] (eq. 2.8).
    pub radial_error: f64,
    /// Axial error e_ax = |p_root,y − p_hub,y| \[m\] (eq. 2.9).
    pub axial_error: f64,
    /// Blade angle error e_∠ between (p_root − p_cog) and −y \[rad\] (eq. 2.11–2.12).
    pub angle_error: f64,
    /// Hub velocity ṗ_hub in G [m/s] when the hub moves (`[hub] source` other than `none`, issue #20); absent
    /// (not serialised) for the study's fixed hub, so a fixed-hub state encodes exactly as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_velocity: Option<Vec3>,
    /// Hub displacement p_hub − p_hub,0 from its nominal position (MODEL.md §2) in G \[m\] when the hub moves;
    /// absent for the fixed hub.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_displacement: Option<Vec3>,
}

/// State of one hydraulic cylinder (servo valve + inner loop, first order, MODEL.md §4).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CylinderState {
    /// Stroke (cylinder extension from its neutral position) \[m\].
    pub stroke: f64,
    /// Stroke reference after clamping to the stroke limit \[m\].
    pub reference: f64,
    /// Stroke rate [m/s].
    pub velocity: f64,
    /// Force the cylinder exerts \[N\] (positive extends). XY table: the blade-side cylinder.
    pub force: f64,
    /// XY table only: force of the counterweight-side cylinder on the same axis \[N\] (the CWH cylinders of
    /// eq. 4.48–4.50, which move the XY counterweight by −stroke). 0 for the COG-shift cylinder, whose `force`
    /// already drives its counterweight. The study's "max. effort XY table" is the most heavily loaded of the
    /// four (section 5.4.2, appendix F.4). Absent in recordings made before it: reads as 0.
    #[serde(default)]
    pub counterweight_force: f64,
    /// Mechanical power of the cylinder, F·v, averaged over the exchange interval \[W\] (eq. 2.13; positive:
    /// the actuator delivers energy). XY table: the blade-side cylinder. Recordings made before
    /// `counterweight_power` existed hold the axis's net power of both sides here, sampled at the exchange's
    /// last plant step.
    pub power: f64,
    /// XY table only: mechanical power of the counterweight-side cylinder on the same axis, F·v averaged over
    /// the exchange interval \[W\] (its force times its piston rate, which is −`velocity`). 0 for the COG-shift
    /// cylinder. The two sides are separate actuators that recover no energy from each other, so the axis
    /// draws |`power`| + |`counterweight_power`| ([`CylinderState::drawn_power`]). Absent in older
    /// recordings: reads as 0.
    #[serde(default)]
    pub counterweight_power: f64,
    /// True when the stroke or force limit is active this exchange.
    pub limited: bool,
}

impl CylinderState {
    /// Power the cylinder set of this axis draws, motoring and braking alike \[W\]: |`power`| +
    /// |`counterweight_power`|, eq. 2.13 per cylinder (the study's "mean power" of the XY table sums its
    /// cylinders this way: section 2.5.2, table 4.5).
    pub fn drawn_power(&self) -> f64 {
        self.power.abs() + self.counterweight_power.abs()
    }
}

/// State of the gyroscope pair (MODEL.md §4, eq. 4.64–4.65), precession about z^h.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GyroscopeState {
    /// Precession angle θ_gy \[rad\].
    pub angle: f64,
    /// Precession rate θ̇_gy [rad/s].
    pub rate: f64,
    /// Precession-rate reference after clamping [rad/s].
    pub rate_reference: f64,
    /// Gyroscopic moment about x^h, n·H_s·θ̇·cos θ [N m].
    pub moment: f64,
    /// Motor-gearbox torque on the precession axis [N m].
    pub motor_torque: f64,
    /// Motor power of the pair T·ω, averaged over the exchange interval \[W\].
    pub power: f64,
    /// Spin angular momentum of one wheel H_s [N m s] (0 after a spin-motor failure run-down).
    pub spin_momentum: f64,
}

/// A rotary motor-gearbox drive (power swivel, wind vanes), MODEL.md §4.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RotaryDriveState {
    /// Drive angle \[rad\] (swivel: UQC rotation about z^h; vanes: vane angle about z^h).
    pub angle: f64,
    /// Drive rate [rad/s].
    pub rate: f64,
    /// Reference after clamping: angle \[rad\] (vanes; the swivel with its default position loop) or rate
    /// [rad/s] (the swivel with `plant.power_swivel.inner_loop = "speed"`).
    pub reference: f64,
    /// Torque [N m].
    pub torque: f64,
    /// Power T·ω of the motor, averaged over the exchange interval \[W\].
    pub power: f64,
}

/// All actuators. Unused actuators of a configuration report zeros.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Actuators {
    /// XY-table cylinders `[x^h, y^h]`; stroke = table displacement u_h relative to the frame \[m\].
    pub xy_table: [CylinderState; 2],
    /// COG-shifting cylinder moving the second counterweight along y^h.
    pub cog_shift: CylinderState,
    /// Gyroscope pair.
    pub gyroscope: GyroscopeState,
    /// Power swivel (UQC rotation about z^h).
    pub power_swivel: RotaryDriveState,
    /// Wind vanes (two flat plates at r_v from the hook).
    pub wind_vanes: RotaryDriveState,
    /// Sum of |power| over all actuators, each XY cylinder counted on its own ([`CylinderState::drawn_power`]) \[W\].
    pub total_power: f64,
}

/// Line tensions \[N\] (tension-only springs, never negative).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Lines {
    /// Main hoist bundles `[+y side, −y side]` \[N\].
    pub main_hoist: [f64; 2],
    /// Tugger lines `[+y side, −y side]` \[N\].
    pub tuggers: [f64; 2],
}

/// Universal quick connector (UQC) between yoke and lower block.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Uqc {
    /// Moment transmitted by the UQC, in H `[x^h, y^h, z^h]` [N m].
    pub moment: Vec3,
    /// Slip limit about z^h, m_slip = r_slip·μ·M·g·√2 [N m] (eq. 2.4) with the mass M of
    /// `plant.uqc.slip_mass` (default: the mass hanging from the pin); the flags and the slip model use it.
    pub slip_limit: f64,
    /// The same with the study's M_tot, the whole suspended mass including the lower block [N m] (table 5.2's
    /// "allowable z moment"). 0 in recordings made before it existed.
    #[serde(default)]
    pub slip_limit_suspended: f64,
    /// Accumulated slip rotation about z^h \[rad\] (0 while locked).
    pub slip_angle: f64,
}

/// Status flags of the plant, for the KPIs, the report and the watchdog.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantFlags {
    /// Tugger `[+y, −y]` carries no tension.
    pub tugger_slack: [bool; 2],
    /// A main-hoist bundle carries no tension.
    pub hoist_slack: bool,
    /// |UQC moment about z| exceeds the slip limit.
    pub uqc_slip_exceeded: bool,
    /// The UQC is slipping (only with the slip fault model on).
    pub uqc_slipping: bool,
    /// A cylinder hit its stroke limit.
    pub stroke_limit: bool,
    /// A cylinder hit its force limit.
    pub force_limit: bool,
    /// |θ_gy| beyond the gyroscope saturation angle.
    pub gyro_saturated: bool,
    /// A command was out of the actuator limits and was clamped.
    pub command_clamped: bool,
    /// Watchdog safe state active (no valid command within the watchdog time), see docs/controller-contract.md.
    pub safe_state: bool,
    /// A physical fault of the scenario is active (tugger cut, stuck cylinder, spin-motor failure, ...).
    pub fault_active: bool,
    /// The sensor model reports a dropout this exchange (measurement held).
    pub sensor_dropout: bool,
}

/// What the sensors report to the controller (equals the truth when the sensor model is off).
/// Controllers should read this, not `bodies`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Measurement {
    /// Measured blade-root position in G \[m\].
    pub root_position: Vec3,
    /// Measured blade-root velocity in G [m/s].
    pub root_velocity: Vec3,
    /// Measured XY-table strokes `[x^h, y^h]` \[m\].
    pub xy_strokes: [f64; 2],
    /// Measured COG-shift cylinder stroke \[m\].
    pub cog_shift_stroke: f64,
    /// Measured gyroscope precession angle \[rad\].
    pub gyro_angle: f64,
    /// Measured gyroscope precession rate [rad/s].
    pub gyro_rate: f64,
    /// Measured blade yaw γ \[rad\].
    pub blade_yaw: f64,
    /// Measured blade yaw rate [rad/s].
    pub blade_yaw_rate: f64,
    /// Measured root-to-hub error e₁ = p_hub − p_root in G \[m\]: the relative measurement a controller tracking a
    /// moving hub needs (study ch. 7), with the root-position noise and the delay of `[sensors]` applied to it.
    /// Present only when the hub moves (`[hub] source` ≠ `none`); for the fixed hub use `root_position`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hub_error: Option<Vec3>,
    /// Measured hub velocity ṗ_hub in G [m/s] (root-velocity noise and the delay applied), for a
    /// feed-forward of the hub's motion. Present only when the hub moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hub_velocity: Option<Vec3>,
}

/// Topic `plant/state`: the plant after exchange `step`, published by sim-server.
///
/// ```json
/// {"schema_version":1,"seq":0,"step":0,"sim_time":0.0,"configuration":"hmc", "bodies":{...},
///  "blade_root":{...},"actuators":{...},"lines":{...},"uqc":{...},"flags":{...},"measurement":{...}}
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantState {
    /// Contract version, [`crate::SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Sequence number of this publisher on this topic.
    pub seq: u64,
    /// Exchange index k.
    pub step: u64,
    /// Simulation time t = k·Δt_exchange \[s\].
    pub sim_time: f64,
    /// Configuration name (`baseline`, `hmc`, `xy_table`, ...), see docs/scenario.md.
    pub configuration: String,
    /// Pose and velocity of every body, in G.
    pub bodies: Bodies,
    /// Blade root and its errors.
    pub blade_root: BladeRoot,
    /// Actuator states.
    pub actuators: Actuators,
    /// Line tensions.
    pub lines: Lines,
    /// UQC moment and slip limit.
    pub uqc: Uqc,
    /// Status flags.
    pub flags: PlantFlags,
    /// What the sensors report (what a controller should use).
    pub measurement: Measurement,
}

// ------------------------------------------------------------------------------------------------
// Wind
// ------------------------------------------------------------------------------------------------

/// Aerodynamic loads on the wind vanes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VaneLoads {
    /// Total force on both vanes in G \[N\].
    pub force: Vec3,
    /// Total moment of the vane loads about the lower-block COG, in G [N m].
    pub moment: Vec3,
}

/// Topic `wind/loads`: aerodynamic loads for plant state `step`, to be applied from step k to k+1.
///
/// ```json
/// {"schema_version":1,"seq":0,"step":0,"sim_time":0.0,"force":[1.2e4,0.0,-3.0e2],
///  "moment":[0.0,0.0,5.1e4],"vanes":null,"hub_wind":[15.0,0.0,0.0]}
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WindLoads {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// The plant-state step these loads were computed from (and apply to).
    pub step: u64,
    /// Simulation time of that step \[s\].
    pub sim_time: f64,
    /// Aerodynamic force on the blade, global axes G \[N\].
    pub force: Vec3,
    /// Aerodynamic moment on the blade about the blade+yoke COG, global axes G [N m].
    pub moment: Vec3,
    /// Loads on the wind vanes, when the configuration has them.
    pub vanes: Option<VaneLoads>,
    /// Undisturbed wind velocity at hub height (the blade COG's position) in G [m/s].
    pub hub_wind: Vec3,
}

/// Topic `wind/hub`: hub-height wind, for plots and feed-forward controllers.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HubWind {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Step.
    pub step: u64,
    /// Simulation time \[s\].
    pub sim_time: f64,
    /// Wind velocity at hub height in G [m/s].
    pub velocity: Vec3,
    /// Horizontal wind speed |(u, v)| [m/s].
    pub speed: f64,
}

// ------------------------------------------------------------------------------------------------
// Hub motion
// ------------------------------------------------------------------------------------------------

/// Topic `hub/motion`: where the turbine hub (the blade root's target) is, published by the hub-motion source
/// (wind-node with `[hub] source = "tower"` or `"file"`, or your own: a HIL rig's measured hub motion).
///
/// Frame: the study's inertial frame **G** (origin at mean sea level on the crane slew axis, z up, y along the
/// vessel heading, x along the boom's projection; MODEL.md §1). The hub's nominal position p_hub,0 is the
/// study's target (41.87, −28.62, 150.00) m (MODEL.md §2). The rotor axis of the turbine is taken along G x
/// (the blade hangs horizontal along y, in the rotor plane), so the tower's fore-aft motion is along x and
/// its side-side motion along y. SI units throughout.
///
/// Sample `step` holds the hub at t = `step` · Δt_exchange; sim-server uses it for plant state `step`.
///
/// ```json
/// {"schema_version":1,"seq":0,"step":0,"sim_time":0.0,"source":"tower","position":[41.87,-28.62,150.0],
///  "displacement":[0.0,0.0,0.0],"velocity":[0.0,0.0,0.0],"acceleration":[0.0,0.0,0.0]}
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HubMotion {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// The plant-state step this sample is for (t = step · Δt_exchange).
    pub step: u64,
    /// Simulation time of that step \[s\].
    pub sim_time: f64,
    /// What produced it: `tower` (the IEA 15 MW monopile tower model), `file` (a recorded trajectory) or the
    /// name of your own source (1..=128 characters).
    pub source: String,
    /// Hub centre p_hub in G \[m\] (= p_hub,0 + `displacement`).
    pub position: Vec3,
    /// Hub displacement p_hub − p_hub,0 in G \[m\].
    pub displacement: Vec3,
    /// Hub velocity ṗ_hub in G [m/s].
    pub velocity: Vec3,
    /// Hub acceleration p̈_hub in G [m/s²].
    pub acceleration: Vec3,
}

// ------------------------------------------------------------------------------------------------
// Commands
// ------------------------------------------------------------------------------------------------

/// Topic `controller/command`: actuator references answering plant state `step`.
///
/// The plant clamps every reference to the actuator limits of the scenario and flags it
/// (`flags.command_clamped`); non-finite values reject the whole message.
///
/// ```json
/// {"schema_version":1,"seq":0,"step":0,"controller_id":"hmc-pid","xy_table":[0.01,-0.002],
///  "gyro_rate":0.0,"cog_shift":0.0,"power_swivel_rate":0.0,"wind_vane_angle":0.0}
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Command {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// The plant-state step this command answers.
    pub step: u64,
    /// Identity of the controller (see docs/controller-contract.md).
    pub controller_id: String,
    /// XY-table cylinder stroke references `[x^h, y^h]` \[m\].
    pub xy_table: [f64; 2],
    /// Gyroscope precession-rate reference [rad/s].
    pub gyro_rate: f64,
    /// COG-shifting counterweight position reference along y^h \[m\].
    pub cog_shift: f64,
    /// Power-swivel rate reference about z^h [rad/s] (read when `plant.power_swivel.inner_loop = "speed"`).
    pub power_swivel_rate: f64,
    /// Wind-vane angle reference about z^h \[rad\].
    pub wind_vane_angle: f64,
    /// Power-swivel motor angle reference θ_m^ref about z^h \[rad\] (read when `plant.power_swivel.inner_loop =
    /// "position"`, the default: the study's position loop, eq. 3.23, table B.3). Optional (0 when absent).
    #[serde(default)]
    pub power_swivel_angle: f64,
}

// ------------------------------------------------------------------------------------------------
// Clock, status, heartbeat, control
// ------------------------------------------------------------------------------------------------

/// Pacing mode of sim-server.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Pacing {
    /// Publish state k, wait for wind loads k and command k, then advance; as fast as possible.
    #[default]
    Lockstep,
    /// Paced to the wall clock, zero-order hold of the latest inputs, never blocking.
    RealTime,
}

/// Life cycle of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Waiting for a start request (or for the nodes).
    #[default]
    Idle,
    /// Stepping.
    Running,
    /// Paused by a control request.
    Paused,
    /// Reached the scenario duration.
    Finished,
    /// Stopped by a control request.
    Stopped,
    /// Stopped by an error (see `Status::error`).
    Failed,
}

/// Topic `sim/clock`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Clock {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Step.
    pub step: u64,
    /// Simulation time \[s\].
    pub sim_time: f64,
    /// Wall time since the run started \[s\].
    pub wall_time: f64,
    /// Achieved real-time factor sim time / wall time since start [-].
    pub real_time_factor: f64,
}

/// Counters of one input topic of a node. Every received message is counted exactly once as accepted,
/// rejected (by reason) or stale: `received = accepted + Σ rejected + stale`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InputCounters {
    /// Topic key, relative to the run prefix.
    pub topic: String,
    /// Messages received (= accepted + Σ rejected + stale).
    pub received: u64,
    /// Messages accepted: valid and used (sim-server: the answer to the expected step, or a late one).
    pub accepted: u64,
    /// Rejected messages by reason tag (see [`crate::RejectReason`]), `wrong_step` included.
    pub rejected: std::collections::BTreeMap<String, u64>,
    /// Of the accepted: arrived after the exchange they answer had been advanced (real time) \[count\].
    pub late: u64,
    /// Exchanges with no fresh message (zero-order hold used) \[count\]; not a count of messages.
    pub missing: u64,
    /// Valid messages not used: a step from the past, a second answer to a step, or one that arrived while
    /// the run was not stepping \[count\].
    pub stale: u64,
}

/// Timing figures of sim-server.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Step-start jitter, median \[µs\] (real time).
    pub jitter_p50_us: f64,
    /// Step-start jitter, 99th percentile \[µs\].
    pub jitter_p99_us: f64,
    /// Step-start jitter, maximum \[µs\].
    pub jitter_max_us: f64,
    /// Real-time lag: wall time behind schedule \[s\].
    pub lag_s: f64,
    /// Exchanges that started after the next one was due \[count\].
    pub overruns: u64,
    /// Exchanges per second of wall time since start.
    pub exchanges_per_s: f64,
    /// Mean wall time per exchange spent in the plant step \[µs\].
    pub plant_step_us: f64,
    /// Largest real-time lag seen since start \[s\] (real time).
    #[serde(default)]
    pub lag_max_s: f64,
    /// State→command round trip, median \[µs\]: from publishing `plant/state` k to receiving the
    /// `controller/command` answering k, measured in sim-server (real time and lockstep).
    #[serde(default)]
    pub command_latency_p50_us: f64,
    /// State→command round trip, 99th percentile \[µs\].
    #[serde(default)]
    pub command_latency_p99_us: f64,
    /// State→command round trip, maximum \[µs\].
    #[serde(default)]
    pub command_latency_max_us: f64,
}

/// Topic `sim/status`: what the server is doing, and what it rejected.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Status {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Run id.
    pub run_id: String,
    /// Pacing mode.
    pub pacing: Pacing,
    /// Run state.
    pub state: RunState,
    /// Current step.
    pub step: u64,
    /// Current simulation time \[s\].
    pub sim_time: f64,
    /// Scenario duration \[s\].
    pub duration: f64,
    /// Requested real-time factor (real time only) [-].
    pub real_time_factor: f64,
    /// Watchdog safe state active.
    pub safe_state: bool,
    /// Nodes whose liveliness token is present.
    pub nodes_alive: Vec<String>,
    /// Per-input-topic counters.
    pub inputs: Vec<InputCounters>,
    /// Timing figures.
    pub timing: Timing,
    /// Error that stopped the run, if any (names the node and the step).
    pub error: Option<String>,
}

/// Topic `heartbeat/<node>`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Heartbeat {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Node name.
    pub node: String,
    /// Seconds since the node started (wall clock) \[s\].
    pub uptime: f64,
}

/// `NodeStatus.seq` of the status a node publishes as it closes (the recorder waits for it; a jump to it is
/// not a gap).
pub const FINAL_STATUS_SEQ: u64 = u64::MAX;

/// Topic `node/<name>/status`: counters of any node (wind-node, controller-node, recorder, bridge).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NodeStatus {
    /// Contract version.
    pub schema_version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Node name.
    pub node: String,
    /// Messages published by this node, per topic (relative key → count).
    pub published: std::collections::BTreeMap<String, u64>,
    /// Input counters per topic.
    pub inputs: Vec<InputCounters>,
    /// Free-form state (e.g. `running`, `finished`).
    pub state: String,
    /// Last error, if any.
    pub error: Option<String>,
    /// Faults the node counted, by name (e.g. the controller-node's `fmu_overrun`, `fmu_step_discarded`;
    /// docs/fmi.md); absent when none.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub faults: std::collections::BTreeMap<String, u64>,
}

/// Query payload of `sim/control`: `{"request": "<verb>"}` and nothing else (an extra field is rejected as
/// `wrong_schema`, so `{"request":"stop","now":true}` never stops a run by accident).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "request", rename_all = "snake_case", deny_unknown_fields, try_from = "ControlRequestWire")]
pub enum ControlRequest {
    /// Start stepping (a server started with `--wait-start`).
    Start,
    /// Pause stepping.
    Pause,
    /// Resume after a pause.
    Resume,
    /// Stop the run (the server exits after closing).
    Stop,
    /// Reset to the initial equilibrium state, step 0, and stay paused.
    Reset,
    /// Return the scenario in force (as JSON).
    GetScenario,
    /// Return the current status.
    GetStatus,
}

/// The wire form of [`ControlRequest`], decoded strictly: serde does not apply `deny_unknown_fields` to the
/// unit variants of an internally tagged enum, so the request is read through this struct.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ControlRequestWire {
    request: String,
}

impl TryFrom<ControlRequestWire> for ControlRequest {
    type Error = String;
    fn try_from(w: ControlRequestWire) -> Result<Self, String> {
        Ok(match w.request.as_str() {
            "start" => Self::Start,
            "pause" => Self::Pause,
            "resume" => Self::Resume,
            "stop" => Self::Stop,
            "reset" => Self::Reset,
            "get_scenario" => Self::GetScenario,
            "get_status" => Self::GetStatus,
            other => {
                return Err(format!(
                    "unknown request `{other}`, expected one of start, pause, resume, stop, reset, get_scenario, get_status"
                ))
            }
        })
    }
}

/// Reply of `sim/control`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlReply {
    /// Contract version.
    pub schema_version: u32,
    /// True when the request was carried out.
    pub ok: bool,
    /// What happened, or why not.
    pub message: String,
    /// Status after the request.
    pub status: Option<Status>,
    /// The scenario, for `get_scenario`.
    pub scenario: Option<serde_json::Value>,
}
