//! `[plant]`: configuration, bodies, couplings and actuators of the 6-DOF single-blade installation system.
//!
//! Every default is the study's value (M.J. van der Bend 2023, appendix E, tables E.1–E.3, sections 3.3,
//! 4.1.3) as collected in MODEL.md §2–4; the doc comment of each field names unit, frame and source.
//! Frames: G global (z up, x along the boom's projection), H hook (lower block), B blade, C crane tip.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// Which actuation method(s) the plant has (study section 2.4, table E.2 columns).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Configuration {
    /// No actuation method, UQC locked (table E.2 "Baseline").
    Baseline,
    /// Combined HMC: XY table with counterweight + gyroscopes + COG shifting with a second counterweight (chapter 5).
    #[default]
    Hmc,
    /// AM1: XY table with counterweight moved by −u_h (section 2.4.1).
    XyTable,
    /// AM2: power swivel, UQC rotation about z^h by a motor-gearbox (section 2.4.2).
    PowerSwivel,
    /// AM3: two wind vanes turned by a motor-gearbox (section 2.4.3).
    WindVanes,
    /// AM4: two counter-rotating gyroscopes precessing about z^h (section 2.4.4).
    Gyroscopes,
    /// AM5(A): COG shifting by moving the blade itself along y^h relative to the lower block (section 2.4.5).
    CogShift,
    /// AM5.B: COG shifting by moving a counterweight along y^h (section 2.4.5).
    CogShiftCounterweight,
}

impl Configuration {
    /// All configurations, in table E.2 order.
    pub const ALL: [Configuration; 8] = [
        Self::Baseline,
        Self::XyTable,
        Self::PowerSwivel,
        Self::WindVanes,
        Self::Gyroscopes,
        Self::CogShift,
        Self::CogShiftCounterweight,
        Self::Hmc,
    ];

    /// The snake_case name used in scenarios and in `PlantState.configuration`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Hmc => "hmc",
            Self::XyTable => "xy_table",
            Self::PowerSwivel => "power_swivel",
            Self::WindVanes => "wind_vanes",
            Self::Gyroscopes => "gyroscopes",
            Self::CogShift => "cog_shift",
            Self::CogShiftCounterweight => "cog_shift_counterweight",
        }
    }
    /// Has the XY table (cylinders between lower block and yoke, counterweight moved by −u_h).
    pub fn has_xy_table(&self) -> bool {
        matches!(self, Self::XyTable | Self::Hmc)
    }
    /// Has gyroscopes.
    pub fn has_gyroscopes(&self) -> bool {
        matches!(self, Self::Gyroscopes | Self::Hmc)
    }
    /// Has a COG-shifting cylinder (moving the blade itself or a counterweight along y^h).
    pub fn has_cog_shift(&self) -> bool {
        matches!(self, Self::CogShift | Self::CogShiftCounterweight | Self::Hmc)
    }
    /// Has the power swivel.
    pub fn has_power_swivel(&self) -> bool {
        matches!(self, Self::PowerSwivel)
    }
    /// Has wind vanes.
    pub fn has_wind_vanes(&self) -> bool {
        matches!(self, Self::WindVanes)
    }
}

/// Mass properties of one configuration (one column of table E.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassSet {
    /// Blade + yoke mass M_b \[kg\] (table E.2; includes vanes/gyroscopes where the study put them on the yoke).
    pub blade_mass: f64,
    /// Blade + yoke inertia about its COG, B axes `[I_x, I_y, I_z]` [kg m²] (table E.2).
    pub blade_inertia: [f64; 3],
    /// Lower block (+ XY frame, gyroscopes, COG-shift rail) mass M_h \[kg\] (table E.2).
    pub lower_block_mass: f64,
    /// Lower block inertia about its COG, H axes [kg m²] (table E.2).
    pub lower_block_inertia: [f64; 3],
    /// XY-table counterweight mass M_cw \[kg\] (table E.2; 0 = no such body).
    pub xy_counterweight_mass: f64,
    /// COG-shifting counterweight mass \[kg\] (table E.2 M_cw.2 for HMC; for AM5.B the study lists its 125 t
    /// under M_cw, here it is the COG counterweight because it is the one shifted along y^h). 0 = no such body.
    pub cog_counterweight_mass: f64,
    /// Main hoist length L_mh between crane tip and lower-block COG \[m\] (table E.2).
    pub hoist_length: f64,
}

impl MassSet {
    fn new(mb: f64, ib: [f64; 3], mh: f64, ih: [f64; 3], mcw: f64, mcw2: f64, l: f64) -> Self {
        Self {
            blade_mass: mb,
            blade_inertia: ib,
            lower_block_mass: mh,
            lower_block_inertia: ih,
            xy_counterweight_mass: mcw,
            cog_counterweight_mass: mcw2,
            hoist_length: l,
        }
    }

