//! Universal quick connector, locked (eq. 4.37, 4.41, 4.43): K_qc = D_qc = diag{k_uqc, c_uqc} in all six
//! DOF between lower block and yoke, static offset δ₀ = (0, 0, −L_cog)^h. Slip coupling (eq. 2.4):
//! m_slip = r_slip·μ·M_tot·g·√2; with the slip fault on, the rotation about z^h is limited to ±m_slip
//! (Coulomb friction, elastic–perfectly-plastic) and the rest angle follows the slip.

use nalgebra::Vector3;

use super::bushing::{Bushing, DeflectionFrame};
use crate::bodies::{BLADE, LB};

/// The locked UQC between lower block and yoke, `offset` = δ₀ in H \[m\].
pub fn locked(k: f64, c: f64, offset: Vector3<f64>) -> Bushing {
    Bushing {
        a: LB,
        b: BLADE,
        stiffness: [k; 6],
        damping: [c; 6],
        stiff: [true; 6],
        limit: [f64::INFINITY; 6],
        offset,
        frame: DeflectionFrame::Body,
    }
}

/// Slip limit m_slip = r_slip·μ·M_tot·g·√2 [N m] (eq. 2.4), M_tot the suspended mass \[kg\].
pub fn slip_limit(r_slip: f64, mu: f64, m_tot: f64, g: f64) -> f64 {
    r_slip * mu * m_tot * g * std::f64::consts::SQRT_2
}

/// Mass hanging from the UQC pin \[kg\]: the suspended mass `m_tot` less the lower block above the pin
/// (issue #13 item 7: the lower block hangs from the hoist, not from the pin).
pub fn mass_below_pin(m_tot: f64, lower_block_above_pin: f64) -> f64 {
    (m_tot - lower_block_above_pin).max(0.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn slip_limit_matches_table_5_2() {
        // Table 5.2: 116 kN m at 261 t and 295 kN m at 663 t; r_slip = 0.32 m is back-computed from them, so
        // 1 % (the rounding of the table's three digits and of r_slip) is the tolerance.
        let a = super::slip_limit(0.32, 0.1, 261e3, 9.81);
        let b = super::slip_limit(0.32, 0.1, 663e3, 9.81);
        assert!((a / 116e3 - 1.0).abs() < 0.01, "{a}");
        assert!((b / 295e3 - 1.0).abs() < 0.01, "{b}");
    }

    #[test]
    fn slip_limit_below_the_pin_leaves_out_the_lower_block() {
        // HMC: 663 t suspended, 147 t of it the lower block above the pin ⇒ 516 t on the pin,
        // 0.32·0.1·516e3·9.81·√2 = 229 kN m (issue #13 item 7); baseline 114 t ⇒ 50.6 kN m. 0.5 %: rounding.
        let hmc = super::slip_limit(0.32, 0.1, super::mass_below_pin(663e3, 147e3), 9.81);
        let base = super::slip_limit(0.32, 0.1, super::mass_below_pin(261e3, 147e3), 9.81);
        assert!((hmc / 229.1e3 - 1.0).abs() < 0.005, "{hmc}");
        assert!((base / 50.61e3 - 1.0).abs() < 0.005, "{base}");
    }
}
