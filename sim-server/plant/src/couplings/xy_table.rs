//! XY table (AM1, eq. 4.45–4.50): cylinders in x^h, y^h between lower block and yoke,
//! K_h = diag{k_h, k_h, k_uqc, k_uqc, k_uqc, k_uqc}, D_h likewise (table E.3); rest offset δ₀ + u_h with
//! u_h = (d_x, d_y, 0) the piston positions (servo output). The counterweight cylinders (CWH) move the
//! counterweight by −u_h with the same K_h (eq. 4.48–4.50), so the suspended COG stays put.

use nalgebra::Vector3;

use super::bushing::{Bushing, DeflectionFrame};

/// The yoke (or counterweight) joint with cylinders along x^h and y^h.
#[allow(clippy::too_many_arguments)]
pub fn table(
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
        stiffness: [k_h, k_h, k_uqc, k_uqc, k_uqc, k_uqc],
        damping: [c_h, c_h, c_uqc, c_uqc, c_uqc, c_uqc],
        stiff: [false, false, true, true, true, true],
        limit: [f_max, f_max, inf, inf, inf, inf],
        offset,
        frame: DeflectionFrame::Body,
    }
}