    fn validate(&self, key: &str) -> Result<(), ScenarioError> {
        check_range(&format!("{key}.blade_mass"), self.blade_mass, 1.0, 1e7)?;
        check_range(&format!("{key}.lower_block_mass"), self.lower_block_mass, 1.0, 1e7)?;
        check_range(&format!("{key}.xy_counterweight_mass"), self.xy_counterweight_mass, 0.0, 1e7)?;
        check_range(&format!("{key}.cog_counterweight_mass"), self.cog_counterweight_mass, 0.0, 1e7)?;
        check_range(&format!("{key}.hoist_length"), self.hoist_length, 3.0, 150.0)?;
        for i in 0..3 {
            check_range(&format!("{key}.blade_inertia[{i}]"), self.blade_inertia[i], 1.0, 1e11)?;
            check_range(&format!("{key}.lower_block_inertia[{i}]"), self.lower_block_inertia[i], 1.0, 1e11)?;
        }
        Ok(())
    }
}

/// Table E.2: mass properties per configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MassTable {
    /// Baseline column.
    pub baseline: MassSet,
    /// AM1 column (XY table).
    pub xy_table: MassSet,
    /// AM2 column (power swivel).
    pub power_swivel: MassSet,
    /// AM3 column (wind vanes).
    pub wind_vanes: MassSet,
    /// AM4 column (gyroscopes).
    pub gyroscopes: MassSet,
    /// AM5 column (COG shifting, blade moved).
    pub cog_shift: MassSet,
    /// AM5.B column (COG shifting with counterweight).
    pub cog_shift_counterweight: MassSet,
    /// HMC column.
    pub hmc: MassSet,
}

impl Default for MassTable {
    fn default() -> Self {
        // Table E.2 (tonnes → kg, ×1e7 / ×1e6 factors applied).
        let ib = [4.68e7, 5.18e5, 4.68e7];
        let ih0 = [1.27e6, 0.126e6, 1.3e6];
        let ih1 = [2.55e6, 1.40e6, 2.02e6];
        Self {
            baseline: MassSet::new(114e3, ib, 147e3, ih0, 0.0, 0.0, 38.34),
            xy_table: MassSet::new(114e3, ib, 234e3, ih1, 125e3, 0.0, 33.89),
            power_swivel: MassSet::new(114e3, ib, 147e3, ih0, 0.0, 0.0, 38.34),
            wind_vanes: MassSet::new(149e3, [6.08e7, 5.18e5, 6.07e7], 147e3, ih0, 0.0, 0.0, 38.34),
            gyroscopes: MassSet::new(203e3, [5.41e7, 5.18e5, 5.40e7], 147e3, ih0, 0.0, 0.0, 38.34),
            cog_shift: MassSet::new(114e3, ib, 191e3, ih1, 0.0, 0.0, 33.89),
            cog_shift_counterweight: MassSet::new(114e3, ib, 234e3, ih1, 0.0, 125e3, 33.89),
            hmc: MassSet::new(114e3, ib, 323e3, [9.71e6, 1.33e6, 9.20e6], 125e3, 100e3, 33.89),
        }
    }
}

impl MassTable {
    /// The column of configuration `c`.
    pub fn get(&self, c: Configuration) -> &MassSet {
        match c {
            Configuration::Baseline => &self.baseline,
            Configuration::XyTable => &self.xy_table,
            Configuration::PowerSwivel => &self.power_swivel,
            Configuration::WindVanes => &self.wind_vanes,
            Configuration::Gyroscopes => &self.gyroscopes,
            Configuration::CogShift => &self.cog_shift,
            Configuration::CogShiftCounterweight => &self.cog_shift_counterweight,
            Configuration::Hmc => &self.hmc,
        }
    }
}

/// Which of the study's geometries sets the lower-block position, hence L_mh and L_cog, of a configuration
/// (issue #13, item 2; docs/plant.md "Decisions").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GeometryReading {
    /// As the study ran: table E.3's positions (the 6-DOF simulator's, L_mh = 33.89 m, L_cog = 9.45 m) for every
    /// configuration in 6 DOF; table E.2's per-configuration L_mh in the planar (3-DOF) models of chapter 4.
    #[default]
    Study,
    /// Table E.3 for every configuration: lower block at `geometry.lower_block`.
    TableE3,
    /// Table E.2 for every configuration: lower block `masses.<configuration>.hoist_length` below the crane tip
    /// (38.34 m without the XY frame, L_cog = 5.0 m, as table C.1's k_l and k_g imply).
    TableE2,
}

