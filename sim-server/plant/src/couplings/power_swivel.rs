//! Power swivel (AM2, eq. 4.38, 4.42): the UQC with its rotation about z^h driven through the
//! motor-gearbox, K_ps = diag{k_uqc ×5, k_gb}, D_ps = diag{c_uqc ×5, c_gb}; the rest angle is the motor
//! angle θ_m and the damping acts on θ̇_m − δ̇ (eq. 4.42).

use nalgebra::Vector3;

use super::bushing::{Bushing, DeflectionFrame};
use crate::bodies::{BLADE, LB};

/// The swivel joint.
pub fn swivel(k_uqc: f64, c_uqc: f64, k_gb: f64, c_gb: f64, offset: Vector3<f64>) -> Bushing {
    Bushing {
        a: LB,
        b: BLADE,
        stiffness: [k_uqc, k_uqc, k_uqc, k_uqc, k_uqc, k_gb],
        damping: [c_uqc, c_uqc, c_uqc, c_uqc, c_uqc, c_gb],
        stiff: [true, true, true, true, true, false],
        limit: [f64::INFINITY; 6],
        offset,
        frame: DeflectionFrame::Body,
    }
}
