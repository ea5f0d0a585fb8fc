//! Six-axis spring-damper between the lower block (body A, frame H) and a body B hanging from it:
//! the UQC (eq. 4.37, 4.41), the XY-table / counterweight cylinders (eq. 4.45–4.50), the COG-shift cylinder
//! and the power swivel (eq. 4.38, 4.42).
//!
//! Relative position (eq. 4.39–4.40, [`DeflectionFrame`]):
//! - `Body` (default, the study's eq. 4.39): δ^b = R_bᵀ(o_b − o_h), in B's own axes, with its exact rate
//!   δ̇^b = R_bᵀ(v_b − v_h) − ω_b × δ^b. The rest offset δ₀ is then fixed in B: the spring holds B's COG at
//!   o_h + R_b·δ₀, so a rotation of B relative to A swings B's COG about A's COG (the joint's rotational
//!   compliance pivots at the lower block).
//! - `Hook` (the form used before issue #13): δ^h = Rₕᵀ(o_b − o_h), δ̇^h = Rₕᵀ(v_b − v_h) − ωₕ × δ^h; the rest
//!   offset is fixed in H and a relative rotation of B pivots about B's own COG.
//!
//! Relative rotation Rᵣ = R_z(ψ₀)ᵀ Rₕᵀ R_b (ψ₀ the rest angle about z^h: swivel motor angle, slip angle) with the
//! small-angle vector e_θ = vee((Rᵣ − Rᵣᵀ)/2) and rate ω_b^h − ω_h^h (H axes; K_θ is isotropic in x, y).
//! Load on B (eq. 4.41/4.45/4.48): f = K(δ₀ + u − δ) − D δ̇ in the deflection frame, acting at B's COG,
//! m = −K_θ e_θ − D_θ(ω_rel − ψ̇₀ ẑ); the reaction on A (eq. 4.43/4.49) is −R_bh·f at B's COG plus −m, i.e.
//! moment −m + p_bh × (−R_bh f) about A's COG with p_bh = Rₕᵀ(o_b − o_h) (eq. 4.44/4.50).
//! Axes with a force limit (cylinders) are clamped to ±limit and reported as limited, except when the
//! piston sits at its end stop and the load drives it into the stop (the stop carries the load).

pub use hmc_messages::scenario::plant::DeflectionFrame;
use hmc_messages::scenario::plant::{CylinderParams, UqcParams};
use nalgebra::Vector3;

use super::{add_wrench_body, Kinematics};
use crate::bodies::{rot_z, small_rotation, Mechanics, VecN};

/// Parameters of one joint, H axes `[x, y, z, rx, ry, rz]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bushing {
    /// Body A (the lower block).
    pub a: usize,
    /// Body B (yoke or counterweight).
    pub b: usize,
    /// Stiffness per axis [N/m, N m/rad].
    pub stiffness: [f64; 6],
    /// Damping per axis [N s/m, N m s/rad].
    pub damping: [f64; 6],
    /// Axes treated implicitly by the integrator (the k_uqc-stiff ones).
    pub stiff: [bool; 6],
    /// Load limit per axis [N, N m] (∞ = none).
    pub limit: [f64; 6],
    /// Static rest offset δ₀ of B's COG from A's COG \[m\] (eq. 4.41; H and B are aligned at rest).
    pub offset: Vector3<f64>,
    /// The frame the relative position is formed in (eq. 4.39: B's own).
    pub frame: DeflectionFrame,
}

/// The moving part of the rest pose (actuator outputs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rest {
    /// Added to the rest offset, H axes \[m\] (cylinder strokes u_h).
    pub offset: Vector3<f64>,
    /// Rate of `offset` seen by the cylinders' dampers, H axes [m/s]: zero for eq. 4.45 as printed
    /// (c_h acts on δ̇ only); u̇_h with `piston_rate_damping` (the damper behind the piston, c_h(δ̇ − u̇_h)).
    pub offset_rate: Vector3<f64>,
    /// Rest rotation about z^h \[rad\] (swivel motor angle θ_m, accumulated slip).
    pub angle_z: f64,
    /// Its rate [rad/s] (eq. 4.42 damping acts on u̇ − δ̇).
    pub rate_z: f64,
    /// Piston at its end stop per axis: +1 at +d_max, −1 at −d_max, 0 free. A load that pushes the piston
    /// further into its stop is carried by the stop (no force limit); the relief valve only acts when the
    /// piston can yield.
    pub end_stop: [f64; 3],
}

