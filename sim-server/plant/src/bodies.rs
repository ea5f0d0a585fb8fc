//! The five bodies of the 6-DOF model (MODEL.md §2, appendix E) and the small rotation helpers.
//!
//! Generalised coordinates (30 velocities, [`NDOF`]):
//! - crane tip (index 0): a *linear* equivalent 6-DOF oscillator about its nominal pose (eq. 4.15): velocity
//!   of the tip in G and Euler-angle rates `θ̇_c`, with the diagonal equivalent mass M_c (translational masses
//!   differ per axis, so it is not a rigid body);
//! - lower block (1), blade + yoke (2), XY counterweight (3), COG counterweight (4): rigid bodies, each with
//!   the linear velocity **and** the angular velocity in its own body axes. In body axes the mass matrix is
//!   constant (m·I₃, diag I) and the Jacobian of the stiff joints is invariant under a common rotation of the
//!   suspended bodies, which is what lets the integrator keep one factorised implicit operator.
//!
//! A body whose mass is 0 in the configuration's column of table E.2 is *inactive*: it has no DOF (its
//! velocities stay 0, its rows are decoupled) and its published pose is carried rigidly by the lower block.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

/// Number of bodies.
pub const NBODY: usize = 5;
/// Number of mechanical velocity DOF (6 per body).
pub const NDOF: usize = 6 * NBODY;
/// Index of the crane tip.
pub const CRANE: usize = 0;
/// Index of the lower block (H).
pub const LB: usize = 1;
/// Index of the blade + yoke (B).
pub const BLADE: usize = 2;
/// Index of the XY-table counterweight.
pub const CW_XY: usize = 3;
/// Index of the COG-shifting counterweight.
pub const CW_COG: usize = 4;

/// A 30-vector over the mechanical DOF.
pub type VecN = SVector<f64, NDOF>;
/// A 30×30 matrix over the mechanical DOF.
pub type MatN = SMatrix<f64, NDOF, NDOF>;

/// Mass properties of the bodies of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySet {
    /// Mass of each rigid body \[kg\] (index 0, the crane, uses `crane_mass`).
    pub mass: [f64; NBODY],
    /// Principal inertia about the COG in body axes [kg m²].
    pub inertia: [Vector3<f64>; NBODY],
    /// Crane equivalent mass `[m_x, m_y, m_z, I_x, I_y, I_z]` (G axes) [kg, kg m²].
    pub crane_mass: [f64; 6],
    /// Whether the body has DOF in this configuration.
    pub active: [bool; NBODY],
}

impl BodySet {
    /// The diagonal of the (constant) generalised mass matrix; inactive bodies get 1 (their forces are 0).
    pub fn mass_diagonal(&self) -> VecN {
        let mut m = VecN::zeros();
        for k in 0..6 {
            m[k] = self.crane_mass[k];
        }
        for b in 1..NBODY {
            for k in 0..3 {
                m[6 * b + k] = if self.active[b] { self.mass[b] } else { 1.0 };
                m[6 * b + 3 + k] = if self.active[b] { self.inertia[b][k] } else { 1.0 };
            }
        }
        m
    }
}

/// Positions and velocities of all bodies (the mechanical part of the plant state).
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanics {
    /// Reference-point position in G \[m\] (crane: tip; others: COG).
    pub position: [Vector3<f64>; NBODY],
    /// Orientation body → G of the rigid bodies (index 0 unused: see `crane_angles`).
    pub attitude: [UnitQuaternion<f64>; NBODY],
    /// Crane-tip rotation about its nominal pose as Euler angles `[α, β, γ]` \[rad\] (linear model).
    pub crane_angles: Vector3<f64>,
    /// Generalised velocities (see module doc) [m/s, rad/s].
    pub velocity: VecN,
}

impl Mechanics {
    /// Rotation matrix body → G of body `b` (crane: from its Euler angles).
    pub fn rotation(&self, b: usize) -> Matrix3<f64> {
        if b == CRANE {
            euler_to_matrix(&self.crane_angles)
        } else {
            self.attitude[b].to_rotation_matrix().into_inner()
        }
    }
    /// Linear velocity block of body `b` (G for the crane, body axes otherwise).
    pub fn lin(&self, b: usize) -> Vector3<f64> {
        self.velocity.fixed_rows::<3>(6 * b).into_owned()
    }
    /// Angular velocity block of body `b` (Euler rates for the crane, body axes otherwise).
    pub fn ang(&self, b: usize) -> Vector3<f64> {
        self.velocity.fixed_rows::<3>(6 * b + 3).into_owned()
    }
}

/// R = R3(γ)·R1(α)·R2(β) of Euler angles `[α, β, γ]` (eq. 5.5).
pub fn euler_to_matrix(e: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = e[0].sin_cos();
    let (sb, cb) = e[1].sin_cos();
    let (sg, cg) = e[2].sin_cos();
    let rz = Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
    let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
    rz * rx * ry
}

/// Euler angles `[α, β, γ]` of R = R3(γ)·R1(α)·R2(β) (inverse of [`euler_to_matrix`], |α| < 90°).
pub fn matrix_to_euler(r: &Matrix3<f64>) -> Vector3<f64> {
    let alpha = r[(2, 1)].clamp(-1.0, 1.0).asin();
    let beta = (-r[(2, 0)]).atan2(r[(2, 2)]);
    let gamma = (-r[(0, 1)]).atan2(r[(1, 1)]);
    Vector3::new(alpha, beta, gamma)
}

/// Small-angle rotation vector of a rotation matrix close to identity: vee((R − Rᵀ)/2) (= axis·sin angle).
pub fn small_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5
}

/// Rotation about z by `a` \[rad\].
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Inertia of a solid cube of mass `m` and density `rho` about its centre (each axis m·a²/6) [kg m²].
pub fn cube_inertia(m: f64, rho: f64) -> f64 {
    if m <= 0.0 {
        return 0.0;
    }
    let a = (m / rho).cbrt();
    m * a * a / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trips_and_matches_eq_5_5() {
        // Exact inverse up to rounding: 1e-12 rad.
        let e = Vector3::new(0.1, -0.2, 0.7);
        let r = euler_to_matrix(&e);
        assert!((matrix_to_euler(&r) - e).norm() < 1e-12);
        // R is orthonormal.
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        // Pure yaw rotates x towards y (right-handed, z up).
        let ry = euler_to_matrix(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        assert!((ry * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }
}
