//! Tugger lines: two horizontal tension-only lines from the boom to the lower block (eq. 4.29–4.35).
//!
//! The crane-side point moves with the crane tip scaled by φ_t = (H_c − H_pd − L_mh)/(H_c − H_pd)
//! (eq. 4.29–4.31): p_t = p_t,0 + φ_t·Δp_c, θ_t = φ_t·θ_c, mounting p_t + R(θ_t)(0, ±W_c/2, 0) (eq. 4.32).
//! The load on the crane is φ_t·f (eq. 4.34, virtual work). The winch holds the length: l₀ is set at the
//! start so that each line carries the pretension F_pre in the equilibrium ([`crate::equilibrium`]).

use nalgebra::Vector3;

use super::{add_block, add_force_global, rope_tension, Kinematics};
use crate::bodies::{euler_to_matrix, Mechanics, VecN, LB};

/// The two tugger lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuggers {
    /// Lines present.
    pub enabled: bool,
    /// Stiffness per line k_t [N/m].
    pub stiffness: f64,
    /// Damping per line c_t [N s/m].
    pub damping: f64,
    /// Unstretched length per line \[m\] (`[+y, −y]`).
    pub rest_length: [f64; 2],
    /// φ_t (eq. 4.29) [-].
    pub phi: f64,
    /// Nominal crane-side mountings in G \[m\] (centre ± W_c/2 along y).
    pub crane_centre: Vector3<f64>,
    /// Half width W_c/2 \[m\].
    pub crane_half_width: f64,
    /// Nominal crane-tip position in G \[m\] (Δp_c is measured from it).
    pub crane_tip_nominal: Vector3<f64>,
    /// Mountings on the lower block, H axes \[m\] (eq. 4.33).
    pub block_points: [Vector3<f64>; 2],
}

/// How the line tension is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TuggerLaw {
    /// Elastic tension-only spring (normal operation).
    Elastic,
    /// Constant tension (the winch pretensioning, used while solving the initial equilibrium) \[N\].
    Constant(f64),
}

impl Tuggers {
    fn crane_point(&self, m: &Mechanics, i: usize) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        self.crane_point_with(m, &euler_to_matrix(&(m.crane_angles * self.phi)), i)
    }

    fn crane_point_with(
        &self,
        m: &Mechanics,
        rt: &nalgebra::Matrix3<f64>,
        i: usize,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (p, r) = self.mount(rt, &m.position[crate::bodies::CRANE], i);
        let v = (m.lin(crate::bodies::CRANE) + m.ang(crate::bodies::CRANE).cross(&r)) * self.phi;
        (p, v, r)
    }

    /// Crane-side mounting of line `i` in G and its offset from the line centre, for a crane tip at `tip`
    /// with the tugger points' rotation `rt` = R(φ_t·angles).
    fn mount(&self, rt: &nalgebra::Matrix3<f64>, tip: &Vector3<f64>, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        let side = if i == 0 { 1.0 } else { -1.0 };
        let r = rt * Vector3::new(0.0, side * self.crane_half_width, 0.0); // eq. 4.31–4.32
        (self.crane_centre + (tip - self.crane_tip_nominal) * self.phi + r, r) // eq. 4.30
    }

    /// Crane-side mounting of line `i` (`0`: +y, `1`: −y) in G \[m\] for a crane tip at `tip` \[m\] with Euler
    /// angles `angles` \[rad\] (a published state's `bodies.crane_tip`): what the line's force acts between, for
    /// anyone drawing or checking the lines (eq. 4.30–4.32).
    pub fn crane_mount(&self, tip: &Vector3<f64>, angles: &Vector3<f64>, i: usize) -> Vector3<f64> {
        self.mount(&euler_to_matrix(&(angles * self.phi)), tip, i).0
    }

    /// Length of line `i` \[m\].
    pub fn length(&self, m: &Mechanics, kin: &Kinematics, i: usize) -> f64 {
        (self.crane_point(m, i).0 - kin.point(m, LB, &self.block_points[i])).norm()
    }

    /// Add the loads; `cut[i]` removes line i (fault). Returns the tensions `[+y, −y]` \[N\].
    pub fn apply(&self, m: &Mechanics, kin: &Kinematics, law: TuggerLaw, cut: [bool; 2], gen: &mut VecN) -> [f64; 2] {
        let mut t = [0.0; 2];
        if !self.enabled {
            return t;
        }
        let rt = euler_to_matrix(&(m.crane_angles * self.phi)); // θ_t = φ_t·θ_c (eq. 4.31)
        for i in 0..2 {
            if cut[i] {
                continue;
            }
            let (pa, va, ra) = self.crane_point_with(m, &rt, i);
            let pb = kin.point(m, LB, &self.block_points[i]); // eq. 4.33
            let l = pa - pb;
            let len = l.norm();
            let n = l / len;
            t[i] = match law {
                TuggerLaw::Elastic => {
                    let rate = n.dot(&(va - kin.point_velocity(m, LB, &self.block_points[i])));
                    rope_tension(self.stiffness, self.damping, len - self.rest_length[i], rate)
                }
                TuggerLaw::Constant(f) => f,
            };
            let f_b = n * t[i];
            add_force_global(gen, kin, LB, &f_b, &self.block_points[i]); // eq. 4.35
                                                                         // eq. 4.34: φ_t·f on the crane tip, moment of φ_t·f about the tip through the lever R(θ_t)(0, ±W_c/2, 0).
            let fc = -f_b * self.phi;
            add_block(gen, 0, &fc);
            add_block(gen, 3, &ra.cross(&fc));
        }
        t
    }
}
