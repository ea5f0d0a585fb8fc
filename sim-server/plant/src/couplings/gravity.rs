//! Gravity on the suspended bodies (eq. 4.66–4.68): f = R(θ)ᵀ(0, 0, −M g) at each COG. The crane tip's
//! own weight is part of its equivalent model (static preload, [`crate::equilibrium`]).

use nalgebra::Vector3;

use super::{add_block, Kinematics};
use crate::bodies::{BodySet, VecN, NBODY};

/// Add the weight of every active rigid body.
pub fn apply(bodies: &BodySet, g: f64, kin: &Kinematics, gen: &mut VecN) {
    for b in 1..NBODY {
        if bodies.active[b] {
            let f = kin.rot[b].transpose() * Vector3::new(0.0, 0.0, -bodies.mass[b] * g);
            add_block(gen, 6 * b, &f);
        }
    }
}