/// Geometry: initial positions (table E.3) and mounting points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Geometry {
    /// Crane tip (centre) nominal position in G \[m\] (table E.3: (41.87, 0, 193.34)).
    pub crane_tip: [f64; 3],
    /// Blade+yoke COG nominal position in G \[m\] (table E.3: (41.87, 0, 150.00), hub height).
    /// **(choice)** The blade COG is at hub height in every configuration; the lower block sits L_mh below the
    /// crane tip, so the LB–yoke offset is L_cog = 193.34 − L_mh − 150 (9.45 m for L_mh = 33.89 m as in
    /// table E.1; 5.0 m for the 38.34 m hoist of the configurations without XY frame).
    pub blade_cog: [f64; 3],
    /// Lower-block COG nominal position in G \[m\] (table E.3: (41.87, 0, 159.45), so L_mh = 33.89 m and
    /// L_cog = 9.45 m as table E.1 lists). Used by the `table_e3` reading (`reading`).
    pub lower_block: [f64; 3],
    /// Which table sets the lower-block position of each configuration (issue #13 item 2).
    pub reading: GeometryReading,
    /// Blade root (guide pin) in B \[m\] (MODEL.md §2: y^b = −28.62 m; root target p_hub = (41.87, −28.62, 150)).
    pub blade_root: [f64; 3],
    /// Blade tip in B \[m\] (117.18 m blade: y^b = +88.56 m).
    pub blade_tip: [f64; 3],
    /// Lower block width W_lb \[m\] (table E.1); hoist and tugger mountings at ±W_lb/2 along y^h.
    pub lower_block_width: f64,
    /// Height of the main-hoist mounting above the LB COG along z^h \[m\] (table E.3: (0, ±5, 2)^h).
    pub hoist_mount_height: f64,
    /// XY counterweight COG below the LB COG along −z^h \[m\] (table E.3: 159.45 − 154.73).
    pub xy_counterweight_drop: f64,
    /// COG counterweight COG below the LB COG along −z^h \[m\], HMC (table E.3: 159.45 − 157.09).
    pub cog_counterweight_drop: f64,
    /// AM5.B (`cog_shift_counterweight`): its counterweight COG below the LB COG as a fraction of L_cog [-]
    /// (appendix F.3: "for the situation with a counterweight, it is given as L_cog/2", figure D.12).
    pub cog_shift_counterweight_drop_fraction: f64,
    /// Density of the counterweights, modelled as solid cubes for their (small) inertia [kg/m³] (choice: steel).
    pub counterweight_density: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Self {
            crane_tip: [41.87, 0.0, 193.34],
            blade_cog: [41.87, 0.0, 150.0],
            lower_block: [41.87, 0.0, 159.45],
            reading: GeometryReading::Study,
            blade_root: [0.0, -28.62, 0.0],
            blade_tip: [0.0, 88.56, 0.0],
            lower_block_width: 10.0,
            hoist_mount_height: 2.0,
            xy_counterweight_drop: 4.72,
            cog_counterweight_drop: 2.36,
            cog_shift_counterweight_drop_fraction: 0.5,
            counterweight_density: 7850.0,
        }
    }
}

/// Crane tip equivalent model (eq. 4.15, table E.3), about the initial tip pose, G axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CraneParams {
    /// Equivalent mass `[m_x, m_y, m_z, I_x, I_y, I_z]` [kg, kg m²] (M_c, table E.3).
    pub mass: [f64; 6],
    /// Stiffness K_c [N/m, N m/rad] (eq. 4.15, table E.3).
    pub stiffness: [f64; 6],
    /// Damping D_c [N s/m, N m s/rad] (eq. 4.15, table E.3).
    pub damping: [f64; 6],
}

impl Default for CraneParams {
    fn default() -> Self {
        Self {
            mass: [3.65e5, 2.86e5, 5.88e6, 1.06e9, 6.92e7, 9.10e6],
            stiffness: [2.00e7, 3.00e6, 5.70e7, 1.01e10, 3.70e9, 1.65e8],
            damping: [2.70e5, 4.00e4, 1.83e6, 1.31e8, 2.02e7, 1.55e6],
        }
    }
}

/// Main hoist: two 6-fall bundles, tension-only springs (eq. 4.19–4.28).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct HoistParams {
    /// Axial stiffness of one bundle k_mh [N/m] at `reference_length` (table E.1). Eq. 3.62,
    /// k_mh = N_falls·k_ax/L_mh, scales it to each configuration's hoist length: k = stiffness·L_ref/L_mh.
    pub stiffness: f64,
    /// Hoist length at which `stiffness` holds \[m\] (33.89 m: table C.1's k_l = W_lb²·k_mh/2 gives k_mh =
    /// 8.04e6 N/m in its 33.89 m column and 7.12e6 N/m in its 38.34 m column).
    pub reference_length: f64,
    /// Axial damping of one bundle c_mh [N s/m] (table E.1; the study gives no length dependence).
    pub damping: f64,
}

impl Default for HoistParams {
    fn default() -> Self {
        Self { stiffness: 8.05e6, reference_length: 33.89, damping: 2.23e5 }
    }
}

/// Tugger lines: two horizontal tension-only lines from the boom to the LB (eq. 4.29–4.35).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TuggerParams {
    /// Tugger lines present (false for the "without tuggers" verification case VC1, appendix D).
    pub enabled: bool,
    /// Axial stiffness of one line k_t [N/m] (table E.1).
    pub stiffness: f64,
    /// Axial damping of one line c_t [N s/m] (table E.1).
    pub damping: f64,
    /// Static pretension of each line at the start F_pre \[N\] (section 2.2.3: 40 kN; the winch then holds
    /// the length, so the tension varies). 0 = lines just taut.
    pub pretension: f64,
    /// x of the crane-side mounting in G \[m\] at table E.3's geometry (33.42 at the LB height 159.45 m); its
    /// height follows the LB COG (horizontal line). The mounting is on the boom: for another hoist length
    /// it moves along the boom line from the hinge to the tip, x = x_hinge + φ_t·(x_tip − x_hinge), with
    /// x_hinge back-computed from this value and φ_t of table E.3 (eq. 4.29–4.30).
    pub crane_mount_x: f64,
    /// Width between the two crane-side mountings W_c \[m\] (table E.1: 10; sensitivity S5: 20).
    pub crane_width: f64,
    /// Crane height above the hinge H_c \[m\] (table E.1), for φ_t (eq. 4.29).
    pub crane_height: f64,
    /// Pedestal height H_pd \[m\] (table E.1), for φ_t (eq. 4.29).
    pub pedestal_height: f64,
}

