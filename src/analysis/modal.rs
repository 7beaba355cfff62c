//! Modal analysis of the held object: its mass matrix about Σo's origin and the generalized
//! eigenproblem `H v = μ M v`, whose eigenvalues do not depend on the object frame or the units.
//!
//! # Frames and units
//! The coordinates are those of the object displacement `ε = [x, y, ζ]` of Eq. (10):
//! `^bA_o(ε) = A_bo · A_trans([x, y]) · A_rot(ζ)`, so x, y are translations along the axes of the
//! initial object frame Σo (m) and ζ its rotation (rad). A body point at `r` in Σo moves with
//! velocity `R_bo ([ẋ, ẏ] + ζ̇ Ω r)` at ε = 0, and the kinetic energy `½ Σ m_k |v_k|²` is
//! `½ ε̇ᵀ M ε̇` with
//!
//! ```text
//! M = [[m, 0, −m c_y], [0, m, m c_x], [−m c_y, m c_x, I + m (c_x² + c_y²)]]
//! ```
//!
//! (m the mass in kg, c the centre of gravity in Σo in m, I the moment of inertia about c in
//! kg·m²). H (N/m, N, N·m/rad: the stiffness matrix of Eqs. 61–62) and M transform alike under a
//! change of object frame (`H' = TᵀHT`, `M' = TᵀMT`), so the eigenvalues μ (1/s²) of
//! `H v = μ M v` and the natural frequencies `√μ / (2π)` (Hz) are physical, unlike the
//! eigenvalues of H itself.
//!
//! # Method
//! M's Cholesky factor has a closed form, `L = [[√m, 0, 0], [0, √m, 0], [−√m c_y, √m c_x, √I]]`
//! (the Schur complement of M's translational block is I), so the problem reduces to the
//! symmetric one `C w = μ w`, `C = L⁻¹ H L⁻ᵀ`, `v = L⁻ᵀ w`. [`modal`] solves it with the crate's
//! symmetric 3×3 eigen-solver (Jacobi, `crate::math::eigen::eigen_sym`); the vectors are
//! therefore M-orthonormal (`vᵀ M v = 1`), and each is flipped so that its largest-magnitude
//! component is positive. [`modal_lambda_min`], which runs at every grid point, uses the closed
//! form of the characteristic cubic polished by Newton steps instead (`eigen::min_eigenvalue_fast`, with Jacobi
//! where the two smallest μ nearly coincide): Jacobi on the reduced matrix, which has no zero
//! entries, costs about as much as the rest of a point. The two agree to ~1e-14 of max|μ|.
//! Everything is on the stack: a call allocates nothing. Measured on the shared 2-core machine
//! under load (CPU time, `--profile quick`): `modal_lambda_min` + `natural_freq` add about
//! 10–25 % (≈ 90–130 ns) to a 450–850 ns grid point of the shipped scenarios: about 10–15 % on
//! the 3- and 4-finger grasps, 20–25 % on Example 1's, whose H has zero entries and therefore a
//! cheap eigen-decomposition of its own.
//!
//! # Wiring
//! Build a [`MassMatrix`] once per grid point (mass, centre of gravity and inertia of the
//! object, validated by [`MassMatrix::new`]) and call [`modal`] for the JSON `modal` object and
//! `natural_freq_min`, or [`modal_lambda_min`] for the CSV column and the `natural_freq`
//! ranking. `[forces] assign = "max_stability"` with the modal objective optimises the same
//! number through [`MassMatrix::reduce`] (see `stability_opt`).

use crate::analysis::ZERO_MODE;
use crate::math::eigen::sign_rule;
use crate::math::geometry::{Mat3, Vec2, Vec3};
use thiserror::Error;

