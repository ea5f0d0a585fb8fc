//! COG shifting (AM5, AM5.B, HMC; section 2.4.5): one cylinder along y^h. Without counterweight (AM5) it
//! moves the yoke itself relative to the lower block; with counterweight (AM5.B, HMC) it moves the
//! counterweight. Same joint as the XY table (eq. 4.45–4.48) with the cylinder axis y^h only:
//! K = diag{k_uqc, k_h, k_uqc, k_uqc, k_uqc, k_uqc}, rest offset δ₀ + (0, d_cog, 0).

use hmc_messages::scenario::plant::{CylinderParams, UqcParams};
use nalgebra::Vector3;

use super::bushing::Bushing;

/// The joint between bodies `a` and `b` with a cylinder along y^h, limited to ±`force_limit` \[N\].
pub fn rail(
    (a, b): (usize, usize),
    cylinder: &CylinderParams,
    force_limit: f64,
    joint: &UqcParams,
    offset: Vector3<f64>,
) -> Bushing {
    Bushing::cylinders((a, b), [false, true, false], cylinder, force_limit, joint, offset)
}