impl Default for TuggerParams {
    fn default() -> Self {
        Self {
            enabled: true,
            stiffness: 4.737e5,
            damping: 2.22e4,
            pretension: 40e3,
            crane_mount_x: 33.42,
            crane_width: 10.0,
            crane_height: 168.34,
            pedestal_height: 32.5,
        }
    }
}

/// The frame in which the lower-block ↔ yoke/counterweight joints form their relative position (issue #13,
/// item 1; docs/plant.md "Decisions").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DeflectionFrame {
    /// The hanging body's own frame, δ^b = R(θ_b)ᵀ(η_b − η_h) (eq. 4.39, 4.48 as printed): the rest offset is
    /// fixed in the body, so a relative rotation swings its COG about the lower-block COG.
    #[default]
    Body,
    /// The hook frame, δ^h = R(θ_h)ᵀ(o_b − o_h) (what the sentence before eq. 4.39 says, "hook-fixed"; the
    /// code's form before issue #13): a relative rotation pivots about the body's own COG.
    Hook,
}

/// The mass the UQC slip limit (eq. 2.4) counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SlipMass {
    /// The mass hanging from the pin: suspended mass less the lower block above it (physically right).
    #[default]
    BelowPin,
    /// The whole suspended mass M_tot, as the study's table 5.2 (116 kN m at 261 t, 295 kN m at 663 t).
    Suspended,
}

/// Universal quick connector between yoke and lower block (eq. 4.37–4.44, 2.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct UqcParams {
    /// Stiffness k_uqc in all six DOF [N/m, N m/rad] (table E.1).
    pub stiffness: f64,
    /// Damping c_uqc in all six DOF [N s/m, N m s/rad] (table E.1).
    pub damping: f64,
    /// Friction coefficient of the slip coupling μ [-] (eq. 2.4, MODEL.md §7).
    pub friction: f64,
    /// Effective slip radius r_slip \[m\] (back-computed from table 5.2, MODEL.md §7).
    pub slip_radius: f64,
    /// Which mass the slip limit of eq. 2.4 counts (issue #13 item 7): `below_pin` (default, what the pin's
    /// friction carries: the suspended mass less `lower_block_mass_above_pin`) or `suspended` (the study's
    /// M_tot, with the lower block). Both are published (`uqc.slip_limit`, `uqc.slip_limit_suspended`).
    pub slip_mass: SlipMass,
    /// Mass of the lower block proper, which hangs from the hoist above the UQC pin \[kg\] (table E.2's
    /// baseline M_h = 147 t; the other columns add the XY frame, gyroscopes and rails, which hang below it).
    pub lower_block_mass_above_pin: f64,
    /// Frame of the relative position of every lower-block joint (UQC, XY table, COG rail, counterweights):
    /// `body` (eq. 4.39, default) or `hook`.
    pub deflection_frame: DeflectionFrame,
}

impl Default for UqcParams {
    fn default() -> Self {
        Self {
            stiffness: 5e8,
            damping: 5e8,
            friction: 0.1,
            slip_radius: 0.32,
            slip_mass: SlipMass::BelowPin,
            lower_block_mass_above_pin: 147e3,
            deflection_frame: DeflectionFrame::Body,
        }
    }
}

/// One set of hydraulic cylinders (servo valve + inner loop, section 3.3.1, eq. 4.45–4.50).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CylinderParams {
    /// Cylinder (oil column) stiffness k_h [N/m] (table E.1).
    pub stiffness: f64,
    /// Cylinder damping c_h [N s/m] (table E.1).
    pub damping: f64,
    /// Servo-valve + inner-loop bandwidth \[Hz\]; first order d/d_ref = 1/(τs+1), τ = 1/(2π f) (section 3.3.1).
    pub bandwidth: f64,
    /// Stroke limit ±d_max about neutral \[m\] (table 2.6: 0.5 m for the XY table).
    pub stroke_limit: f64,
    /// Force limit ±F_max \[N\] (section 3.3.1: 100 kN). Above it the relief valve lets the piston yield.
    pub force_limit: f64,
    /// **(reading)** The damper c_h acts on the relative rate less the piston rate, c_h(δ̇ − u̇_h), as a servo
    /// cylinder's oil column behind the piston does, instead of eq. 4.45's c_h δ̇ (false, as printed). The 1-DOF
    /// audit (docs/controller-design.md §6.2, table 3.5 reading h) reproduces table 3.5's margins only with it.
    #[serde(default)]
    pub piston_rate_damping: bool,
}

impl CylinderParams {
    fn validate(&self, key: &str) -> Result<(), ScenarioError> {
        check_range(&format!("{key}.stiffness"), self.stiffness, 1e3, 1e10)?;
        check_range(&format!("{key}.damping"), self.damping, 0.0, 1e10)?;
        check_range(&format!("{key}.bandwidth"), self.bandwidth, 0.01, 100.0)?;
        check_range(&format!("{key}.stroke_limit"), self.stroke_limit, 1e-3, 20.0)?;
        check_range(&format!("{key}.force_limit"), self.force_limit, 1.0, 1e9)?;
        Ok(())
    }
}