/// Why a mass matrix cannot be formed.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum MassError {
    /// The mass is not a positive finite number (kg).
    #[error("object mass {0} must be > 0 for modal outputs")]
    Mass(f64),
    /// The moment of inertia about the centre of gravity is not a positive finite number (kg·m²).
    #[error("object inertia {0} must be > 0")]
    Inertia(f64),
    /// A component of the centre of gravity is not finite (m).
    #[error("object centre of gravity component {0} is not finite")]
    Com(f64),
}

/// The object's mass matrix about Σo's origin in ε coordinates, with its Cholesky factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassMatrix {
    mass: f64,
    com: Vec2,
    inertia: f64,
    /// √m.
    sqrt_m: f64,
    /// √I.
    sqrt_i: f64,
    /// 1/√m and 1/√I, the entries of L⁻¹ (kept: the per-point reduction divides by nothing).
    inv_sqrt_m: f64,
    inv_sqrt_i: f64,
    /// r², with r the largest absolute row sum of L⁻¹ ([`MassMatrix::reduction_gain`]).
    gain: f64,
}

impl MassMatrix {
    /// The mass matrix of an object of mass `mass` (kg) with centre of gravity `com` (Σo, m) and
    /// moment of inertia `inertia` about the centre of gravity (kg·m²).
    ///
    /// # Errors
    /// [`MassError`] when the mass or the inertia is not positive and finite, or `com` is not
    /// finite (then M is not positive definite).
    pub fn new(mass: f64, com: Vec2, inertia: f64) -> Result<Self, MassError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(MassError::Mass(mass));
        }
        if !(inertia.is_finite() && inertia > 0.0) {
            return Err(MassError::Inertia(inertia));
        }
        if let Some(&c) = com.iter().find(|c| !c.is_finite()) {
            return Err(MassError::Com(c));
        }
        let mut m = Self {
            mass,
            com,
            inertia,
            sqrt_m: mass.sqrt(),
            sqrt_i: inertia.sqrt(),
            inv_sqrt_m: 1.0 / mass.sqrt(),
            inv_sqrt_i: 1.0 / inertia.sqrt(),
            gain: 0.0,
        };
        let l_inv = m.cholesky_inverse();
        let r = (0..3).map(|i| l_inv.row(i).abs().sum()).fold(0.0, f64::max);
        m.gain = r * r;
        Ok(m)
    }

    /// r², with r the largest absolute row sum of L⁻¹: every entry of
    /// [`MassMatrix::reduce`]`(h)` is at most `reduction_gain() · max|h|` (up to rounding).
    /// Computed once, with the matrix.
    pub fn reduction_gain(&self) -> f64 {
        self.gain
    }

    /// The mass (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The centre of gravity in Σo (m).
    pub fn com(&self) -> Vec2 {
        self.com
    }

    /// The moment of inertia about the centre of gravity (kg·m²).
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    /// M itself (kg, kg·m, kg·m²).
    pub fn matrix(&self) -> Mat3 {
        let (m, c) = (self.mass, self.com);
        Mat3::new(
            m,
            0.0,
            -m * c.y,
            0.0,
            m,
            m * c.x,
            -m * c.y,
            m * c.x,
            self.inertia + m * c.norm_squared(),
        )
    }

    /// The lower-triangular Cholesky factor L, `M = L Lᵀ`.
    pub fn cholesky(&self) -> Mat3 {
        let (s, c) = (self.sqrt_m, self.com);
        Mat3::new(s, 0.0, 0.0, 0.0, s, 0.0, -s * c.y, s * c.x, self.sqrt_i)
    }

    /// `L⁻¹` (lower triangular).
    pub fn cholesky_inverse(&self) -> Mat3 {
        let (a, b, c) = (self.inv_sqrt_m, self.inv_sqrt_i, self.com);
        Mat3::new(a, 0.0, 0.0, 0.0, a, 0.0, c.y * b, -c.x * b, b)
    }

    /// The reduced symmetric matrix `C = L⁻¹ H L⁻ᵀ` (1/s²), whose eigenvalues are the μ of
    /// `H v = μ M v`. Computed from the upper triangle of H, so the result is exactly symmetric.
    pub fn reduce(&self, h: &Mat3) -> Mat3 {
        // L⁻¹ = [[a, 0, 0], [0, a, 0], [u, v, b]]: the product in closed form, from the upper
        // triangle of H (symmetric by contract).
        let (a, b) = (self.inv_sqrt_m, self.inv_sqrt_i);
        let (u, v) = (self.com.y * b, -self.com.x * b);
        let (h00, h01, h02) = (h[(0, 0)], h[(0, 1)], h[(0, 2)]);
        let (h11, h12, h22) = (h[(1, 1)], h[(1, 2)], h[(2, 2)]);
        // w = H [u, v, b]ᵀ.
        let w0 = u * h00 + v * h01 + b * h02;
        let w1 = u * h01 + v * h11 + b * h12;
        let w2 = u * h02 + v * h12 + b * h22;
        let aa = a * a;
        let (c01, c02, c12) = (aa * h01, a * w0, a * w1);
        Mat3::new(
            aa * h00,
            c01,
            c02,
            c01,
            aa * h11,
            c12,
            c02,
            c12,
            u * w0 + v * w1 + b * w2,
        )
    }

    /// `v = L⁻ᵀ w`: a mode shape in ε coordinates from an eigenvector of the reduced matrix.
    pub fn lift(&self, w: &Vec3) -> Vec3 {
        let (a, b, c) = (self.inv_sqrt_m, self.inv_sqrt_i, self.com);
        Vec3::new(
            a * w[0] + c.y * b * w[2],
            a * w[1] - c.x * b * w[2],
            b * w[2],
        )
    }
}

