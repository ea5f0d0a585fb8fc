//! Static-equilibrium start: instead of the study's 400 s settling transient, the initial pose is solved so
//! that a run without wind starts at rest.
//!
//! 1. Hoist: l₀ = |mount distance| − T/k_mh with T = M_tot·g/2 per bundle at the nominal pose (table E.3).
//! 2. Crane tip: the equivalent spring's preload is the static hoist + tugger load at the nominal tip pose
//!    (the tip's nominal position is its loaded position).
//! 3. Tuggers: while solving, each line is a constant-tension member F_pre (the winch pretensioning); once
//!    the pose is found, l₀ = length − F_pre/k_t, so the elastic line carries exactly F_pre there.
//! 4. Newton–Raphson on the 30 generalised positions (numerical Jacobian, central differences) until the
//!    generalised force vanishes (max |f| ≲ 10⁻⁶ of the weight).
//! 5. (choice) The solved system is translated rigidly so that the blade COG is at its table-E.3 position
//!    (the crane operator places the blade at the hub); the crane tip therefore sits ≈ 1.2 m further out
//!    than table E.3 says, which is the lean the tugger pretension causes.

use crate::actuators::ActuatorState;
use crate::bodies::{MatN, Mechanics, VecN, NBODY, NDOF};
use crate::couplings::tugger::TuggerLaw;
use crate::couplings::Kinematics;
use crate::faults::FaultState;
use crate::integrator::{forces, retract, Environment};
use crate::{PlantError, PlantModel};

fn residual(model: &PlantModel, m: &Mechanics, law: TuggerLaw, gen: &mut VecN) {
    forces(model, m, &ActuatorState::default(), &Environment::default(), law, &FaultState::default(), gen);
    for b in 1..NBODY {
        if !model.bodies.active[b] {
            for k in 0..6 {
                gen[6 * b + k] = 0.0;
            }
        }
    }
}

/// Solve the equilibrium starting from `mech`; sets the hoist and tugger rest lengths and the crane preload
/// in `model`. Returns the pose and the final residual max |f| [N, N m].
pub fn solve(model: &mut PlantModel, mut mech: Mechanics, pretension: f64) -> Result<(Mechanics, f64), PlantError> {
    let g = model.gravity;
    let weight = model.suspended_mass() * g;
    let kin = Kinematics::new(&mech);
    for i in 0..2 {
        let l = model.hoist.length(&mech, &kin, i);
        model.hoist.rest_length[i] = l - weight / 2.0 / model.hoist.stiffness;
        if model.hoist.rest_length[i] <= 0.0 {
            return Err(PlantError::Equilibrium("main hoist stretch exceeds its length (stiffness too low)".into()));
        }
    }
    let law = TuggerLaw::Constant(pretension);
    let mut gen = VecN::zeros();
    model.crane_preload = [0.0; 6];
    residual(model, &mech, law, &mut gen);
    for k in 0..6 {
        model.crane_preload[k] = -gen[k];
    }
    let scale = weight.max(1.0);
    let mut best = f64::INFINITY;
    for _iter in 0..60 {
        residual(model, &mech, law, &mut gen);
        let r = gen.amax();
        best = r;
        if r < 1e-9 * scale {
            break;
        }
        let mut j = MatN::zeros();
        let mut fp = VecN::zeros();
        let mut fm = VecN::zeros();
        let eps = 1e-6;
        for c in 0..NDOF {
            let mut dx = VecN::zeros();
            dx[c] = eps;
            let mut mp = mech.clone();
            retract(model, &mut mp, &dx);
            residual(model, &mp, law, &mut fp);
            let mut mm = mech.clone();
            retract(model, &mut mm, &(-dx));
            residual(model, &mm, law, &mut fm);
            j.set_column(c, &((fp - fm) / (2.0 * eps)));
        }
        for b in 1..NBODY {
            if !model.bodies.active[b] {
                for i in 6 * b..6 * b + 6 {
                    j[(i, i)] = 1.0;
                }
            }
        }
        let dx = j.lu().solve(&(-gen)).ok_or_else(|| {
            PlantError::Equilibrium("singular stiffness matrix (a DOF without restoring force?)".into())
        })?;
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(PlantError::Equilibrium("Newton step is not finite".into()));
        }
        retract(model, &mut mech, &dx);
        if dx.amax() < 1e-13 {
            residual(model, &mech, law, &mut gen);
            best = gen.amax();
            break;
        }
    }
    if best > 1e-6 * scale {
        return Err(PlantError::Equilibrium(format!(
            "residual {best:.3e} after Newton iterations (weight {weight:.3e} N)"
        )));
    }
    // (choice) The crane places the blade: the whole solved system (bodies, crane tip and its nominal pose,
    // boom-side tugger mountings) is translated so that the blade COG sits exactly at its table-E.3
    // position, the root at p_hub. A translation keeps the equilibrium (gravity is uniform). Without it the
    // 2 × 40 kN tugger pretension would hang the load ≈ 1.2 m towards the crane.
    let shift = (model.root_target - model.root_in_blade) - mech.position[crate::bodies::BLADE];
    for p in mech.position.iter_mut() {
        *p += shift;
    }
    model.crane_nominal += shift;
    model.tuggers.crane_centre += shift;
    model.tuggers.crane_tip_nominal += shift;
    // Bodies without DOF ride with the lower block.
    place_passive(model, &mut mech);
    let kin = Kinematics::new(&mech);
    for i in 0..2 {
        let l = model.tuggers.length(&mech, &kin, i);
        model.tuggers.rest_length[i] = l - pretension / model.tuggers.stiffness;
    }
    residual(model, &mech, TuggerLaw::Elastic, &mut gen);
    Ok((mech, gen.amax()))
}

/// Put inactive bodies at their nominal offset from the lower block.
pub fn place_passive(model: &PlantModel, m: &mut Mechanics) {
    for b in 2..NBODY {
        if !model.bodies.active[b] {
            m.attitude[b] = m.attitude[crate::bodies::LB];
            m.position[b] = m.position[crate::bodies::LB] + m.attitude[crate::bodies::LB] * model.body_offsets[b];
        }
    }
}