fn xy_cylinders() -> CylinderParams {
    CylinderParams {
        stiffness: 1.506e7,
        damping: 3.93e5,
        bandwidth: 5.0,
        stroke_limit: 0.5,
        force_limit: 100e3,
        piston_rate_damping: false,
    }
}

fn cog_cylinder() -> CylinderParams {
    // (choice) Same cylinder technology as the XY table (table E.1); stroke ±4 m, ours: the study gives no
    // design value for the COG-shift rail and its simulation had no stops. Table 5.2's 3.43 m is a range
    // (eq. 4.70), not an offset (docs/plant.md, "The COG rail's end stop").
    CylinderParams {
        stiffness: 1.506e7,
        damping: 3.93e5,
        bandwidth: 5.0,
        stroke_limit: 4.0,
        force_limit: 100e3,
        piston_rate_damping: false,
    }
}

/// Gyroscope pair (section 2.4.4, 3.3.2, eq. 4.64–4.65, tables B.2, E.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GyroParams {
    /// Number of gyroscopes n [-] (counter-rotating pair).
    pub count: u32,
    /// Spin inertia of one wheel I_s [kg m²] (table 2.7 disc: 14.8e3).
    pub spin_inertia: f64,
    /// Spin speed ω_s [rad/s]. **(choice)** 400 rad/s so that H_s = I_s·ω_s = 5.92e6 N m s (table E.1), the
    /// value the study simulated with (table 2.7's 400 rpm would give only 6.2e5).
    pub spin_speed: f64,
    /// Inertia of one gyroscope about its precession axis I_gy [kg m²] (table E.1).
    pub precession_inertia: f64,
    /// Gearbox inertia J_gb [kg m²] (table E.1).
    pub gearbox_inertia: f64,
    /// Gearbox stiffness k_gb [N m/rad] (table E.1).
    pub gearbox_stiffness: f64,
    /// Gearbox damping c_gb,gy [N m s/rad] (table E.1).
    pub gearbox_damping: f64,
    /// Motor speed-loop time constant τ \[s\] (table B.2: 0.098 s).
    pub speed_loop_time_constant: f64,
    /// Precession-rate reference limit [rad/s] (choice: 1 rad/s ≈ 57°/s, above what the study's runs used).
    pub rate_limit: f64,
    /// Precession angle beyond which `flags.gyro_saturated` is raised \[rad\] (choice: 85°; the moment
    /// n·H_s·θ̇·cos θ itself falls to 0 at 90° — that saturation is physical and always on).
    pub saturation_angle: f64,
    /// Include the moment of the pair's net angular momentum when the body carrying it rotates (issue #13
    /// item 6): the precessed pair holds h = 2·H_s·sin θ along x, and a body rate ω adds −ω × h (a pitch
    /// moment n·H_s·sin θ·ω_z, a yaw moment −n·H_s·sin θ·ω_y; ≈ 58 kN m at 78° and 0.005 rad/s). Physics that
    /// neither the study nor eq. 4.65 has; on by default, `false` gives the study's model.
    pub body_rotation_moment: bool,
    /// The moment follows the precession angle, n·H_s·θ̇·cos θ (eq. 4.65), and falls to 0 at 90°: real and on
    /// by default. `false` reproduces the study's idealised gyroscope run of section 4.4.4 / table 4.6
    /// ("neglecting the saturation dynamics", eq. 4.72: n·H_s·θ̇ at any angle; then no −ω × h either).
    pub saturation: bool,
    /// The gimbal feels the gyroscopic reaction of the carrying body's roll rate, −H_s·ω_x·cos θ per wheel,
    /// which the gearbox must hold (the counterpart of eq. 4.65's moment: without it the pair's moment on the
    /// body does work n·H_s·θ̇·cos θ·ω_x that no motor supplies). On by default; `false` is eq. 4.64 as
    /// printed, whose gearbox torque is only (I_gy + J_gb)·θ̈ and the damper's: table 5.2's 1.41 kN m "max.
    /// effort gyroscopes" against 38 kN m with it (docs/plant.md, "Actuator effort").
    pub gimbal_reaction: bool,
}

impl Default for GyroParams {
    fn default() -> Self {
        Self {
            count: 2,
            spin_inertia: 14.8e3,
            spin_speed: 400.0,
            precession_inertia: 1.10e4,
            gearbox_inertia: 5.4e3,
            gearbox_stiffness: 1.63e7,
            gearbox_damping: 5.16e4,
            speed_loop_time_constant: 0.098,
            rate_limit: 1.0,
            saturation_angle: 85f64.to_radians(),
            body_rotation_moment: true,
            saturation: true,
            gimbal_reaction: true,
        }
    }
}

impl GyroParams {
    /// Spin momentum of one wheel H_s = I_s·ω_s [N m s] (table E.1: 5.92e6).
    pub fn spin_momentum(&self) -> f64 {
        self.spin_inertia * self.spin_speed
    }

    /// Spin momentum of the set n·H_s [N m s]: the moment per unit precession rate at θ = 0 (eq. 4.65).
    pub fn pair_momentum(&self) -> f64 {
        self.count as f64 * self.spin_momentum()
    }
}

