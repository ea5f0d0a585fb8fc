//! Main hoist: two 6-fall bundles as tension-only springs between the crane tip and the lower block
//! (eq. 4.19–4.28). Crane side at (0, ±W_lb/2, 0)^c, LB side at (0, ±W_lb/2, h_mh)^h (table E.3).
//! The unstretched length l₀ of each bundle is set by [`crate::equilibrium`] so that the initial pose is
//! static equilibrium.

use nalgebra::Vector3;

use super::{add_force_global, rope_tension, Kinematics};
use crate::bodies::{Mechanics, VecN, CRANE, LB};

/// The two hoist bundles.
#[derive(Debug, Clone, PartialEq)]
pub struct MainHoist {
    /// Stiffness per bundle k_mh [N/m].
    pub stiffness: f64,
    /// Damping per bundle c_mh [N s/m].
    pub damping: f64,
    /// Unstretched length per bundle l₀ \[m\] (`[+y, −y]`).
    pub rest_length: [f64; 2],
    /// Mountings on the crane tip, C axes \[m\].
    pub crane_points: [Vector3<f64>; 2],
    /// Mountings on the lower block, H axes \[m\].
    pub block_points: [Vector3<f64>; 2],
}

impl MainHoist {
    /// Length |l_AB| of bundle `i` \[m\] (eq. 4.21).
    pub fn length(&self, m: &Mechanics, kin: &Kinematics, i: usize) -> f64 {
        (kin.point(m, CRANE, &self.crane_points[i]) - kin.point(m, LB, &self.block_points[i])).norm()
    }

    /// Add the loads on crane tip and lower block; returns the tensions `[+y, −y]` \[N\].
    pub fn apply(&self, m: &Mechanics, kin: &Kinematics, gen: &mut VecN) -> [f64; 2] {
        let mut t = [0.0; 2];
        for i in 0..2 {
            let pa = kin.point(m, CRANE, &self.crane_points[i]); // eq. 4.25
            let pb = kin.point(m, LB, &self.block_points[i]); // eq. 4.26
            let l = pa - pb; // eq. 4.21
            let len = l.norm();
            let n = l / len;
            let rate = n.dot(
                &(kin.point_velocity(m, CRANE, &self.crane_points[i])
                    - kin.point_velocity(m, LB, &self.block_points[i])),
            );
            t[i] = rope_tension(self.stiffness, self.damping, len - self.rest_length[i], rate); // eq. 4.19, 4.22, 4.23
            let f_b = n * t[i]; // pulls the block towards the tip
            add_force_global(gen, kin, LB, &f_b, &self.block_points[i]); // eq. 4.28
            add_force_global(gen, kin, CRANE, &(-f_b), &self.crane_points[i]); // eq. 4.20, 4.27
        }
        t
    }
}