/// The modes of `H v = μ M v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modal {
    /// μ₁ ≤ μ₂ ≤ μ₃ (1/s²).
    pub lambdas: Vec3,
    /// Column k is the mode shape of `lambdas[k]` over `[x, y, ζ]`, M-normalised
    /// (`vᵀ M v = 1`), its largest-magnitude component positive.
    pub vectors: Mat3,
    /// `√μ_k / (2π)` (Hz), `None` where `μ_k ≤ 1e-9·max|μ|` (a zero or unstable mode).
    pub natural_freqs: [Option<f64>; 3],
}

impl Modal {
    /// Mode shape k.
    pub fn vector(&self, k: usize) -> Vec3 {
        self.vectors.column(k).into_owned()
    }

    /// The smallest μ (1/s²).
    pub fn lambda_min(&self) -> f64 {
        self.lambdas[0]
    }

    /// The lowest natural frequency (Hz), `None` where `μ₁ ≤ 1e-9·max|μ|`.
    pub fn natural_freq_min(&self) -> Option<f64> {
        self.natural_freqs[0]
    }
}

/// The smallest μ of a reduced (symmetric) matrix: [`crate::math::eigen::min_eigenvalue_fast`].
#[inline]
pub(crate) fn sym_min(c: &Mat3) -> f64 {
    crate::math::eigen::min_eigenvalue_fast(c)
}

/// `√μ / (2π)` (Hz) where `μ > 1e-9·max_abs` (`max_abs` = max|μ| over the modes), else `None`.
#[inline]
pub fn natural_freq(mu: f64, max_abs: f64) -> Option<f64> {
    (mu > ZERO_MODE * max_abs).then(|| mu.sqrt() / (2.0 * std::f64::consts::PI))
}