/// What a motor-gearbox drive's inner loop follows (`plant.power_swivel.inner_loop`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DriveLoop {
    /// Position loop θ_m/θ_m^ref = 1/(τ s + 1) (eq. 3.23; appendix B.2: a P position loop around the motor
    /// speed loop, whose closed-loop step response gives table B.3's τ = 39.6 s for the swivel and 0.896 s for
    /// the vanes). The swivel then follows `Command.power_swivel_angle` \[rad\].
    #[default]
    Position,
    /// Speed loop θ̇_m/θ̇_m^ref = 1/(τ s + 1), θ_m integrated (the gyroscopes' form, eq. 3.23 on the rate);
    /// the swivel follows `Command.power_swivel_rate` [rad/s]. Earlier versions' only reading of the swivel.
    Speed,
}

/// A motor-gearbox drive (power swivel, wind vanes): section 3.3.2, tables 3.2, B.2, B.3, E.1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DriveParams {
    /// Inner loop: `position` (the study's, eq. 3.23 / table B.3) or `speed`. The vanes have a position
    /// loop only.
    #[serde(default)]
    pub inner_loop: DriveLoop,
    /// Gearbox stiffness k_gb [N m/rad] (table E.1).
    pub gearbox_stiffness: f64,
    /// Gearbox damping [N m s/rad] (table E.1: 2.76e6 swivel, 3.56e4 vanes).
    pub gearbox_damping: f64,
    /// Inertia of the driven part (vanes I_v, table E.1) [kg m²]; unused for the swivel (the yoke is driven).
    pub inertia: f64,
    /// Inner-loop time constant τ \[s\] (table B.3: 39.6 s swivel, 0.896 s vanes, both the closed position
    /// loop's step response, appendix B.2).
    pub time_constant: f64,
    /// Reference limit: angle \[rad\] with the position loop, rate [rad/s] with the speed loop.
    pub reference_limit: f64,
}

impl DriveParams {
    fn validate(&self, key: &str) -> Result<(), ScenarioError> {
        check_range(&format!("{key}.gearbox_stiffness"), self.gearbox_stiffness, 1.0, 1e12)?;
        check_range(&format!("{key}.gearbox_damping"), self.gearbox_damping, 0.0, 1e12)?;
        check_range(&format!("{key}.inertia"), self.inertia, 1e-3, 1e9)?;
        check_range(&format!("{key}.time_constant"), self.time_constant, 1e-3, 1e3)?;
        check_range(&format!("{key}.reference_limit"), self.reference_limit, 0.0, 10.0)?;
        Ok(())
    }
}

fn swivel_drive() -> DriveParams {
    // Position loop (eq. 3.23, table B.3). Reference limit (choice): ±45°, the lower-block rotation section
    // 2.4.2 allows (eq. 2.6); the table-4.5 run needs a few degrees.
    DriveParams {
        inner_loop: DriveLoop::Position,
        gearbox_stiffness: 1.63e7,
        gearbox_damping: 2.76e6,
        inertia: 5.4e3,
        time_constant: 39.6,
        reference_limit: std::f64::consts::FRAC_PI_4,
    }
}

fn vane_drive() -> DriveParams {
    // reference limit (choice): ±90° vane angle.
    DriveParams {
        inner_loop: DriveLoop::Position,
        gearbox_stiffness: 1.63e7,
        gearbox_damping: 3.56e4,
        inertia: 1.21e4,
        time_constant: 0.896,
        reference_limit: std::f64::consts::FRAC_PI_2,
    }
}

/// Planar restriction: the study's 3-DOF models of chapter 4 (section 4.1.2), built from the same blocks in
/// one plane; here the 6-DOF plant with the out-of-plane DOFs of every body locked.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlanarModel {
    /// All six DOFs of every body (chapter 5's 6-DOF simulator).
    #[default]
    None,
    /// The XY (yaw) plane: x, y and rotation about z free (tables 4.5 XY models: XY table, power swivel, vanes).
    XyPlane,
    /// The YZ (roll) plane: y, z and rotation about x free (table 4.6 YZ models: gyroscopes, COG shifting).
    YzPlane,
}

/// `[plant]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// Actuation configuration (default: the study's HMC, chapter 5).
    pub configuration: Configuration,
    /// Planar restriction (`none`: 6 DOF; `xy_plane`, `yz_plane`: the 3-DOF models of chapter 4).
    pub planar: PlanarModel,
    /// Gravitational acceleration g [m/s²] (table E.1).
    pub gravity: f64,
    /// Mass properties per configuration (table E.2).
    pub masses: MassTable,
    /// Initial positions and mountings (table E.3).
    pub geometry: Geometry,
    /// Crane tip equivalent model (eq. 4.15).
    pub crane: CraneParams,
    /// Main hoist (eq. 4.19–4.28).
    pub hoist: HoistParams,
    /// Tugger lines (eq. 4.29–4.35).
    pub tugger: TuggerParams,
    /// UQC (eq. 4.37–4.44).
    pub uqc: UqcParams,
    /// XY-table cylinders (and the counterweight cylinders that mirror them), eq. 4.45–4.50.
    pub xy_table: CylinderParams,
    /// COG-shifting cylinder.
    pub cog_shift: CylinderParams,
    /// Gyroscopes.
    pub gyroscope: GyroParams,
    /// Power swivel drive (eq. 4.38, 4.42).
    pub power_swivel: DriveParams,
    /// Wind-vane drive (eq. 4.60–4.63).
    pub wind_vanes: DriveParams,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            configuration: Configuration::Hmc,
            planar: PlanarModel::None,
            gravity: 9.81,
            masses: MassTable::default(),
            geometry: Geometry::default(),
            crane: CraneParams::default(),
            hoist: HoistParams::default(),
            tugger: TuggerParams::default(),
            uqc: UqcParams::default(),
            xy_table: xy_cylinders(),
            cog_shift: cog_cylinder(),
            gyroscope: GyroParams::default(),
            power_swivel: swivel_drive(),
            wind_vanes: vane_drive(),
        }
    }
}

