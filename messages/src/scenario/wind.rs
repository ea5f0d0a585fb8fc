//! `[wind]` section: the wind field (IEC turbulence, steady, step, TurbSim file) and the aerodynamics of the
//! blade and the wind vanes (MODEL.md §5, study section 4.1.4). Every angle here is in radians (SI); the
//! study quotes degrees (β₀ = 7°, wind direction in 30° steps): 7° = 0.122173 rad, 30° = 0.523599 rad.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// Which wind field drives the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WindModel {
    /// IEC 61400-1 Ed. 3 normal turbulence model: Kaimal spectra, exponential coherence, Veers' method on a
    /// y–z grid, frozen turbulence advected at the mean speed (MODEL.md §5, study section 2.2.1).
    #[default]
    Kaimal,
    /// Steady uniform flow at `mean_speed` along `direction` (the study's VC2).
    Steady,
    /// Uniform flow that steps (or ramps) from `mean_speed` to `mean_speed + step_delta` at `step_time`.
    Step,
    /// A TurbSim full-field binary file (`bts_file`), e.g. the study's own wind boxes.
    Bts,
}

/// Turbulence intensity: explicit, or from an IEC turbulence class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum TurbulenceClass {
    /// σ_u = `ti` · `mean_speed` (the study's reference case uses TI = 0.18 at 15 m/s).
    #[default]
    #[serde(rename = "explicit")]
    Explicit,
    /// IEC class A, I_ref = 0.16: σ_u = I_ref (0.75 U + 5.6) (study eq. 2.1, table 2.1).
    A,
    /// IEC class B, I_ref = 0.14.
    B,
    /// IEC class C, I_ref = 0.12.
    C,
}

impl TurbulenceClass {
    /// Reference turbulence intensity I_ref [-] (IEC 61400-1 Ed. 3 table 1, study table 2.1); `None` for explicit.
    pub fn i_ref(&self) -> Option<f64> {
        match self {
            Self::Explicit => None,
            Self::A => Some(0.16),
            Self::B => Some(0.14),
            Self::C => Some(0.12),
        }
    }
}

/// Scaling of the generated turbulence to the NTM standard deviations (TurbSim's `ScaleIEC`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ScaleIec {
    /// No scaling: a finite box misses the spectrum below 1/T (about 8 % of σ_u for a 600 s box at 15 m/s).
    None,
    /// Scale each component of the whole box by one factor so that the grid point nearest the box centre has
    /// exactly the target σ_u, σ_v, σ_w (TurbSim `ScaleIEC = 1`).
    #[default]
    Hub,
    /// Scale every grid point to the target standard deviations (TurbSim `ScaleIEC = 2`).
    All,
}

/// How the blade table's twist enters the angle of attack α = θ_z + β₀ + γ (study eq. 4.55). The table
/// (`wind-node/wind/data/iea15mw_blade.csv`) stores AeroDyn's `BlTwist` (+15.59° at the root, −1.24° at the
/// tip); the HAWC2 blade files the study's eq. 4.55 takes θ_z from (MarIn's `init_blade_hawc2`, c2_def) give
/// −15.59° … +1.24° for the same geometry (the two agree to 0.08° with the sign flipped). Derivation and the
/// load figures of the study against both readings: docs/wind.md, "Twist sign (issue #13, item 3)".
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TwistConvention {
    /// θ_z = HAWC2 twist = −`BlTwist` (−15.59° at the root), as eq. 4.55 says: a right-handed rotation about
    /// the blade axis (root → tip), positive = leading edge towards the suction side (nose up, towards stall);
    /// the root is turned 15.6° nose-down (towards feather) from the tip, as on the real blade. With β₀ = 7°
    /// at 15 m/s: lift 46.6 kN, roll moment 2.00 MN m about the COG; zero roll moment at β₀ = −3.6°.
    #[default]
    Hawc2,
    /// θ_z = +`BlTwist` (+15.59° at the root): AeroDyn's number added as if it were HAWC2's (the model before
    /// issue #13). The blade becomes its own mirror image in twist (root turned nose-up, towards stall):
    /// lift 87.9 kN, roll moment 1.72 MN m at β₀ = 7°, 15 m/s; zero roll moment at β₀ = −1.9°.
    Aerodyn,
}

