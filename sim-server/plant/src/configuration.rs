//! Building the plant of one configuration (baseline, HMC, and each single method of the study) from the
//! scenario: bodies and masses from table E.2, joints, actuators, then the static equilibrium start.
//!
//! | configuration | LB ↔ yoke joint | counterweights | actuators |
//! |---|---|---|---|
//! | `baseline` | UQC locked (eq. 4.41) | – | – |
//! | `xy_table` (AM1) | XY table (eq. 4.45) | XY CW by −u_h (eq. 4.48) | 2 cylinders |
//! | `power_swivel` (AM2) | swivel (eq. 4.42) | – | motor-gearbox |
//! | `wind_vanes` (AM3) | UQC locked | – | vane motor-gearbox, vane loads from the wind node |
//! | `gyroscopes` (AM4) | UQC locked | – | gyroscope pair |
//! | `cog_shift` (AM5) | yoke on a y^h rail | – | 1 cylinder |
//! | `cog_shift_counterweight` (AM5.B) | UQC locked | COG CW on a y^h rail | 1 cylinder |
//! | `hmc` | XY table | XY CW + COG CW | 2 + 1 cylinders, gyroscopes |

use hmc_messages::scenario::plant::{Configuration, PlanarModel, SlipMass};
use hmc_messages::scenario::Scenario;
use nalgebra::{UnitQuaternion, Vector3};

use crate::actuators::{Cylinder, Gyroscope, MotorGearbox};
use crate::bodies::{cube_inertia, BodySet, Mechanics, VecN, BLADE, CRANE, CW_COG, CW_XY, LB, NBODY, NDOF};
use crate::couplings::bushing::Bushing;
use crate::couplings::main_hoist::MainHoist;
use crate::couplings::tugger::Tuggers;
use crate::couplings::{cog_shift, power_swivel, uqc, xy_table};
use crate::integrator::{self, PlantState, StepParameters};
use crate::{Inputs, PlantError};

/// Everything fixed about one plant (MuJoCo's mjModel). Built once by [`PlantModel::new`].
#[derive(Debug, Clone)]
pub struct PlantModel {
    /// The scenario it was built from.
    pub scenario: Scenario,
    /// Actuation configuration.
    pub configuration: Configuration,
    /// Numerical settings.
    pub step: StepParameters,
    /// Masses and inertias (table E.2).
    pub bodies: BodySet,
    /// Diagonal of the generalised mass matrix.
    pub mass_diagonal: VecN,
    /// DOFs held at rest by the planar restriction (`plant.planar`), per body `[x, y, z, rx, ry, rz]`.
    pub locked: [bool; NDOF],
    /// A planar restriction is on.
    pub planar: bool,
    /// g [m/s²].
    pub gravity: f64,
    /// Main hoist.
    pub hoist: MainHoist,
    /// Tugger lines.
    pub tuggers: Tuggers,
    /// Crane stiffness K_c, G axes (eq. 4.15).
    pub crane_stiffness: [f64; 6],
    /// Crane damping D_c.
    pub crane_damping: [f64; 6],
    /// Static load the crane spring carries at its nominal pose (set by the equilibrium) [N, N m].
    pub crane_preload: [f64; 6],
    /// Nominal crane-tip position in G \[m\].
    pub crane_nominal: Vector3<f64>,
    /// Lower block ↔ yoke joint.
    pub joint_blade: Bushing,
    /// Lower block ↔ XY counterweight joint.
    pub joint_xy_cw: Option<Bushing>,
    /// Lower block ↔ COG counterweight joint.
    pub joint_cog_cw: Option<Bushing>,
    /// Offsets of every body's COG from the LB COG in H at the nominal pose \[m\] (inactive bodies ride along).
    pub body_offsets: [Vector3<f64>; NBODY],
    /// XY-table cylinders.
    pub xy_cylinder: Option<Cylinder>,
    /// COG-shift cylinder; `cog_moves_blade` when it moves the yoke itself (AM5).
    pub cog_cylinder: Option<Cylinder>,
    /// The COG-shift cylinder moves the yoke (AM5) rather than a counterweight.
    pub cog_moves_blade: bool,
    /// Gyroscope pair.
    pub gyroscope: Option<Gyroscope>,
    /// The body the gyroscopes (and the vanes) are mounted on: the yoke in AM4 and AM3 (sections 2.4.4,
    /// 4.1.4), the lower-block frame in the HMC (table E.2) — issue #13 item 5.
    pub actuator_body: usize,
    /// Power-swivel drive.
    pub swivel: Option<MotorGearbox>,
    /// Wind-vane drive.
    pub vanes: Option<MotorGearbox>,
    /// UQC slip limit m_slip (eq. 2.4) with the mass of `plant.uqc.slip_mass` [N m].
    pub slip_limit: f64,
    /// The slip limit with the study's M_tot (the whole suspended mass) [N m].
    pub slip_limit_suspended: f64,
    /// The slip model (fault) is on.
    pub slip_enabled: bool,
    /// Blade root in B \[m\].
    pub root_in_blade: Vector3<f64>,
    /// Root target p_hub in G \[m\].
    pub root_target: Vector3<f64>,
    /// Residual of the static equilibrium, max |generalised force| [N or N m].
    pub equilibrium_residual: f64,
    pub(crate) initial: Option<PlantState>,
}

