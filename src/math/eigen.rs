//! The crate's symmetric eigen-solver: eigenvalues and unit eigenvectors of a symmetric
//! 3×3 matrix over the object displacement `ε = [x, y, ζ]`, by cyclic Jacobi rotations.
//!
//! Every 3×3 symmetric matrix the crate decomposes goes through here: the grasp stiffness H
//! of Eq. (62) and its weighted form D·H·D (module `analysis`), the curvature sensitivity
//! `Σ ∂H_i/∂κo_i` of Eqs. (36)/(52) (module `detail`) and the reduced modal matrix (module
//! `modal`); this module uses none of them. Units are those of the
//! matrix (for H: N/m, N and N·m/rad); eigenvectors are dimensionless unit vectors.
//!
//! Eigenvalues come out ascending; each eigenvector has its largest-magnitude component
//! positive ([`sign_rule`]). Hand-written rather than nalgebra's `SymmetricEigen`: Jacobi's
//! method keeps the small eigenvalues accurate relative to the matrix's scale (a rotational
//! stiffness of 0.1 N·m/rad beside translational ones of 10³ N/m, Example 1), runs on plain
//! arrays without allocation, and [`min_eigenvalue`] skips the eigenvectors on the per-point
//! path; [`min_eigenvalue_fast`] (closed-form cubic, Jacobi fallback) serves the modal
//! outputs and the force optimiser. Every matrix of the method is 3×3, so no other size is provided.

use crate::math::geometry::{Mat3, Vec3};

/// Eigenvalues (ascending) and unit eigenvectors (columns, sign rule applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eigen {
    /// λ₁ ≤ λ₂ ≤ λ₃.
    pub values: Vec3,
    /// Column k is the eigenvector of `values[k]`.
    pub vectors: Mat3,
}

impl Eigen {
    /// Eigenvector k.
    pub fn vector(&self, k: usize) -> Vec3 {
        self.vectors.column(k).into_owned()
    }
}

/// Flips `v` so that its largest-magnitude component (the first, on a tie) is positive.
#[inline]
pub fn sign_rule(v: Vec3) -> Vec3 {
    let mut k = 0;
    for i in 1..3 {
        if v[i].abs() > v[k].abs() {
            k = i;
        }
    }
    if v[k] < 0.0 {
        -v
    } else {
        v
    }
}

/// Cyclic Jacobi rotations on a symmetric 3×3 matrix: returns the diagonalised matrix and,
/// when `vectors` is given, accumulates the rotations into it (columns = eigenvectors).
/// Jacobi's method is accurate in the small eigenvalues too (relative to the matrix's
/// scale), which matters here: a rotational stiffness of 0.1 N·m/rad sits beside
/// translational ones of 10³ N/m.
#[inline]
fn jacobi(h: &Mat3, mut vectors: Option<&mut [[f64; 3]; 3]>) -> [f64; 3] {
    // Plain arrays: the index pattern is fixed, so no bounds checks survive.
    let mut a = [
        [h[(0, 0)], h[(0, 1)], h[(0, 2)]],
        [h[(1, 0)], h[(1, 1)], h[(1, 2)]],
        [h[(2, 0)], h[(2, 1)], h[(2, 2)]],
    ];
    const PAIRS: [(usize, usize, usize); 3] = [(0, 1, 2), (0, 2, 1), (1, 2, 0)];
    // A matrix with an entry that is not finite (an overflow upstream: D·H·D of a huge scale,
    // the mass-reduced H of a subnormal mass) has no eigenvalues to report: NaN, which the
    // callers' checks of non-finite outputs catch. Its diagonal would be a wrong finite answer.
    let finite = |a: &[[f64; 3]; 3]| a.iter().flatten().all(|v| v.is_finite());
    if !finite(&a) {
        return [f64::NAN; 3];
    }
    for sweep in 0..50 {
        let off = a[0][1].abs().max(a[0][2].abs()).max(a[1][2].abs());
        if off == 0.0 {
            break;
        }
        for (p, q, r) in PAIRS {
            let apq = a[p][q];
            if apq == 0.0 {
                continue;
            }
            let (app, aqq) = (a[p][p], a[q][q]);
            let g = 100.0 * apq.abs();
            // Past the first sweep an element below the rounding of both diagonal entries is zero.
            if sweep > 0 && app.abs() + g == app.abs() && aqq.abs() + g == aqq.abs() {
                a[p][q] = 0.0;
                a[q][p] = 0.0;
                continue;
            }
            let diff = aqq - app;
            let t = if diff.abs() + g == diff.abs() {
                apq / diff
            } else {
                let theta = 0.5 * diff / apq;
                let t = 1.0 / (theta.abs() + (theta * theta + 1.0).sqrt());
                if theta < 0.0 {
                    -t
                } else {
                    t
                }
            };
            let (s, tau) = rotation(t);
            a[p][p] = app - t * apq;
            a[q][q] = aqq + t * apq;
            a[p][q] = 0.0;
            a[q][p] = 0.0;
            let (arp, arq) = (a[r][p], a[r][q]);
            let new_rp = arp - s * (arq + tau * arp);
            let new_rq = arq + s * (arp - tau * arq);
            a[r][p] = new_rp;
            a[p][r] = new_rp;
            a[r][q] = new_rq;
            a[q][r] = new_rq;
            if let Some(v) = vectors.as_deref_mut() {
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = vkp - s * (vkq + tau * vkp);
                    row[q] = vkq + s * (vkp - tau * vkq);
                }
            }
        }
    }
    if !finite(&a) {
        // The rotations themselves overflowed (entries near the largest double).
        return [f64::NAN; 3];
    }
    [a[0][0], a[1][1], a[2][2]]
}