impl TwistConvention {
    /// Factor applied to the table's `BlTwist` to get θ_z of eq. 4.55 [-]: −1 for `hawc2`, +1 for `aerodyn`.
    pub fn sign(&self) -> f64 {
        match self {
            Self::Hawc2 => -1.0,
            Self::Aerodyn => 1.0,
        }
    }
}

/// `[wind]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WindParams {
    /// Wind field model: `kaimal`, `steady`, `step` or `bts`.
    pub model: WindModel,
    /// Mean wind speed at hub height (`box_center` z) [m/s]. Study reference case: 15 m/s (MODEL.md §5).
    pub mean_speed: f64,
    /// Turbulence intensity source: `explicit` (uses `ti`) or the IEC class `A`, `B`, `C` (study table 2.1).
    pub turbulence_class: TurbulenceClass,
    /// Explicit turbulence intensity σ_u / U [-], used when `turbulence_class = "explicit"`. Study: 0.18.
    pub ti: f64,
    /// Direction the wind blows towards, in the horizontal plane of G, from +x towards +y \[rad\].
    /// 0 = along +x (from behind the crane, the study's reference case); π/2 = along +y (study S2, 90°).
    pub direction: f64,
    /// Power-law shear exponent of the mean profile U(z) = U (z/z_hub)^α of the `kaimal` box [-]
    /// (IEC 61400-1 normal wind profile, 0.2; TurbSim's default for IEC models). Steady and step flows are uniform.
    pub shear_exponent: f64,
    /// Centre of the turbulence grid, in G \[m\]. Its z is the hub height z_hub (study: 150 m). The grid lies in
    /// the vertical plane through this point normal to `direction`; the default covers the blade span
    /// (COG at (41.87, 0, 150), root at y = −28.62, tip at y = +88.56, MODEL.md §2) with margins.
    pub box_center: [f64; 3],
    /// Lateral width of the turbulence grid (normal to the wind, horizontal) \[m\].
    pub grid_width: f64,
    /// Height of the turbulence grid \[m\].
    pub grid_height: f64,
    /// Grid points across the width [-] (spacing `grid_width / (grid_ny − 1)`; default 5 m). The thesis does
    /// not print its grid, and with v and w uncorrelated between points (`coherent_vw = false`) the loads
    /// depend on the spacing: 5 m reproduces table 5.2's baseline (docs/plant.md, decision 8).
    pub grid_ny: u32,
    /// Grid points over the height [-] (default 5 m spacing: 140…160 m, the blade's row at 150 m on the grid).
    pub grid_nz: u32,
    /// Time step of the turbulence box \[s\] (20 Hz, the study's TurbSim input, appendix G).
    pub time_step: f64,
    /// Length of the turbulence box \[s\]; 0 = the run duration (at least 60 s). The box is periodic in time,
    /// so a run longer than the box repeats it.
    pub box_duration: f64,
    /// Added to `run.seed` to seed the turbulence generator (different realisations with one master seed) [-].
    pub seed_offset: u64,
    /// Apply the IEC coherence also to v and w (IEC 61400-1 only specifies it for u) [-]. With `false`, v and
    /// w are spatially uncorrelated between grid points. Default `false`: TurbSim's default for the IEC
    /// spectral models (`SCMod2`/`SCMod3` = "default" ⇒ no coherence for v and w), which is what the study ran
    /// (its TurbSim input, appendix F, leaves every coherence key at "default"). With `true` the lift along the
    /// 117 m span fluctuates coherently and the baseline root error roughly triples (2.4 m instead of 0.74 m
    /// at seed 1), far from the study's 691 mm.
    pub coherent_vw: bool,
    /// Scale the box to the NTM standard deviations: `none`, `hub` or `all` (TurbSim's ScaleIEC 0/1/2).
    pub scale_iec: ScaleIec,
    /// TurbSim full-field binary file (`model = "bts"`), path relative to the working directory.
    pub bts_file: String,
    /// `step` model: time of the step \[s\].
    pub step_time: f64,
    /// `step` model: change of the wind speed at the step [m/s] (negative for a lull).
    pub step_delta: f64,
    /// `step` model: rise time of the step (linear ramp; 0 = a true step) \[s\].
    pub step_rise_time: f64,
    /// Static blade pitch in the yoke β₀ \[rad\] (study section 2.2.2: 7° = 0.12217 rad; figure 5.17 sweeps it).
    /// Applied by the aero model: the plant's blade frame is the yoke frame (zero rotation at rest).
    pub static_pitch: f64,
    /// Sign convention of the blade twist θ_z in α = θ_z + β₀ + γ (study eq. 4.55) [-]: `hawc2` (default:
    /// θ_z = −BlTwist, −15.59° at the root, the HAWC2 files the study names, the real blade's geometry in B)
    /// or `aerodyn` (θ_z = +BlTwist, +15.59° at the root: a mirror-twisted blade, the model before issue
    /// #13). See [`TwistConvention`] and docs/wind.md "Twist sign (issue #13, item 3)".
    pub twist_convention: TwistConvention,
    /// Air density ρ_air [kg/m³] (MODEL.md §5; IEA 15 MW windIO `environment`: 1.225).
    pub air_density: f64,
    /// Number of strip-theory sections along the blade [-] (study: MarIn nodes; at least 30).
    pub aero_sections: u32,
    /// Blade root position along y^b from the blade+yoke COG \[m\] (MODEL.md §2: −28.62 m). Must equal the
    /// plant's (`plant.geometry.blade_root`; the aero model refuses a mismatch). The blade extends
    /// `blade_length` from here towards +y^b.
    pub blade_root_y: f64,
    /// Blade length from root to tip \[m\] (MODEL.md §2, study E.3: 117.18 m); must equal
    /// `plant.geometry` blade_tip y − blade_root y.
    pub blade_length: f64,
    /// Number of wind vanes [-] (study table 2.7 / section 2.4.3: two, rotated by ±θ_v).
    pub vane_count: u32,
    /// Vane width (chord, horizontal) W_v \[m\] (study table 2.7: 7 m).
    pub vane_width: f64,
    /// Vane height (span, along z^h) H_v \[m\] (study table 2.7: 6 m).
    pub vane_height: f64,
    /// Centre of the vanes' rotation axis in the blade/yoke frame B (from the blade+yoke COG; the vanes are on
    /// the yoke, study section 4.1.4) \[m\]. Default: r_v = 20 m (study table 2.7, "from blade COG") on the tip
    /// side (+y^b), at the COG height: the vanes' drag can only push one way, and section 2.4.3 puts them there
    /// "to counteract" the blade's wind moment about z, which at the reference case is +52 kN m (the root's
    /// drag dominates: the cylinder-like root against thin airfoils at low angle of attack); drag along +x at
    /// +y^b gives −M_z (test `aero::vanes_follow_eq_4_59_to_4_63_and_oppose_the_blades_yaw_moment`).
    /// **(choice)**: the study gives only r_v, not the side; both vanes share this axis (flat plates without
    /// interference). Earlier versions had −20 m, which added to the wind moment.
    pub vane_center: [f64; 3],
    /// Strip sections per vane over its height [-] (study section 4.1.4: 25 nodes).
    pub vane_sections: u32,
}