impl Default for CylinderParams {
    fn default() -> Self {
        xy_cylinders()
    }
}

impl Default for DriveParams {
    fn default() -> Self {
        swivel_drive()
    }
}

impl PlantParams {
    /// The geometry reading in force: `study` resolves to table E.3 in 6 DOF and to table E.2 in the planar
    /// models (chapter 4's 3-DOF models use table E.2's lengths, as table C.1 does).
    pub fn effective_reading(&self) -> GeometryReading {
        match self.geometry.reading {
            GeometryReading::Study if self.planar == PlanarModel::None => GeometryReading::TableE3,
            GeometryReading::Study => GeometryReading::TableE2,
            r => r,
        }
    }

    /// Main-hoist length L_mh between crane tip and lower-block COG of the configuration \[m\]
    /// (table E.3: 193.34 − 159.45 = 33.89; table E.2: its column).
    pub fn hoist_length(&self) -> f64 {
        match self.effective_reading() {
            GeometryReading::TableE2 => self.masses.get(self.configuration).hoist_length,
            _ => self.geometry.crane_tip[2] - self.geometry.lower_block[2],
        }
    }

    /// Offset L_cog between lower-block COG and blade COG along z^h at t = 0 \[m\] (9.45 m with table E.3;
    /// blade COG at hub height in every reading).
    pub fn lower_block_to_blade(&self) -> f64 {
        self.geometry.crane_tip[2] - self.hoist_length() - self.geometry.blade_cog[2]
    }

    /// Axial stiffness of one hoist bundle at this configuration's hoist length [N/m] (eq. 3.62).
    pub fn hoist_stiffness(&self) -> f64 {
        self.hoist.stiffness * self.hoist.reference_length / self.hoist_length()
    }

    /// Weight M_cw2·g of this configuration's COG counterweight \[N\]: its moment about x^h per metre of
    /// stroke along y^h.
    pub fn cog_counterweight_weight(&self) -> f64 {
        self.masses.get(self.configuration).cog_counterweight_mass * self.gravity
    }

    /// Tugger follow ratio φ_t = (H_c − H_pd − L_mh)/(H_c − H_pd) (eq. 4.29) at length `l_mh` [-].
    pub fn tugger_ratio_at(&self, l_mh: f64) -> f64 {
        let span = self.tugger.crane_height - self.tugger.pedestal_height;
        (span - l_mh) / span
    }

    /// Tugger follow ratio φ_t of this configuration (eq. 4.29) [-].
    pub fn tugger_ratio(&self) -> f64 {
        self.tugger_ratio_at(self.hoist_length())
    }

    /// x of the tugger mounting on the boom \[m\]: on the boom line through the hinge and the tip,
    /// x = x_hinge + φ_t (x_tip − x_hinge) (eq. 4.30), the hinge back-computed from `tugger.crane_mount_x` at
    /// table E.3's geometry (x_hinge = 8.0 m for the defaults), so table E.3's 33.42 m is reproduced there.
    pub fn tugger_mount_x(&self) -> f64 {
        let tip_x = self.geometry.crane_tip[0];
        let phi_e3 = self.tugger_ratio_at(self.geometry.crane_tip[2] - self.geometry.lower_block[2]);
        let hinge_x = (self.tugger.crane_mount_x - phi_e3 * tip_x) / (1.0 - phi_e3);
        hinge_x + self.tugger_ratio() * (tip_x - hinge_x)
    }

    /// COG-counterweight drop below the lower-block COG \[m\]: table E.3's for the HMC, L_cog/2 for AM5.B
    /// (appendix F.3).
    pub fn cog_counterweight_drop(&self) -> f64 {
        match self.configuration {
            Configuration::CogShiftCounterweight => {
                self.geometry.cog_shift_counterweight_drop_fraction * self.lower_block_to_blade()
            }
            _ => self.geometry.cog_counterweight_drop,
        }
    }