/// The name of a natural mode `v = [x, y, ζ]` by where its kinetic energy goes: `"mainly
/// rotation"` when the rotational share `I ζ² / (vᵀ M v)` about the centre of gravity exceeds
/// one half, else `"mainly translation along x"` (or `y`, or `at θ°`) after the direction in
/// which the centre of gravity moves, `[x − ζ c_y, y + ζ c_x]` (a direction within 1e-9 rad of
/// an axis is that axis; θ in (−90°, 90°], as a mode's sign is arbitrary). `vᵀ M v` splits into
/// `m |v_g|² + I ζ²`, so the shares add up to one.
pub fn mode_name(v: &Vec3, mass: &MassMatrix) -> String {
    let c = mass.com();
    let vg = Vec2::new(v.x - v.z * c.y, v.y + v.z * c.x);
    let rot = mass.inertia() * v.z * v.z;
    let total = mass.mass() * vg.norm_squared() + rot;
    if total.is_nan() || total <= 0.0 {
        return "no motion".to_owned();
    }
    if rot / total > 0.5 {
        return "mainly rotation".to_owned();
    }
    // The direction modulo π, in (−π/2, π/2].
    let mut a = vg.y.atan2(vg.x);
    if a > std::f64::consts::FRAC_PI_2 {
        a -= std::f64::consts::PI;
    } else if a <= -std::f64::consts::FRAC_PI_2 {
        a += std::f64::consts::PI;
    }
    const AXIS: f64 = 1e-9;
    if a.abs() <= AXIS {
        "mainly translation along x".to_owned()
    } else if (a.abs() - std::f64::consts::FRAC_PI_2).abs() <= AXIS {
        "mainly translation along y".to_owned()
    } else {
        // To 0.01°: k/100 is the double nearest that decimal, so it prints as it reads
        // (`+ 0.0` makes a rounded −0 a 0).
        let degrees = (a.to_degrees() * 100.0).round() / 100.0 + 0.0;
        format!("mainly translation at {degrees}° from x")
    }
}

/// The generalized eigenproblem `H v = μ M v` of a symmetric stiffness matrix H.
///
/// μ₁ and its frequency are those of [`modal_min`] (the per-point path's `modal_lambda_min`
/// and `natural_freq_min`): one value from one computation, so that the JSON `modal.lambdas[0]`
/// is the `modal_lambda_min` beside it (the Jacobi value differs in the last digits, and by
/// far more where M and H are badly scaled, as with links of 1e-9 m). The mode shapes and the
/// other μ come from the full decomposition.
pub fn modal(h: &Mat3, mass: &MassMatrix) -> Modal {
    let e = crate::math::eigen::eigen_sym(&mass.reduce(h));
    let mut vectors = Mat3::zeros();
    for k in 0..3 {
        vectors.set_column(k, &sign_rule(mass.lift(&e.vector(k))));
    }
    let max_abs = e.values.amax();
    let mut natural_freqs = [0, 1, 2].map(|k| natural_freq(e.values[k], max_abs));
    let mut lambdas = e.values;
    (lambdas[0], natural_freqs[0]) = modal_min(h, mass);
    Modal {
        lambdas,
        vectors,
        natural_freqs,
    }
}

/// The smallest μ of `H v = μ M v` (1/s²): the CSV's `modal_lambda_min`.
#[inline]
pub fn modal_lambda_min(h: &Mat3, mass: &MassMatrix) -> f64 {
    sym_min(&mass.reduce(h))
}

