//! COG shifting (AM5, AM5.B, HMC; section 2.4.5): one cylinder along y^h. Without counterweight (AM5) it
//! moves the yoke itself relative to the lower block; with counterweight (AM5.B, HMC) it moves the
//! counterweight. Same joint as the XY table (eq. 4.45–4.48) with the cylinder axis y^h only:
//! K = diag{k_uqc, k_h, k_uqc, k_uqc, k_uqc, k_uqc}, rest offset δ₀ + (0, d_cog, 0).

use nalgebra::Vector3;

use super::bushing::{Bushing, DeflectionFrame};

/// The joint with a cylinder along y^h.
#[allow(clippy::too_many_arguments)]
pub fn rail(
    a: usize,
    b: usize,
    k_h: f64,
    c_h: f64,
    k_uqc: f64,
    c_uqc: f64,
    f_max: f64,
    offset: Vector3<f64>,
) -> Bushing {
    let inf = f64::INFINITY;
    Bushing {
        a,
        b,
        stiffness: [k_uqc, k_h, k_uqc, k_uqc, k_uqc, k_uqc],
        damping: [c_uqc, c_h, c_uqc, c_uqc, c_uqc, c_uqc],
        stiff: [true, false, true, true, true, true],
        limit: [inf, f_max, inf, inf, inf, inf],
        offset,
        frame: DeflectionFrame::Body,
    }
}