    /// Check ranges; errors name the key (`plant.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("plant.gravity", self.gravity, 0.0, 100.0)?;
        for c in Configuration::ALL {
            self.masses.get(c).validate(&format!("plant.masses.{}", c.name()))?;
        }
        let g = &self.geometry;
        for i in 0..3 {
            check_range(&format!("plant.geometry.crane_tip[{i}]"), g.crane_tip[i], -1e4, 1e4)?;
            check_range(&format!("plant.geometry.blade_cog[{i}]"), g.blade_cog[i], -1e4, 1e4)?;
            check_range(&format!("plant.geometry.blade_root[{i}]"), g.blade_root[i], -500.0, 500.0)?;
            check_range(&format!("plant.geometry.blade_tip[{i}]"), g.blade_tip[i], -500.0, 500.0)?;
        }
        check_range("plant.geometry.lower_block_width", g.lower_block_width, 0.1, 100.0)?;
        check_range("plant.geometry.hoist_mount_height", g.hoist_mount_height, -20.0, 20.0)?;
        check_range("plant.geometry.xy_counterweight_drop", g.xy_counterweight_drop, -50.0, 50.0)?;
        check_range("plant.geometry.cog_counterweight_drop", g.cog_counterweight_drop, -50.0, 50.0)?;
        check_range(
            "plant.geometry.cog_shift_counterweight_drop_fraction",
            g.cog_shift_counterweight_drop_fraction,
            0.0,
            1.0,
        )?;
        for i in 0..3 {
            check_range(&format!("plant.geometry.lower_block[{i}]"), g.lower_block[i], -1e4, 1e4)?;
        }
        check_range("plant.geometry.counterweight_density", g.counterweight_density, 100.0, 50_000.0)?;
        let l_mh = self.hoist_length();
        let drop = g.crane_tip[2] - l_mh - g.blade_cog[2];
        if drop <= 0.1 {
            let key = match self.effective_reading() {
                GeometryReading::TableE2 => format!("plant.masses.{}.hoist_length", self.configuration.name()),
                _ => "plant.geometry.lower_block".to_string(),
            };
            return Err(ScenarioError::range(key, l_mh, format!(
                    "the lower block would sit {drop:.2} m above the blade COG; needs crane_tip.z − hoist_length − blade_cog.z > 0.1 m"
                )));
        }
        for i in 0..6 {
            check_range(&format!("plant.crane.mass[{i}]"), self.crane.mass[i], 1.0, 1e13)?;
            check_range(&format!("plant.crane.stiffness[{i}]"), self.crane.stiffness[i], 0.0, 1e14)?;
            check_range(&format!("plant.crane.damping[{i}]"), self.crane.damping[i], 0.0, 1e14)?;
        }
        check_range("plant.hoist.stiffness", self.hoist.stiffness, 1e3, 1e11)?;
        check_range("plant.hoist.reference_length", self.hoist.reference_length, 1.0, 500.0)?;
        check_range("plant.hoist.damping", self.hoist.damping, 0.0, 1e10)?;
        let t = &self.tugger;
        check_range("plant.tugger.stiffness", t.stiffness, 1.0, 1e10)?;
        check_range("plant.tugger.damping", t.damping, 0.0, 1e10)?;
        check_range("plant.tugger.pretension", t.pretension, 0.0, 1e7)?;
        check_range("plant.tugger.crane_mount_x", t.crane_mount_x, -1e4, g.blade_cog[0] - 0.5)?;
        check_range("plant.tugger.crane_width", t.crane_width, 0.0, 100.0)?;
        check_range("plant.tugger.crane_height", t.crane_height, 1.0, 1e3)?;
        check_range("plant.tugger.pedestal_height", t.pedestal_height, 0.0, t.crane_height - 1.0)?;
        check_range("plant.uqc.stiffness", self.uqc.stiffness, 1e5, 1e11)?;
        check_range("plant.uqc.damping", self.uqc.damping, 0.0, 1e11)?;
        check_range("plant.uqc.friction", self.uqc.friction, 0.0, 2.0)?;
        check_range("plant.uqc.slip_radius", self.uqc.slip_radius, 0.0, 10.0)?;
        check_range("plant.uqc.lower_block_mass_above_pin", self.uqc.lower_block_mass_above_pin, 0.0, 1e7)?;
        self.xy_table.validate("plant.xy_table")?;
        self.cog_shift.validate("plant.cog_shift")?;
        let gy = &self.gyroscope;
        if gy.count > 16 {
            return Err(ScenarioError::range("plant.gyroscope.count", gy.count, "must be in [0, 16]"));
        }
        check_range("plant.gyroscope.spin_inertia", gy.spin_inertia, 0.0, 1e8)?;
        check_range("plant.gyroscope.spin_speed", gy.spin_speed, 0.0, 1e4)?;
        check_range("plant.gyroscope.precession_inertia", gy.precession_inertia, 1e-3, 1e8)?;
        check_range("plant.gyroscope.gearbox_inertia", gy.gearbox_inertia, 0.0, 1e8)?;
        check_range("plant.gyroscope.gearbox_stiffness", gy.gearbox_stiffness, 1.0, 1e12)?;
        check_range("plant.gyroscope.gearbox_damping", gy.gearbox_damping, 0.0, 1e12)?;
        check_range("plant.gyroscope.speed_loop_time_constant", gy.speed_loop_time_constant, 1e-3, 100.0)?;
        check_range("plant.gyroscope.rate_limit", gy.rate_limit, 0.0, 10.0)?;
        check_range("plant.gyroscope.saturation_angle", gy.saturation_angle, 0.0, std::f64::consts::FRAC_PI_2)?;
        self.power_swivel.validate("plant.power_swivel")?;
        self.wind_vanes.validate("plant.wind_vanes")?;
        if self.wind_vanes.inner_loop != DriveLoop::Position {
            return Err(ScenarioError::range(
                "plant.wind_vanes.inner_loop",
                "speed",
                "the vanes follow an angle reference (section 3.4.4): use \"position\"",
            ));
        }
        Ok(())
    }
}
