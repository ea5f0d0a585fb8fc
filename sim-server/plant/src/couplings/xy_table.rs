//! XY table (AM1, eq. 4.45–4.50): cylinders in x^h, y^h between lower block and yoke,
//! K_h = diag{k_h, k_h, k_uqc, k_uqc, k_uqc, k_uqc}, D_h likewise (table E.3); rest offset δ₀ + u_h with
//! u_h = (d_x, d_y, 0) the piston positions (servo output). The counterweight cylinders (CWH) move the
//! counterweight by −u_h with the same K_h (eq. 4.48–4.50), so the suspended COG stays put.

/// The cylinder axes of [`crate::couplings::bushing::Bushing::cylinders`]: x^h and y^h.
pub const CYLINDER_AXES: [bool; 3] = [true, true, false];