impl Default for WindParams {
    fn default() -> Self {
        Self {
            model: WindModel::Kaimal,
            mean_speed: 15.0,
            turbulence_class: TurbulenceClass::Explicit,
            ti: 0.18,
            direction: 0.0,
            shear_exponent: 0.2,
            box_center: [41.87, 30.0, 150.0],
            grid_width: 160.0,
            grid_height: 20.0,
            grid_ny: 33,
            grid_nz: 5,
            time_step: 0.05,
            box_duration: 0.0,
            seed_offset: 0,
            coherent_vw: false,
            scale_iec: ScaleIec::Hub,
            bts_file: String::new(),
            step_time: 100.0,
            step_delta: 5.0,
            step_rise_time: 0.0,
            static_pitch: 7.0_f64.to_radians(),
            twist_convention: TwistConvention::Hawc2,
            air_density: 1.225,
            aero_sections: 50,
            blade_root_y: -28.62,
            blade_length: 117.18,
            vane_count: 2,
            vane_width: 7.0,
            vane_height: 6.0,
            vane_center: [0.0, 20.0, 0.0],
            vane_sections: 25,
        }
    }
}

impl WindParams {
    /// Standard deviation of u from the NTM or the explicit TI [m/s] (study eq. 2.1–2.2).
    pub fn sigma_u(&self) -> f64 {
        match self.turbulence_class.i_ref() {
            Some(i_ref) => i_ref * (0.75 * self.mean_speed + 5.6),
            None => self.ti * self.mean_speed,
        }
    }

