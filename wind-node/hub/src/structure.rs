//! The tower and monopile as an Euler–Bernoulli beam, clamped at the mudline, with the rotor-nacelle assembly
//! (RNA) and the transition piece as rigid masses; its first bending mode in each plane (fore-aft: rotor axis,
//! G x; side-side: G y).
//!
//! Finite elements (cubic Hermite, consistent mass, geometric stiffness of the weight carried above each
//! element, as ElastoDyn's gravity softening), generalised eigenproblem K φ = ω² M φ solved through the
//! Cholesky factor of M. Below MSL the mass per length carries the flooded interior (to `FILL_LEVEL`) and the
//! Morison added mass C_a·ρ_w·πD²/4. The RNA's parts sit at their centres of mass (nacelle, hub, the
//! installed blades), so their offsets couple tower-top translation and rotation; the rotary inertias of the
//! nacelle and blades about their own centres are left out (not in the reference data / second order).
//!
//! Each mode is scaled to a unit horizontal displacement of the hub centre, so its modal coordinate *is* the
//! hub's displacement in that plane.

use nalgebra::{DMatrix, DVector};

use crate::params as p;
use crate::HubError;

/// Bending plane of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Along the rotor axis (G x).
    ForeAft,
    /// Across it (G y).
    SideSide,
}

/// A rigid point mass on the tower top: mass [kg], position from the tower top `[along the plane, up]` [m],
/// own rotary inertia about the bending axis [kg m²].
#[derive(Debug, Clone, Copy)]
struct TopMass {
    mass: f64,
    along: f64,
    up: f64,
    inertia: f64,
}

/// A beam of elements with their properties.
#[derive(Debug, Clone)]
pub struct Beam {
    /// Node heights above MSL, from the mudline up \[m\].
    pub z: Vec<f64>,
    /// Per element: bending stiffness EI [N m²].
    pub ei: Vec<f64>,
    /// Per element: mass per length including flooded water and added mass [kg/m].
    pub mass_per_length: Vec<f64>,
    /// Per element: structural mass per length (steel and outfitting) [kg/m], for the weight it carries.
    pub weight_per_length: Vec<f64>,
    /// Point masses at nodes: (node, mass \[kg\], rotary inertia [kg m²]).
    pub node_masses: Vec<(usize, f64, f64)>,
}

/// One bending mode, scaled to a unit horizontal hub displacement.
#[derive(Debug, Clone)]
pub struct Mode {
    /// Plane of the mode.
    pub plane: Plane,
    /// Natural frequency ω [rad/s].
    pub omega: f64,
    /// Modal mass for the hub-displacement coordinate \[kg\].
    pub modal_mass: f64,
    /// Horizontal modal displacement at each node (1 at the hub) [-].
    pub shape: Vec<f64>,
    /// Node heights \[m\] (same as the beam's).
    pub z: Vec<f64>,
    /// Hub vertical displacement per unit hub horizontal displacement [-] (tower-top rotation × overhang).
    pub hub_vertical: f64,
}

impl Mode {
    /// Natural frequency \[Hz\].
    pub fn frequency_hz(&self) -> f64 {
        self.omega / (2.0 * std::f64::consts::PI)
    }
    /// Modal stiffness k = ω²·m [N/m].
    pub fn modal_stiffness(&self) -> f64 {
        self.omega * self.omega * self.modal_mass
    }
}