/// What one joint did in one evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BushingOut {
    /// Force on B along the joint's axes, in the deflection frame (the cylinder loads, after clamping) \[N\].
    pub force: Vector3<f64>,
    /// Moment on B about its COG, H axes [N m].
    pub moment: Vector3<f64>,
    /// Load per axis before clamping (forces in the deflection frame, moments in H) [N, N m].
    pub unclamped: [f64; 6],
    /// Axes at their limit.
    pub limited: [bool; 6],
    /// Relative position δ − δ₀ (without the actuator part), deflection frame \[m\].
    pub deflection: Vector3<f64>,
    /// Relative velocity δ̇, deflection frame [m/s].
    pub rate: Vector3<f64>,
    /// Relative rotation about z^h (without rest angle) \[rad\], and its rate [rad/s].
    pub yaw: f64,
    /// Relative yaw rate [rad/s].
    pub yaw_rate: f64,
}

impl Bushing {
    /// A cylinder joint (eq. 4.45–4.48): hydraulic cylinders (k_h, c_h, force limit `force_limit`) along the
    /// translational H axes marked in `cylinder_axes`, the locked joint's k_uqc, c_uqc in every other DOF
    /// (treated implicitly), rest offset `offset` = δ₀ in B.
    pub fn cylinders(
        (a, b): (usize, usize),
        cylinder_axes: [bool; 3],
        cylinder: &CylinderParams,
        force_limit: f64,
        joint: &UqcParams,
        offset: Vector3<f64>,
    ) -> Self {
        let axis = |i: usize| i < 3 && cylinder_axes[i];
        Bushing {
            a,
            b,
            stiffness: std::array::from_fn(|i| if axis(i) { cylinder.stiffness } else { joint.stiffness }),
            damping: std::array::from_fn(|i| if axis(i) { cylinder.damping } else { joint.damping }),
            stiff: std::array::from_fn(|i| !axis(i)),
            limit: std::array::from_fn(|i| if axis(i) { force_limit } else { f64::INFINITY }),
            offset,
            frame: DeflectionFrame::Body,
        }
    }

    /// Evaluate the joint and add its loads to `gen`. With `only_stiff` only the implicit axes are applied
    /// (used to build the integrator's Jacobian).
    pub fn apply(&self, m: &Mechanics, kin: &Kinematics, rest: &Rest, only_stiff: bool, gen: &mut VecN) -> BushingOut {
        let (a, b) = (self.a, self.b);
        let ra = &kin.rot[a];
        let rat = ra.transpose();
        let rab = rat * kin.rot[b]; // B axes → H axes
        let rba = rab.transpose();
        let d = rat * (m.position[b] - m.position[a]); // p_bh^h (eq. 4.44)
        let wa = m.ang(a);
        let wb = m.ang(b);
        let wb_h = rab * wb;
        // Relative position and its rate in the deflection frame (eq. 4.39–4.40).
        let (delta, vrel) = match self.frame {
            DeflectionFrame::Body => {
                let db = rba * d; // R_bᵀ(o_b − o_h)
                (db, m.lin(b) - rba * m.lin(a) - wb.cross(&db))
            }
            DeflectionFrame::Hook => (d, rat * (kin.rot[b] * m.lin(b)) - m.lin(a) - wa.cross(&d)),
        };
        let e = delta - self.offset - rest.offset;
        let rr = if rest.angle_z == 0.0 { rab } else { rot_z(rest.angle_z).transpose() * rab };
        let eth = small_rotation(&rr);
        let wrel = wb_h - wa;
        let mut load = [0.0; 6];
        let mut out = BushingOut::default();
        for i in 0..6 {
            if only_stiff && !self.stiff[i] {
                continue;
            }
            let (x, xd) = if i < 3 {
                (e[i], vrel[i] - rest.offset_rate[i])
            } else {
                (eth[i - 3], wrel[i - 3] - if i == 5 { rest.rate_z } else { 0.0 })
            };
            let f = -self.stiffness[i] * x - self.damping[i] * xd;
            out.unclamped[i] = f;
            let lim = if i < 3 && rest.end_stop[i] * f < 0.0 { f64::INFINITY } else { self.limit[i] };
            load[i] = if f > lim {
                out.limited[i] = true;
                lim
            } else if f < -lim {
                out.limited[i] = true;
                -lim
            } else {
                f
            };
        }
        let fd = Vector3::new(load[0], load[1], load[2]); // in the deflection frame
        let mo = Vector3::new(load[3], load[4], load[5]); // H axes
        let (f_b, f) = match self.frame {
            DeflectionFrame::Body => (fd, rab * fd),
            DeflectionFrame::Hook => (rba * fd, fd),
        };
        // On B (body axes of B), at B's COG (eq. 4.41).
        add_wrench_body(gen, b, &f_b, &(rba * mo));
        // Reaction on A (eq. 4.43): −R_bh f at B's COG, −m.
        add_wrench_body(gen, a, &(-f), &(-mo + d.cross(&(-f))));
        out.force = fd;
        out.moment = mo;
        out.deflection = delta - self.offset;
        out.rate = vrel;
        out.yaw = eth[2] + rest.angle_z;
        out.yaw_rate = wrel[2];
        out
    }
}