    /// Length of the turbulence box for a run of `run_duration` seconds \[s\].
    pub fn box_length(&self, run_duration: f64) -> f64 {
        if self.box_duration > 0.0 {
            self.box_duration
        } else {
            run_duration.max(60.0)
        }
    }

    /// Check ranges; errors name the key (`wind.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("wind.mean_speed", self.mean_speed, 0.0, 80.0)?;
        if self.model == WindModel::Kaimal {
            check_range("wind.mean_speed", self.mean_speed, 0.5, 80.0)?;
        }
        check_range("wind.ti", self.ti, 0.0, 1.0)?;
        check_range("wind.direction", self.direction, -2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI)?;
        check_range("wind.shear_exponent", self.shear_exponent, -1.0, 1.0)?;
        for (i, v) in self.box_center.iter().enumerate() {
            check_range(&format!("wind.box_center[{i}]"), *v, -1e4, 1e4)?;
        }
        check_range("wind.box_center[2]", self.box_center[2], 1.0, 1e4)?;
        check_range("wind.grid_width", self.grid_width, 1.0, 1e4)?;
        check_range("wind.grid_height", self.grid_height, 1.0, 1e4)?;
        if self.box_center[2] - self.grid_height / 2.0 <= 0.0 {
            return Err(ScenarioError::range(
                "wind.grid_height",
                self.grid_height,
                format!("the grid must stay above z = 0 (box_center z = {})", self.box_center[2]),
            ));
        }
        check_range("wind.grid_ny", self.grid_ny as f64, 2.0, 200.0)?;
        check_range("wind.grid_nz", self.grid_nz as f64, 2.0, 200.0)?;
        if (self.grid_ny as u64) * (self.grid_nz as u64) > 2000 {
            return Err(ScenarioError::range(
                "wind.grid_ny",
                format!("{} x {}", self.grid_ny, self.grid_nz),
                "grid_ny * grid_nz must be at most 2000 points",
            ));
        }
        check_range("wind.time_step", self.time_step, 1e-3, 1.0)?;
        if self.box_duration != 0.0 {
            check_range("wind.box_duration", self.box_duration, 10.0, 86_400.0)?;
        }
        if self.model == WindModel::Bts && self.bts_file.trim().is_empty() {
            return Err(ScenarioError::range("wind.bts_file", "\"\"", "model = \"bts\" needs a TurbSim .bts file"));
        }
        check_range("wind.step_time", self.step_time, 0.0, 86_400.0)?;
        check_range("wind.step_delta", self.step_delta, -80.0, 80.0)?;
        if self.model == WindModel::Step {
            check_range("wind.step_delta", self.mean_speed + self.step_delta, 0.0, 80.0)?;
        }
        check_range("wind.step_rise_time", self.step_rise_time, 0.0, 3600.0)?;
        check_range("wind.static_pitch", self.static_pitch, -2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI)?;
        check_range("wind.air_density", self.air_density, 0.5, 2.0)?;
        check_range("wind.aero_sections", self.aero_sections as f64, 30.0, 500.0)?;
        check_range("wind.blade_root_y", self.blade_root_y, -200.0, 0.0)?;
        check_range("wind.blade_length", self.blade_length, 1.0, 300.0)?;
        check_range("wind.vane_count", self.vane_count as f64, 0.0, 8.0)?;
        check_range("wind.vane_width", self.vane_width, 0.01, 100.0)?;
        check_range("wind.vane_height", self.vane_height, 0.01, 100.0)?;
        for (i, v) in self.vane_center.iter().enumerate() {
            check_range(&format!("wind.vane_center[{i}]"), *v, -1e3, 1e3)?;
        }
        check_range("wind.vane_sections", self.vane_sections as f64, 1.0, 500.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn defaults_are_the_study_reference_case() {
        let w = WindParams::default();
        w.validate().expect("default valid");
        // TI 0.18 at 15 m/s (MODEL.md §5) → σ_u = 2.7 m/s.
        assert!((w.sigma_u() - 2.7).abs() < 1e-12);
        assert!((w.static_pitch.to_degrees() - 7.0).abs() < 1e-12);
    }

    #[test]
    fn iec_class_gives_the_ntm_sigma() {
        let s = Scenario::from_toml_with("", &["wind.turbulence_class=\"A\"".into()]).expect("class A parses");
        // Table 2.1: class A at 15 m/s → TI 0.18 (0.16 · (0.75·15 + 5.6) / 15 = 0.1797).
        assert!((s.wind.sigma_u() / 15.0 - 0.1797).abs() < 1e-4);
    }

    #[test]
    fn bad_values_name_the_key() {
        let e = Scenario::from_toml_with("", &["wind.aero_sections=10".into()]).unwrap_err().to_string();
        assert!(e.contains("wind.aero_sections"), "{e}");
        let e = Scenario::from_toml_with("", &["wind.model=\"bts\"".into()]).unwrap_err().to_string();
        assert!(e.contains("wind.bts_file"), "{e}");
        let e = Scenario::from_toml_with("", &["wind.turbulence_class=\"D\"".into()]).unwrap_err().to_string();
        assert!(e.contains("wind.turbulence_class"), "{e}");
        let e = Scenario::from_toml_with("", &["wind.twist_convention=\"openfast\"".into()]).unwrap_err().to_string();
        assert!(e.contains("wind.twist_convention"), "{e}");
    }

    #[test]
    fn the_twist_convention_defaults_to_the_hawc2_sign_of_eq_4_55_and_both_readings_parse() {
        // Default: θ_z = −BlTwist (HAWC2 c2_def, −15.59° at the root), docs/wind.md "Twist sign".
        assert_eq!(WindParams::default().twist_convention, TwistConvention::Hawc2);
        assert_eq!(TwistConvention::Hawc2.sign(), -1.0);
        assert_eq!(TwistConvention::Aerodyn.sign(), 1.0);
        for (text, want) in [("hawc2", TwistConvention::Hawc2), ("aerodyn", TwistConvention::Aerodyn)] {
            let s = Scenario::from_toml_with("", &[format!("wind.twist_convention=\"{text}\"")]).expect("parses");
            assert_eq!(s.wind.twist_convention, want);
            // Printed back under the same name (`hmc scenario`).
            assert!(s.to_toml().contains(&format!("twist_convention = \"{text}\"")), "{}", s.to_toml());
        }
    }
}