impl PlantModel {
    /// Build the plant of `scenario` (uses `[plant]`, `[sensors]`, `[faults]` and `run.plant_step`,
    /// `run.exchange_interval`, `run.seed`) and solve its static-equilibrium start.
    pub fn new(scenario: &Scenario) -> Result<Self, PlantError> {
        scenario.plant.validate().map_err(|e| PlantError::Config(e.to_string()))?;
        scenario.run.validate().map_err(|e| PlantError::Config(e.to_string()))?;
        scenario.sensors.validate().map_err(|e| PlantError::Config(e.to_string()))?;
        scenario.faults.validate().map_err(|e| PlantError::Config(e.to_string()))?;
        let p = &scenario.plant;
        let cfg = p.configuration;
        let ms = p.masses.get(cfg);
        let g = &p.geometry;
        let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
        let tip = v(g.crane_tip);
        let blade = v(g.blade_cog);
        // Blade COG at hub height, LB L_mh below the tip; L_mh from table E.3 or E.2 (`plant.geometry.reading`,
        // issue #13 item 2, docs/plant.md "Decisions").
        let hoist_length = p.hoist_length();
        let lb = Vector3::new(blade.x, blade.y, tip.z - hoist_length);
        let l_cog = lb.z - blade.z;

        let has_xy_cw = cfg.has_xy_table() && ms.xy_counterweight_mass > 0.0;
        let has_cog_cw = cfg.has_cog_shift() && cfg != Configuration::CogShift && ms.cog_counterweight_mass > 0.0;
        let rho = g.counterweight_density;
        let mut bodies = BodySet {
            mass: [0.0, ms.lower_block_mass, ms.blade_mass, ms.xy_counterweight_mass, ms.cog_counterweight_mass],
            inertia: [
                Vector3::zeros(),
                v(ms.lower_block_inertia),
                v(ms.blade_inertia),
                Vector3::repeat(cube_inertia(ms.xy_counterweight_mass, rho)),
                Vector3::repeat(cube_inertia(ms.cog_counterweight_mass, rho)),
            ],
            crane_mass: p.crane.mass,
            active: [true, true, true, has_xy_cw, has_cog_cw],
        };
        if !has_xy_cw {
            bodies.mass[CW_XY] = 0.0;
        }
        if !has_cog_cw {
            bodies.mass[CW_COG] = 0.0;
        }
        let m_tot: f64 = (1..NBODY).filter(|&b| bodies.active[b]).map(|b| bodies.mass[b]).sum();

        let body_offsets = [
            tip - lb,
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, -l_cog),
            Vector3::new(0.0, 0.0, -g.xy_counterweight_drop),
            Vector3::new(0.0, 0.0, -p.cog_counterweight_drop()), // E.3 (HMC), L_cog/2 (AM5.B, F.3)
        ];