fn interp(table: &[[f64; 3]], x: f64, col: usize) -> f64 {
    let i = table.iter().rposition(|r| r[0] <= x).unwrap_or(0).min(table.len() - 2);
    let (a, b) = (&table[i], &table[i + 1]);
    let w = if b[0] > a[0] { ((x - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0) } else { 0.0 };
    a[col] + w * (b[col] - a[col])
}

/// Outer diameter of the structure at height `z` above MSL \[m\] (monopile below the tower base).
pub fn diameter(z: f64) -> f64 {
    if z <= p::TOWER_BASE_HEIGHT {
        return p::MONOPILE_DIAMETER;
    }
    let f = (z - p::TOWER_BASE_HEIGHT) / (p::TOWER_TOP_HEIGHT - p::TOWER_BASE_HEIGHT);
    let t: Vec<[f64; 3]> = p::TOWER_DIAMETER.iter().map(|r| [r[0], r[1], 0.0]).collect();
    interp(&t, f, 1)
}

impl Beam {
    /// The IEA 15 MW monopile and tower with `monopile_elements` and `tower_elements` elements.
    pub fn iea15mw(monopile_elements: usize, tower_elements: usize) -> Self {
        let mut z = Vec::new();
        let bottom = -p::WATER_DEPTH;
        for i in 0..=monopile_elements {
            z.push(bottom + (p::TOWER_BASE_HEIGHT - bottom) * i as f64 / monopile_elements as f64);
        }
        for i in 1..=tower_elements {
            z.push(
                p::TOWER_BASE_HEIGHT + (p::TOWER_TOP_HEIGHT - p::TOWER_BASE_HEIGHT) * i as f64 / tower_elements as f64,
            );
        }
        let (mut ei, mut mass, mut weight) = (Vec::new(), Vec::new(), Vec::new());
        for e in 0..z.len() - 1 {
            let zm = 0.5 * (z[e] + z[e + 1]);
            if zm < p::TOWER_BASE_HEIGHT {
                let seg = (((zm - bottom) / p::MONOPILE_SEGMENT) as usize).min(p::MONOPILE_THICKNESS.len() - 1);
                let (d, t) = (p::MONOPILE_DIAMETER, p::MONOPILE_THICKNESS[seg]);
                let di = d - 2.0 * t;
                let pi = std::f64::consts::PI;
                ei.push(p::STEEL_E * pi / 64.0 * (d.powi(4) - di.powi(4)));
                let steel = p::STEEL_DENSITY * pi / 4.0 * (d * d - di * di);
                let mut m = steel;
                if zm < p::FILL_LEVEL {
                    m += p::WATER_DENSITY * pi / 4.0 * di * di;
                }
                if zm < 0.0 {
                    m += p::MORISON_CA * p::WATER_DENSITY * pi / 4.0 * d * d;
                }
                mass.push(m);
                weight.push(steel);
            } else {
                let f = (zm - p::TOWER_BASE_HEIGHT) / (p::TOWER_TOP_HEIGHT - p::TOWER_BASE_HEIGHT);
                ei.push(interp(&p::TOWER_STATIONS, f, 2));
                let m = interp(&p::TOWER_STATIONS, f, 1);
                mass.push(m);
                weight.push(m);
            }
        }
        let tp = z.iter().position(|&h| (h - p::TOWER_BASE_HEIGHT).abs() < 1e-9).unwrap_or(monopile_elements);
        Self {
            z,
            ei,
            mass_per_length: mass,
            weight_per_length: weight,
            node_masses: vec![(tp, p::TRANSITION_PIECE_MASS, p::TRANSITION_PIECE_INERTIA)],
        }
    }

    /// A uniform cantilever (for the analytic checks): length `l`, `elements`, EI, mass per length.
    pub fn uniform(l: f64, elements: usize, ei: f64, mass_per_length: f64) -> Self {
        Self {
            z: (0..=elements).map(|i| l * i as f64 / elements as f64).collect(),
            ei: vec![ei; elements],
            mass_per_length: vec![mass_per_length; elements],
            weight_per_length: vec![0.0; elements],
            node_masses: Vec::new(),
        }
    }
}

/// The parts of the rotor-nacelle assembly in `plane` with `installed_blades` on the hub. The blade being
/// installed points along +y from the hub (its root is the study's target); the installed ones sit at ±120°
/// from it in the rotor plane (y–z).
fn rna(plane: Plane, installed_blades: u32) -> (Vec<TopMass>, f64) {
    let [hx, hz] = p::HUB_OFFSET;
    let [nx, nz] = p::NACELLE_CM;
    let mut parts = vec![TopMass { mass: p::YAW_BEARING_MASS, along: 0.0, up: 0.0, inertia: 0.0 }];
    let r = p::HUB_RADIUS + p::BLADE_CM_FROM_ROOT;
    let blade_angles: &[f64] = match installed_blades {
        0 => &[],
        1 => &[120.0],
        _ => &[120.0, -120.0],
    };
    match plane {
        Plane::ForeAft => {
            parts.push(TopMass { mass: p::NACELLE_MASS, along: nx, up: nz, inertia: 0.0 });
            parts.push(TopMass { mass: p::HUB_MASS, along: hx, up: hz, inertia: 0.0 });
            for a in blade_angles {
                // Rotation about the lateral axis y: the blade's lever is (x, z).
                parts.push(TopMass { mass: p::BLADE_MASS, along: hx, up: hz + r * a.to_radians().sin(), inertia: 0.0 });
            }
            (parts, hx)
        }
        Plane::SideSide => {
            parts.push(TopMass { mass: p::NACELLE_MASS, along: 0.0, up: nz, inertia: 0.0 });
            parts.push(TopMass { mass: p::HUB_MASS, along: 0.0, up: hz, inertia: p::HUB_INERTIA });
            for a in blade_angles {
                let rad = a.to_radians();
                parts.push(TopMass { mass: p::BLADE_MASS, along: r * rad.cos(), up: hz + r * rad.sin(), inertia: 0.0 });
            }
            (parts, 0.0)
        }
    }
}

/// Assemble and solve: the first mode of `beam` with `top` masses at its last node, scaled so that the
/// horizontal displacement at height `hub_up` above the top node is 1. `hub_along`: the hub's offset along the
/// plane (for its vertical motion).
fn first_mode(
    beam: &Beam,
    top: &[TopMass],
    hub_up: f64,
    hub_along: f64,
    gravity: f64,
    plane: Plane,
) -> Result<Mode, HubError> {
    let nn = beam.z.len();
    let ndof = 2 * nn;
    let mut k = DMatrix::<f64>::zeros(ndof, ndof);
    let mut m = DMatrix::<f64>::zeros(ndof, ndof);
    // Axial compression of each element: the weight of everything above its middle.
    let top_mass: f64 = top.iter().map(|t| t.mass).sum();
    let ne = nn - 1;
    let mut above = vec![0.0; ne];
    let mut acc = top_mass + beam.node_masses.iter().filter(|(n, _, _)| *n == nn - 1).map(|(_, m, _)| m).sum::<f64>();
    for e in (0..ne).rev() {
        let l = beam.z[e + 1] - beam.z[e];
        above[e] = acc + 0.5 * beam.weight_per_length[e] * l;
        acc += beam.weight_per_length[e] * l
            + beam.node_masses.iter().filter(|(n, _, _)| *n == e).map(|(_, m, _)| m).sum::<f64>();
    }
    for e in 0..ne {
        let l = beam.z[e + 1] - beam.z[e];
        let (ei, mu, n) = (beam.ei[e], beam.mass_per_length[e], above[e] * gravity);
        let ke = [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
        ];
        let kg = [
            [36.0, 3.0 * l, -36.0, 3.0 * l],
            [3.0 * l, 4.0 * l * l, -3.0 * l, -l * l],
            [-36.0, -3.0 * l, 36.0, -3.0 * l],
            [3.0 * l, -l * l, -3.0 * l, 4.0 * l * l],
        ];
        let me = [
            [156.0, 22.0 * l, 54.0, -13.0 * l],
            [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
            [54.0, 13.0 * l, 156.0, -22.0 * l],
            [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
        ];
        for a in 0..4 {
            for b in 0..4 {
                let (i, j) = (2 * e + a, 2 * e + b);
                k[(i, j)] += ei / l.powi(3) * ke[a][b] - n / (30.0 * l) * kg[a][b];
                m[(i, j)] += mu * l / 420.0 * me[a][b];
            }
        }
    }
    for &(node, mass, inertia) in &beam.node_masses {
        m[(2 * node, 2 * node)] += mass;
        m[(2 * node + 1, 2 * node + 1)] += inertia;
    }
    let (w, t) = (2 * (nn - 1), 2 * (nn - 1) + 1);
    for part in top {
        // Horizontal motion of the part: u + θ·up; vertical: −θ·along.
        m[(w, w)] += part.mass;
        m[(w, t)] += part.mass * part.up;
        m[(t, w)] += part.mass * part.up;
        m[(t, t)] += part.mass * (part.up * part.up + part.along * part.along) + part.inertia;
    }
    // Clamp the base (remove node 0's two DOFs).
    let free: Vec<usize> = (2..ndof).collect();
    let kf = k.select_rows(&free).select_columns(&free);
    let mf = m.select_rows(&free).select_columns(&free);
    let chol =
        mf.clone().cholesky().ok_or_else(|| HubError::Structure("mass matrix is not positive definite".into()))?;
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or_else(|| HubError::Structure("mass factor is singular".into()))?;
    let a = &linv * &kf * linv.transpose();
    let a = 0.5 * (&a + a.transpose());
    let eig = a.symmetric_eigen();
    let (idx, lambda) = eig
        .eigenvalues
        .iter()
        .copied()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .ok_or_else(|| HubError::Structure("no eigenvalues".into()))?;
    if lambda <= 0.0 {
        return Err(HubError::Structure(format!("first eigenvalue {lambda} ≤ 0: the tower buckles under its weight")));
    }
    let y: DVector<f64> = eig.eigenvectors.column(idx).into_owned();
    let phi_free = linv.transpose() * y;
    let mut phi = DVector::<f64>::zeros(ndof);
    for (i, &d) in free.iter().enumerate() {
        phi[d] = phi_free[i];
    }
    let hub = phi[w] + phi[t] * hub_up;
    if hub.abs() < 1e-12 {
        return Err(HubError::Structure("the first mode does not move the hub".into()));
    }
    phi /= hub;
    let modal_mass = (phi.transpose() * &m * &phi)[(0, 0)];
    Ok(Mode {
        plane,
        omega: lambda.sqrt(),
        modal_mass,
        shape: (0..nn).map(|i| phi[2 * i]).collect(),
        z: beam.z.clone(),
        hub_vertical: -phi[t] * hub_along,
    })
}

/// The first fore-aft and side-side modes of the IEA 15 MW tower on its monopile with `installed_blades`
/// on the hub (parked, feathered rotor: the RNA is rigid).
pub fn iea15mw_modes(installed_blades: u32) -> Result<(Mode, Mode), HubError> {
    let beam = Beam::iea15mw(p::MONOPILE_ELEMENTS, p::TOWER_ELEMENTS);
    let hub_up = p::HUB_OFFSET[1];
    let (fa_parts, fa_along) = rna(Plane::ForeAft, installed_blades);
    let (ss_parts, _) = rna(Plane::SideSide, installed_blades);
    let fa = first_mode(&beam, &fa_parts, hub_up, fa_along, p::GRAVITY, Plane::ForeAft)?;
    let ss = first_mode(&beam, &ss_parts, hub_up, 0.0, p::GRAVITY, Plane::SideSide)?;
    Ok((fa, ss))
}

/// First mode of a bare `beam` (no top mass, no gravity), scaled to a unit tip displacement: for the checks
/// against the analytic cantilever.
pub fn bare_first_mode(beam: &Beam, tip_mass: f64) -> Result<Mode, HubError> {
    let top = [TopMass { mass: tip_mass, along: 0.0, up: 0.0, inertia: 0.0 }];
    first_mode(beam, &top, 0.0, 0.0, 0.0, Plane::ForeAft)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_cantilever_has_the_analytic_first_frequency() {
        // ω₁ = (1.8751)²·√(EI/(μL⁴)) (Euler–Bernoulli cantilever; Blevins, Formulas for natural frequency, tab. 8-1).
        let (l, ei, mu) = (100.0, 2.0e11, 5000.0);
        let mode = bare_first_mode(&Beam::uniform(l, 20, ei, mu), 0.0).unwrap();
        let exact = 1.875_104_068_7f64.powi(2) * (ei / (mu * l.powi(4))).sqrt();
        assert!((mode.omega / exact - 1.0).abs() < 1e-5, "{} vs {exact}", mode.omega);
        // With a tip mass M = μL the Rayleigh estimate ω² = 3EI/(L³(M + 0.2357 μL)) is within 1 %.
        let m_tip = mu * l;
        let tipped = bare_first_mode(&Beam::uniform(l, 20, ei, mu), m_tip).unwrap();
        let rayleigh = (3.0 * ei / (l.powi(3) * (m_tip + 0.2357 * mu * l))).sqrt();
        assert!((tipped.omega / rayleigh - 1.0).abs() < 0.01, "{} vs {rayleigh}", tipped.omega);
        // Unit tip displacement ⇒ the modal stiffness is the static tip stiffness 3EI/L³ to within the same.
        assert!((tipped.modal_stiffness() / (3.0 * ei / l.powi(3)) - 1.0).abs() < 0.02);
    }

    #[test]
    fn the_iea15mw_modes_are_converged_and_plausible() {
        let (fa, ss) = iea15mw_modes(2).unwrap();
        let fine = Beam::iea15mw(2 * p::MONOPILE_ELEMENTS, 2 * p::TOWER_ELEMENTS);
        let (parts, along) = rna(Plane::ForeAft, 2);
        let fa_fine = first_mode(&fine, &parts, p::HUB_OFFSET[1], along, p::GRAVITY, Plane::ForeAft).unwrap();
        assert!((fa.omega / fa_fine.omega - 1.0).abs() < 1e-4, "{} vs {}", fa.omega, fa_fine.omega);
        // A soft-stiff monopile turbine: the first tower mode between the rotor's 1P and 3P (5–7.56 rpm:
        // 0.083–0.126 Hz 1P, 0.25–0.38 Hz 3P); parked with two blades it sits near 0.2 Hz.
        for m in [&fa, &ss] {
            assert!(m.frequency_hz() > 0.12 && m.frequency_hz() < 0.30, "{:?} {} Hz", m.plane, m.frequency_hz());
            assert!((m.shape[0]).abs() < 1e-12);
            assert!(m.modal_mass > 3.0e5 && m.modal_mass < 3.0e6, "{}", m.modal_mass);
        }
        // Fewer blades: lighter top, higher frequency.
        let (fa0, _) = iea15mw_modes(0).unwrap();
        assert!(fa0.omega > fa.omega);
    }
}
