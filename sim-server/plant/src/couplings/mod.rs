//! Couplings between the bodies, one file each with the study's equation numbers.
//!
//! Every coupling adds its loads to a generalised-force vector over [`crate::bodies::NDOF`] (body-axes
//! force and moment about the COG for the rigid bodies, G-axes force and moment for the crane tip).
//! The lower-block ↔ yoke/counterweight joints (UQC, XY table, COG shift, power swivel) are all the same
//! six-axis spring-damper ("bushing", eq. 4.39–4.50) with different stiffness, damping and rest pose; it is
//! implemented once in [`bushing`].

pub mod bushing;
pub mod cog_shift;
pub mod gravity;
pub mod main_hoist;
pub mod power_swivel;
pub mod tugger;
pub mod uqc;
pub mod xy_table;

use nalgebra::{Matrix3, Vector3};

use crate::bodies::{Mechanics, VecN, CRANE, NBODY};

/// Rotation matrices of the current pose, computed once per force evaluation.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// Rotation body → G of every body (crane: from its Euler angles).
    pub rot: [Matrix3<f64>; NBODY],
}

impl Kinematics {
    /// Rotations of `m`.
    pub fn new(m: &Mechanics) -> Self {
        Self { rot: std::array::from_fn(|b| m.rotation(b)) }
    }

    /// Position in G of point `r` (body axes) of body `b`.
    pub fn point(&self, m: &Mechanics, b: usize, r: &Vector3<f64>) -> Vector3<f64> {
        m.position[b] + self.rot[b] * r
    }

    /// Velocity in G of point `r` (body axes) of rigid body `b`.
    pub fn point_velocity(&self, m: &Mechanics, b: usize, r: &Vector3<f64>) -> Vector3<f64> {
        if b == CRANE {
            let rg = self.rot[b] * r;
            m.lin(b) + m.ang(b).cross(&rg)
        } else {
            self.rot[b] * (m.lin(b) + m.ang(b).cross(r))
        }
    }
}

/// Add a force `f` given in G, acting at point `r` (body axes of `b`; crane: G-axes lever from the tip).
pub fn add_force_global(gen: &mut VecN, kin: &Kinematics, b: usize, f: &Vector3<f64>, r: &Vector3<f64>) {
    if b == CRANE {
        let rg = kin.rot[b] * r;
        add_block(gen, 0, f);
        add_block(gen, 3, &rg.cross(f));
    } else {
        let fb = kin.rot[b].transpose() * f;
        add_block(gen, 6 * b, &fb);
        add_block(gen, 6 * b + 3, &r.cross(&fb));
    }
}

/// Add a force and moment given in body axes of rigid body `b` (moment about the COG).
pub fn add_wrench_body(gen: &mut VecN, b: usize, f: &Vector3<f64>, m: &Vector3<f64>) {
    add_block(gen, 6 * b, f);
    add_block(gen, 6 * b + 3, m);
}

/// Add `v` to the 3 entries of `gen` from `at`.
pub fn add_block(gen: &mut VecN, at: usize, v: &Vector3<f64>) {
    gen[at] += v[0];
    gen[at + 1] += v[1];
    gen[at + 2] += v[2];
}

/// Tension of a tension-only line (eq. 4.19–4.23): κ(δ)·(k δ + c δ̇), clamped at 0 so that a slackening
/// line never pushes (the study's form can go negative while δ > 0 and δ̇ ≪ 0; a rope cannot).
pub fn rope_tension(k: f64, c: f64, stretch: f64, stretch_rate: f64) -> f64 {
    if stretch <= 0.0 {
        0.0
    } else {
        (k * stretch + c * stretch_rate).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slack_rope_carries_zero_force_never_compression() {
        // Exact: the law is piecewise, 0 is returned, not a small number.
        assert_eq!(rope_tension(1e6, 1e5, -0.01, 0.0), 0.0);
        assert_eq!(rope_tension(1e6, 1e5, -0.01, -5.0), 0.0);
        assert_eq!(rope_tension(1e6, 1e5, 0.01, -1.0), 0.0); // fast slackening: no push
        assert_eq!(rope_tension(1e6, 1e5, 0.01, 0.0), 1e4);
    }
}