        let u = &p.uqc;
        let xyc = &p.xy_table;
        let cgc = &p.cog_shift;
        let mut joint_blade = match cfg {
            Configuration::XyTable | Configuration::Hmc => {
                Bushing::cylinders((LB, BLADE), xy_table::CYLINDER_AXES, xyc, xyc.force_limit, u, body_offsets[BLADE])
            }
            Configuration::CogShift => {
                Bushing::cylinders((LB, BLADE), cog_shift::CYLINDER_AXES, cgc, cgc.force_limit, u, body_offsets[BLADE])
            }
            Configuration::PowerSwivel => power_swivel::swivel(
                u.stiffness,
                u.damping,
                p.power_swivel.gearbox_stiffness,
                p.power_swivel.gearbox_damping,
                body_offsets[BLADE],
            ),
            _ => uqc::locked(u.stiffness, u.damping, body_offsets[BLADE]),
        };
        joint_blade.frame = u.deflection_frame; // eq. 4.39 (issue #13 item 1)
                                                // Eq. 2.4 with the mass the pin carries (issue #13 item 7), and with the study's M_tot for comparison.
        let slip_limit_suspended = uqc::slip_limit(u.slip_radius, u.friction, m_tot, p.gravity);
        let slip_limit_below_pin = uqc::slip_limit(
            u.slip_radius,
            u.friction,
            uqc::mass_below_pin(m_tot, u.lower_block_mass_above_pin),
            p.gravity,
        );
        let slip_limit = match u.slip_mass {
            SlipMass::BelowPin => slip_limit_below_pin,
            SlipMass::Suspended => slip_limit_suspended,
        };
        let slip_enabled = scenario.faults.uqc_slip;
        if slip_enabled {
            joint_blade.limit[5] = slip_limit;
            if joint_blade.stiff[5] {
                joint_blade.stiff[5] = false;
                // The slipping axis is integrated explicitly: check the explicit bound h·c/I < 1.
                let i_min = bodies.inertia[LB][2].min(bodies.inertia[BLADE][2]);
                let r = scenario.run.plant_step * joint_blade.damping[5] / i_min;
                if r > 1.0 {
                    return Err(PlantError::Config(format!(
                        "faults.uqc_slip: run.plant_step = {} s is too large for the explicit slipping UQC axis (h·c_uqc/I_z = {r:.2} > 1); use ≤ {:.1e} s",
                        scenario.run.plant_step,
                        i_min / joint_blade.damping[5]
                    )));
                }
            }
        }
        // The force limit is the yoke-side cylinders' (relief valve + yield); the counterweight cylinders
        // (CWH) follow −u_h without a limit: they share the piston reference, and a relief of their own
        // without a piston state would let the counterweight slide off.
        let joint_xy_cw = has_xy_cw.then(|| Bushing {
            frame: u.deflection_frame,
            ..Bushing::cylinders((LB, CW_XY), xy_table::CYLINDER_AXES, xyc, f64::INFINITY, u, body_offsets[CW_XY])
        });
        let joint_cog_cw = has_cog_cw.then(|| Bushing {
            frame: u.deflection_frame,
            ..Bushing::cylinders((LB, CW_COG), cog_shift::CYLINDER_AXES, cgc, cgc.force_limit, u, body_offsets[CW_COG])
        });

        let half = g.lower_block_width / 2.0;
        let hoist = MainHoist {
            stiffness: p.hoist_stiffness(), // eq. 3.62: ∝ 1/L_mh (issue #13 item 4)
            damping: p.hoist.damping,
            rest_length: [0.0; 2],
            crane_points: [Vector3::new(0.0, half, 0.0), Vector3::new(0.0, -half, 0.0)],
            block_points: [
                Vector3::new(0.0, half, g.hoist_mount_height),
                Vector3::new(0.0, -half, g.hoist_mount_height),
            ],
        };
        let t = &p.tugger;
        let phi = p.tugger_ratio(); // eq. 4.29
        let tuggers = Tuggers {
            enabled: t.enabled,
            stiffness: t.stiffness,
            damping: t.damping,
            rest_length: [0.0; 2],
            phi,
            crane_centre: Vector3::new(p.tugger_mount_x(), lb.y, lb.z), // on the boom line (issue #13 item 5)
            crane_half_width: t.crane_width / 2.0,
            crane_tip_nominal: tip,
            block_points: [Vector3::new(0.0, half, 0.0), Vector3::new(0.0, -half, 0.0)],
        };

        let h = scenario.run.plant_step;
        let xy_cylinder = cfg.has_xy_table().then(|| {
            Cylinder::new(xyc.bandwidth, xyc.stroke_limit, xyc.force_limit, xyc.stiffness, xyc.damping)
                .with_piston_rate_damping(xyc.piston_rate_damping)
                .with_step(h)
        });
        let cog_cylinder = cfg.has_cog_shift().then(|| {
            Cylinder::new(cgc.bandwidth, cgc.stroke_limit, cgc.force_limit, cgc.stiffness, cgc.damping)
                .with_piston_rate_damping(cgc.piston_rate_damping)
                .with_step(h)
        });
        let gy = &p.gyroscope;
        let gyroscope = cfg.has_gyroscopes().then(|| Gyroscope {
            count: gy.count as f64,
            spin_momentum: gy.spin_momentum(),
            precession_inertia: gy.precession_inertia + gy.gearbox_inertia,
            stiffness: gy.gearbox_stiffness,
            damping: gy.gearbox_damping,
            time_constant: gy.speed_loop_time_constant,
            rate_limit: gy.rate_limit,
            saturation_angle: gy.saturation_angle,
            body_rotation_moment: gy.body_rotation_moment && gy.saturation,
            saturation: gy.saturation,
            gimbal_reaction: gy.gimbal_reaction,
            cached_step: (h, (-h / gy.speed_loop_time_constant).exp()),
        });
        let drive = |d: &hmc_messages::scenario::plant::DriveParams| MotorGearbox {
            stiffness: d.gearbox_stiffness,
            damping: d.gearbox_damping,
            inertia: d.inertia,
            time_constant: d.time_constant,
            reference_limit: d.reference_limit,
            position_loop: d.inner_loop == hmc_messages::scenario::plant::DriveLoop::Position,
            cached_step: (h, (-h / d.time_constant).exp()),
        };
        let swivel = cfg.has_power_swivel().then(|| drive(&p.power_swivel));
        let vanes = cfg.has_wind_vanes().then(|| drive(&p.wind_vanes));