/// The sine `s` and `τ = s/(1 + c)` of the Jacobi rotation of tangent `t`
/// (`c = 1/√(t² + 1)`). Once the rotation is below about 2^-26 (the later sweeps), t² + 1
/// rounds to 1: then c = 1, s = t and τ = t/2 exactly, without the square root and two
/// divisions, the same bits as the general formulas give at c = 1. On
/// `benches/ex1_rolling_1e6.toml` Jacobi's share of the sweep fell from 18 % to 11 %.
#[inline(always)]
fn rotation(t: f64) -> (f64, f64) {
    let tt1 = t * t + 1.0;
    if tt1 == 1.0 {
        (t, 0.5 * t)
    } else {
        let c = 1.0 / tt1.sqrt();
        let s = t * c;
        (s, s / (1.0 + c))
    }
}

/// The symmetric eigen-decomposition of a 3×3 matrix, sorted ascending (Jacobi's method).
pub fn eigen_sym(h: &Mat3) -> Eigen {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let d = jacobi(h, Some(&mut v));
    // Sort three values with three compare-and-swaps.
    let mut idx = [0usize, 1, 2];
    if d[idx[1]] < d[idx[0]] {
        idx.swap(0, 1);
    }
    if d[idx[2]] < d[idx[1]] {
        idx.swap(1, 2);
    }
    if d[idx[1]] < d[idx[0]] {
        idx.swap(0, 1);
    }
    let mut values = Vec3::zeros();
    let mut vectors = Mat3::zeros();
    for (k, &i) in idx.iter().enumerate() {
        values[k] = d[i];
        // Products of plane rotations: the columns are orthonormal to rounding already.
        vectors.set_column(k, &sign_rule(Vec3::new(v[0][i], v[1][i], v[2][i])));
    }
    Eigen { values, vectors }
}

/// The smallest eigenvalue of a symmetric 3×3 matrix.
#[inline]
pub fn min_eigenvalue(h: &Mat3) -> f64 {
    let d = jacobi(h, None);
    d[0].min(d[1]).min(d[2])
}

