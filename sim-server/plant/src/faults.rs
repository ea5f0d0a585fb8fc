//! Physical faults of the `[faults]` section (issue 7): tugger cut at t, stuck cylinder at t, gyroscope
//! spin-motor failure at t (spin momentum runs down with the configured time constant). The UQC slip model
//! is a joint property set at build time ([`crate::couplings::uqc`]). Any active fault raises
//! `flags.fault_active`.

use hmc_messages::scenario::faults::CylinderId;

use crate::integrator::PlantState;
use crate::PlantModel;

/// Which faults are active.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultState {
    /// Tugger line cut `[+y, −y]`.
    pub tugger_cut: [bool; 2],
    /// A cylinder is stuck.
    pub cylinder_stuck: bool,
    /// The gyroscope spin motors failed.
    pub spin_failed: bool,
}

impl FaultState {
    /// Any fault active.
    pub fn any(&self) -> bool {
        self.tugger_cut[0] || self.tugger_cut[1] || self.cylinder_stuck || self.spin_failed
    }
}

/// Activate faults whose time has come (called at the start of each exchange).
pub fn update(model: &PlantModel, s: &mut PlantState) {
    let f = &model.scenario.faults;
    let t = s.time;
    if let Some(tc) = f.tugger_cut_time {
        if t >= tc {
            s.faults.tugger_cut[f.tugger_cut_line as usize] = true;
        }
    }
    if let Some(ts) = f.cylinder_stuck_time {
        if t >= ts && !s.faults.cylinder_stuck {
            s.faults.cylinder_stuck = true;
            match f.cylinder_stuck {
                CylinderId::XyX => s.act.xy[0].stuck = true,
                CylinderId::XyY => s.act.xy[1].stuck = true,
                CylinderId::CogShift => s.act.cog.stuck = true,
            }
        }
    }
    if let Some(tg) = f.gyro_spin_failure_time {
        if t >= tg && model.gyroscope.is_some() {
            s.faults.spin_failed = true;
        }
    }
}