        let mass_diagonal = bodies.mass_diagonal();
        // Planar models (section 4.1.2): XY plane keeps x, y, rz; YZ plane keeps y, z, rx — of every body.
        let free: Option<[bool; 6]> = match p.planar {
            PlanarModel::None => None,
            PlanarModel::XyPlane => Some([true, true, false, false, false, true]),
            PlanarModel::YzPlane => Some([false, true, true, true, false, false]),
        };
        let locked: [bool; NDOF] = std::array::from_fn(|i| free.is_some_and(|f| !f[i % 6]));
        let mut model = PlantModel {
            scenario: scenario.clone(),
            configuration: cfg,
            step: StepParameters::from_run(&scenario.run),
            bodies,
            mass_diagonal,
            locked,
            planar: free.is_some(),
            gravity: p.gravity,
            hoist,
            tuggers,
            crane_stiffness: p.crane.stiffness,
            crane_damping: p.crane.damping,
            crane_preload: [0.0; 6],
            crane_nominal: tip,
            joint_blade,
            joint_xy_cw,
            joint_cog_cw,
            body_offsets,
            xy_cylinder,
            cog_cylinder,
            cog_moves_blade: cfg == Configuration::CogShift,
            gyroscope,
            actuator_body: if matches!(cfg, Configuration::Gyroscopes | Configuration::WindVanes) { BLADE } else { LB },
            swivel,
            vanes,
            slip_limit,
            slip_limit_suspended,
            slip_enabled,
            root_in_blade: v(g.blade_root),
            root_target: blade + v(g.blade_root),
            equilibrium_residual: f64::NAN,
            initial: None,
        };
        let mech = model.nominal_mechanics();
        let (mech, residual) = crate::equilibrium::solve(&mut model, mech, t.pretension)?;
        model.equilibrium_residual = residual;
        let state = integrator::initial_state(&model, mech)?;
        model.initial = Some(state);
        Ok(model)
    }

    /// The nominal pose of table E.3 (before equilibrium), at rest.
    pub fn nominal_mechanics(&self) -> Mechanics {
        let lb = self.crane_nominal - self.body_offsets[CRANE];
        let mut position = [Vector3::zeros(); NBODY];
        position[CRANE] = self.crane_nominal;
        for b in 1..NBODY {
            position[b] = lb + self.body_offsets[b];
        }
        Mechanics {
            position,
            attitude: [UnitQuaternion::identity(); NBODY],
            crane_angles: Vector3::zeros(),
            velocity: VecN::zeros(),
        }
    }

    /// Static equilibrium, t = 0, step 0.
    pub fn initial_state(&self) -> PlantState {
        match &self.initial {
            Some(s) => s.clone(),
            // `new` always sets it; a model cannot be built without it.
            None => unreachable!("PlantModel::new sets the initial state"),
        }
    }

    /// The static-equilibrium start with the hub at `hub` (`hmc resim` of an in-process recording made before
    /// state 0 was fixed at the nominal hub): the hub moves the target only, so the bodies are those of
    /// [`Self::initial_state`]; the measurement is taken afresh with the hub in it.
    pub fn initial_state_with_hub(&self, hub: &hmc_messages::HubMotion) -> PlantState {
        let mut s = self.initial_state();
        s.hub = Some(crate::integrator::HubState::from_message(hub));
        s.sensors = crate::sensors::SensorState::new(&self.scenario);
        crate::sensors::update(self, &mut s);
        s
    }

    /// Set the hub for the state the next [`Self::step_exchange`] lands on: call it with the hub sample of
    /// step k + 1 before stepping from k (the measurement of k + 1 is taken at the end of the step). The hub
    /// is a moving target: it changes the errors and the measurement, never the plant's dynamics.
    pub fn set_hub(&self, state: &mut PlantState, hub: &hmc_messages::HubMotion) {
        state.hub = Some(crate::integrator::HubState::from_message(hub));
    }

    /// Advance one exchange interval (`run.exchange_interval`) in `run.substeps()` fixed plant steps.
    pub fn step_exchange(&self, state: &mut PlantState, inputs: &Inputs) -> Result<(), PlantError> {
        integrator::step_exchange(self, state, inputs)
    }

    /// The published message for the current state (seq = step = the state's exchange index).
    pub fn observe(&self, state: &PlantState) -> hmc_messages::PlantState {
        crate::observe::observe(self, state)
    }

    /// Total suspended mass (LB + yoke + active counterweights) \[kg\].
    pub fn suspended_mass(&self) -> f64 {
        (1..NBODY).filter(|&b| self.bodies.active[b]).map(|b| self.bodies.mass[b]).sum()
    }
}