/// The smallest μ of `H v = μ M v` (1/s²) and the lowest natural frequency (Hz, `None` where
/// `μ₁ ≤ 1e-9·max|μ|`), as [`modal`] gives them, for the per-point path (CSV
/// `modal_lambda_min`, `natural_freq_min`).
///
/// μ₁ comes from [`modal_lambda_min`]. The frequency rule needs max|μ| only where μ₁ > 0;
/// then the reduced matrix C is positive definite and `tr C / 3 ≤ max μ ≤ tr C`, so the
/// rule is decided by the trace except in the narrow band between the two bounds, and where
/// the trace overflows (μ near f64::MAX), where the full decomposition answers. Allocates
/// nothing.
#[inline]
pub fn modal_min(h: &Mat3, mass: &MassMatrix) -> (f64, Option<f64>) {
    let c = mass.reduce(h);
    let mu = crate::math::eigen::min_eigenvalue_fast(&c);
    if mu.is_nan() || mu <= 0.0 {
        return (mu, None);
    }
    let trace = c.trace();
    let freq = mu.sqrt() / (2.0 * std::f64::consts::PI);
    if !trace.is_finite() {
        // The sum of finite diagonal entries overflowed (μ near f64::MAX): the bounds say
        // nothing, the decomposition does.
        let max = crate::math::eigen::eigen_sym(&c).values.amax();
        (mu, (mu > ZERO_MODE * max).then_some(freq))
    } else if mu > ZERO_MODE * trace {
        (mu, Some(freq))
    } else if mu <= ZERO_MODE * trace / 3.0 {
        (mu, None)
    } else {
        let max = crate::math::eigen::eigen_sym(&c).values.amax();
        (mu, (mu > ZERO_MODE * max).then_some(freq))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the trace of the reduced matrix overflows (μ near f64::MAX, every entry finite)
    /// the lowest mode still has its frequency.
    #[test]
    fn a_trace_that_overflows_keeps_the_frequency() {
        let mass = MassMatrix::new(1e-154, Vec2::zeros(), 1e-154).unwrap();
        let h = Mat3::from_diagonal(&Vec3::new(1.5e154, 1.6e154, 1.7e154));
        let c = mass.reduce(&h);
        assert!(c.amax().is_finite() && c.trace().is_infinite());
        let (mu, freq) = modal_min(&h, &mass);
        assert!((mu / 1.5e308 - 1.0).abs() < 1e-12, "{mu}");
        assert_eq!(freq, Some(mu.sqrt() / (2.0 * std::f64::consts::PI)));
        assert_eq!(modal(&h, &mass).natural_freq_min(), freq);
    }

    #[test]
    fn modes_are_named_by_where_their_kinetic_energy_goes() {
        // m = 2 kg, c = (0.1, 0), I = 0.01 kg·m²: vᵀMv = m|v_g|² + I ζ².
        let mass = MassMatrix::new(2.0, Vec2::new(0.1, 0.0), 0.01).unwrap();
        // ζ = 1 about Σo's origin moves the centre of gravity by (0, 0.1): energy 0.02
        // translational against 0.01 rotational, so translation along y dominates (the
        // component-wise name would say rotation).
        assert_eq!(
            mode_name(&Vec3::new(0.0, 0.0, 1.0), &mass),
            "mainly translation along y"
        );
        // Rotation about the centre of gravity itself: all rotational.
        assert_eq!(
            mode_name(&Vec3::new(0.0, -0.1, 1.0), &mass),
            "mainly rotation"
        );
        assert_eq!(
            mode_name(&Vec3::new(-3.0, 1e-12, 0.0), &mass),
            "mainly translation along x"
        );
        assert_eq!(
            mode_name(&Vec3::new(1.0, 1.0, 0.0), &mass),
            "mainly translation at 45° from x"
        );
        assert_eq!(
            mode_name(&Vec3::new(-1.0, 1.0, 0.0), &mass),
            "mainly translation at -45° from x"
        );
        // Translation with a rotation share just below one half, and just above.
        let v = |z: f64| Vec3::new(1.0, -0.1 * z, z);
        // v_g = (1, 0): energy 2 translational, 0.01 z² rotational.
        assert_eq!(mode_name(&v(14.0), &mass), "mainly translation along x");
        assert_eq!(mode_name(&v(14.2), &mass), "mainly rotation");
    }

    fn mass() -> MassMatrix {
        MassMatrix::new(0.3, Vec2::new(0.004, -0.007), 2.5e-5).unwrap()
    }

    #[test]
    fn cholesky_factor_and_inverse() {
        let m = mass();
        let l = m.cholesky();
        assert!((l * l.transpose() - m.matrix()).amax() < 1e-15);
        assert!((m.cholesky_inverse() * l - Mat3::identity()).amax() < 1e-14);
        let h = Mat3::new(900.0, 12.0, 0.8, 12.0, 700.0, -1.1, 0.8, -1.1, 0.05);
        let e = m.cholesky_inverse();
        assert!((m.reduce(&h) - e * h * e.transpose()).amax() < 1e-12 * m.reduce(&h).amax());
        let w = Vec3::new(0.3, -1.2, 0.7);
        assert!((m.lift(&w) - m.cholesky_inverse().transpose() * w).amax() < 1e-12);
    }

    #[test]
    fn modes_solve_the_generalized_problem() {
        let m = mass();
        let h = Mat3::new(900.0, 12.0, 0.8, 12.0, 700.0, -1.1, 0.8, -1.1, 0.05);
        let r = modal(&h, &m);
        let mm = m.matrix();
        assert!(r.lambdas[0] <= r.lambdas[1] && r.lambdas[1] <= r.lambdas[2]);
        for k in 0..3 {
            let v = r.vector(k);
            let res = h * v - r.lambdas[k] * (mm * v);
            assert!(res.amax() < 1e-10 * (h * v).amax(), "{res:?}");
            assert!(((v.transpose() * mm * v)[0] - 1.0).abs() < 1e-12);
            assert_eq!(sign_rule(v), v);
            for j in 0..k {
                assert!((v.transpose() * mm * r.vector(j))[0].abs() < 1e-10);
            }
        }
        assert!((modal_lambda_min(&h, &m) - r.lambda_min()).abs() < 1e-13 * r.lambdas.amax());
        let f = r.natural_freq_min().unwrap();
        assert!((f * 2.0 * std::f64::consts::PI - r.lambdas[0].sqrt()).abs() < 1e-12 * f);
    }

    #[test]
    fn fast_smallest_eigenvalue_agrees_with_jacobi() {
        let mut seed: u64 = 2024;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut fast = 0;
        for case in 0..20000 {
            let mut h = Mat3::zeros();
            for i in 0..3 {
                for j in i..3 {
                    let v = rnd() * 10f64.powf(3.0 * rnd());
                    h[(i, j)] = v;
                    h[(j, i)] = v;
                }
            }
            if case % 4 == 0 {
                // Nearly double smallest eigenvalues, by construction.
                let e = crate::math::eigen::eigen_sym(&h);
                let v = e.vectors;
                let d = Vec3::new(e.values[0], e.values[0] * (1.0 + 1e-7 * rnd()), e.values[2]);
                h = v * Mat3::from_diagonal(&d) * v.transpose();
                h = (h + h.transpose()) * 0.5;
            }
            let reference = crate::math::eigen::min_eigenvalue(&h);
            if crate::math::eigen::fast_min(&h).is_some() {
                fast += 1;
            }
            let got = sym_min(&h);
            assert!(
                (got - reference).abs() <= 1e-14 * h.amax() * 3.0,
                "{got} vs {reference} for {h}"
            );
        }
        assert!(fast > 10000, "the closed form answers most cases ({fast})");
    }

    #[test]
    fn zero_and_negative_modes_have_no_frequency() {
        let m = MassMatrix::new(1.0, Vec2::zeros(), 1.0).unwrap();
        let r = modal(&Mat3::from_diagonal(&Vec3::new(4.0, 1e-12, -2.0)), &m);
        assert_eq!(r.lambdas, Vec3::new(-2.0, 1e-12, 4.0));
        assert_eq!(r.natural_freqs[0], None);
        assert_eq!(r.natural_freqs[1], None);
        assert_eq!(r.natural_freqs[2], Some(1.0 / std::f64::consts::PI));
    }

    #[test]
    fn invalid_mass_data_are_errors() {
        assert_eq!(
            MassMatrix::new(0.0, Vec2::zeros(), 1.0),
            Err(MassError::Mass(0.0))
        );
        assert_eq!(
            MassMatrix::new(1.0, Vec2::zeros(), -1.0),
            Err(MassError::Inertia(-1.0))
        );
        assert!(matches!(
            MassMatrix::new(1.0, Vec2::new(f64::NAN, 0.0), 1.0),
            Err(MassError::Com(_))
        ));
    }
}
