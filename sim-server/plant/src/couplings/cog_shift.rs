//! COG shifting (AM5, AM5.B, HMC; section 2.4.5): one cylinder along y^h. Without counterweight (AM5) it
//! moves the yoke itself relative to the lower block; with counterweight (AM5.B, HMC) it moves the
//! counterweight. Same joint as the XY table (eq. 4.45–4.48) with the cylinder axis y^h only:
//! K = diag{k_uqc, k_h, k_uqc, k_uqc, k_uqc, k_uqc}, rest offset δ₀ + (0, d_cog, 0).

/// The cylinder axis of [`crate::couplings::bushing::Bushing::cylinders`]: y^h.
pub const CYLINDER_AXES: [bool; 3] = [false, true, false];