/// The smallest eigenvalue of a symmetric 3×3 matrix by the closed form, for per-point paths
/// (modal outputs, `stability_opt`).
///
/// A full Jacobi decomposition of a matrix without zero entries (a mass-reduced H, say) costs
/// about as much as the rest of a grid point, so the smallest eigenvalue comes from the closed
/// form of the characteristic cubic (trigonometric solution) polished by two Newton steps on
/// `det(C − μI)`, accurate to rounding relative to the matrix's scale as Jacobi is.
/// Fallback: where the two smallest eigenvalues are within 1e-4 of that scale (a nearly
/// double root, on which Newton's method and the cubic's conditioning degrade) or the numbers
/// are not finite, [`min_eigenvalue`] (Jacobi) answers instead. Agrees with [`eigen_sym`]'s
/// smallest value to about 1e-14 of max|μ|.
#[inline]
pub fn min_eigenvalue_fast(c: &Mat3) -> f64 {
    fast_min(c).unwrap_or_else(|| min_eigenvalue(c))
}

/// Relative separation of the two smallest eigenvalues required by the closed form.
const SEPARATION: f64 = 1e-4;

/// The closed-form smallest eigenvalue with Newton polishing; `None` when the two smallest
/// eigenvalues are nearly equal or the numbers are not finite.
#[inline]
pub(crate) fn fast_min(a: &Mat3) -> Option<f64> {
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a01, a02, a12) = (
        0.5 * (a[(0, 1)] + a[(1, 0)]),
        0.5 * (a[(0, 2)] + a[(2, 0)]),
        0.5 * (a[(1, 2)] + a[(2, 1)]),
    );
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off;
    if !(p2.is_finite() && p2 > 0.0) {
        return None;
    }
    let p = (p2 / 6.0).sqrt();
    // det((A − qI)/p) / 2, in [−1, 1] up to rounding.
    let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let third = 2.0 * std::f64::consts::FRAC_PI_3;
    let hi = q + 2.0 * p * phi.cos();
    let mut lo = q + 2.0 * p * (phi + third).cos();
    let mid = 3.0 * q - hi - lo;
    if mid - lo <= SEPARATION * p {
        return None;
    }
    // Newton on f(μ) = det(A − μI), f'(μ) = −(sum of the principal 2×2 minors of A − μI).
    for _ in 0..2 {
        let (c00, c11, c22) = (a00 - lo, a11 - lo, a22 - lo);
        let m0 = c11 * c22 - a12 * a12;
        let m1 = c00 * c22 - a02 * a02;
        let m2 = c00 * c11 - a01 * a01;
        let f = c00 * m0 - a01 * (a01 * c22 - a12 * a02) + a02 * (a01 * a12 - c11 * a02);
        let df = -(m0 + m1 + m2);
        if df == 0.0 {
            break;
        }
        let step = f / df;
        // A step beyond the separation would leave the root's basin: keep the estimate.
        if step.abs() > 0.5 * (mid - lo) {
            break;
        }
        lo -= step;
    }
    lo.is_finite().then_some(lo)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The rotation's short cut gives the general formulas' bits, on both sides of where
        /// it starts (|t| near 2^-26.5), down to subnormal tangents.
        #[test]
        fn the_small_rotation_is_the_general_one_bit_for_bit(
            mantissa in 1.0f64..2.0,
            exponent in -1074i32..4,
            negative: bool,
        ) {
            let t = mantissa * 2f64.powi(exponent) * if negative { -1.0 } else { 1.0 };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let tau = s / (1.0 + c);
            let (got_s, got_tau) = rotation(t);
            prop_assert_eq!(got_s.to_bits(), s.to_bits());
            prop_assert_eq!(got_tau.to_bits(), tau.to_bits());
        }
    }

    #[test]
    fn the_small_rotation_is_the_general_one_where_it_starts() {
        let mut fast = 0;
        for exponent in -29..=-24 {
            for k in 0..4096 {
                for sign in [1.0, -1.0] {
                    let t = sign * (1.0 + f64::from(k) / 4096.0) * 2f64.powi(exponent);
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    let want = (s.to_bits(), (s / (1.0 + c)).to_bits());
                    let (got_s, got_tau) = rotation(t);
                    assert_eq!((got_s.to_bits(), got_tau.to_bits()), want, "t = {t:e}");
                    fast += usize::from(t * t + 1.0 == 1.0);
                }
            }
        }
        // Both branches were taken.
        assert!(fast > 0 && fast < 6 * 4096 * 2, "{fast}");
    }

    #[test]
    fn a_matrix_with_an_infinite_entry_has_no_eigenvalues() {
        // Not its diagonal: that was a wrong, finite λ_min of an overflowed D·H·D.
        let mut h = Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0));
        h[(0, 1)] = f64::INFINITY;
        h[(1, 0)] = f64::INFINITY;
        assert!(min_eigenvalue(&h).is_nan());
        assert!(min_eigenvalue_fast(&h).is_nan());
        assert!(eigen_sym(&h).values.iter().all(|v| v.is_nan()));
        let mut d = Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0));
        d[(2, 2)] = f64::INFINITY;
        assert!(min_eigenvalue(&d).is_nan());
        // Finite entries near the largest double whose rotations overflow: NaN too, never a
        // finite answer that is not an eigenvalue.
        let big = Mat3::new(1e308, 1.5e308, 0.0, 1.5e308, -1e308, 0.0, 0.0, 0.0, 1.0);
        let m = min_eigenvalue(&big);
        assert!(m.is_nan() || m <= -1e308, "{m}");
    }

    #[test]
    fn sign_rule_makes_largest_positive() {
        assert_eq!(
            sign_rule(Vec3::new(0.1, -0.9, 0.2)),
            Vec3::new(-0.1, 0.9, -0.2)
        );
        assert_eq!(
            sign_rule(Vec3::new(0.0, 1.0, 0.0)),
            Vec3::new(0.0, 1.0, 0.0)
        );
    }

    #[test]
    fn eigen_sorted_and_unit() {
        let h = Mat3::new(2.0, 0.5, 0.0, 0.5, -1.0, 0.3, 0.0, 0.3, 4.0);
        let e = eigen_sym(&h);
        assert!(e.values[0] <= e.values[1] && e.values[1] <= e.values[2]);
        for k in 0..3 {
            let v = e.vector(k);
            assert!((v.norm() - 1.0).abs() < 1e-14);
            assert!(((h * v) - e.values[k] * v).amax() < 1e-12);
        }
    }

    /// A symmetric 3×3 matrix whose entries span six decades, `±10^[-3, 3]`.
    fn symmetric() -> impl Strategy<Value = Mat3> {
        let entry = (-1.0..1.0f64, -1.0..1.0f64).prop_map(|(m, e)| m * 10f64.powf(3.0 * e));
        proptest::array::uniform6(entry)
            .prop_map(|[a, b, c, d, e, f]| Mat3::new(a, b, c, b, d, e, c, e, f))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Against nalgebra's QR-based solver as an independent reference: the same
        /// eigenvalues, eigenpairs to rounding, orthonormal vectors, and `min_eigenvalue` the
        /// same bits as the full decomposition.
        #[test]
        fn jacobi_matches_nalgebra(h in symmetric()) {
            let e = eigen_sym(&h);
            let mut reference: Vec<f64> =
                nalgebra::SymmetricEigen::new(h).eigenvalues.iter().copied().collect();
            reference.sort_by(f64::total_cmp);
            let scale = h.amax();
            for (k, want) in reference.iter().enumerate() {
                prop_assert!(
                    (e.values[k] - want).abs() <= 1e-13 * scale,
                    "{} vs {}",
                    e.values[k],
                    want
                );
                let v = e.vector(k);
                prop_assert!(((h * v) - e.values[k] * v).amax() <= 1e-13 * scale);
            }
            prop_assert!((e.vectors.transpose() * e.vectors - Mat3::identity()).amax() < 1e-13);
            prop_assert_eq!(min_eigenvalue(&h), e.values[0]);
        }
    }

    #[test]
    fn small_eigenvalues_stay_accurate() {
        // Example 1, sliding: the rotational eigenvalue is 1e-4 of the largest.
        let h = Mat3::new(
            806.8107180969449,
            0.0,
            0.9717924315634434,
            0.0,
            -431.03448275862,
            0.0,
            0.9717924315634434,
            0.0,
            -0.10310344827586282,
        );
        let e = eigen_sym(&h);
        // Reference from 40-digit arithmetic; Jacobi keeps it to a few units in the last place.
        assert!(
            (e.values[1] - -0.104_273_807_656_365_74).abs() < 1e-16,
            "{}",
            e.values[1]
        );
    }
}
