//! Small dense kernels on nalgebra matrices that run in place on reused buffers, for the
//! constrained-Hessian route of `stiffness::general`: zeroing with buffer reuse, a
//! well-conditioned null-space basis of a 2×m constraint Jacobian, the smallest eigenvalue of a
//! small symmetric matrix, the KKT matrix, and Gaussian elimination with partial pivoting.
//! Written here rather than called from nalgebra's decompositions because those allocate
//! their results per call, and this runs once per finger per grid point. Unitless.

use crate::math::geometry::Vec2;
use nalgebra::{DMatrix, Matrix2, Matrix2xX};

/// Sets `m` to the zero r×c matrix, reusing its buffer when the shape is the same.
#[inline]
pub(crate) fn zero_dm(m: &mut DMatrix<f64>, r: usize, c: usize) {
    if m.nrows() == r && m.ncols() == c {
        m.fill(0.0);
    } else {
        *m = DMatrix::zeros(r, c);
    }
}

/// Sets `m` to the zero 2×c matrix, reusing its buffer when the shape is the same.
#[inline]
pub(crate) fn zero_2x(m: &mut Matrix2xX<f64>, c: usize) {
    if m.ncols() == c {
        m.fill(0.0);
    } else {
        *m = Matrix2xX::zeros(c);
    }
}

/// A null-space basis Z (m×(m−2)) of a full-rank 2×m matrix C into `z`: the two columns with
/// the largest |det| are the dependent ones, so every entry of `−C_B⁻¹ C_N` is at most 1 in
/// magnitude (maximal-volume pivoting) and Z is well conditioned.
pub(crate) fn null_space(c: &Matrix2xX<f64>, z: &mut DMatrix<f64>) {
    let m = c.ncols();
    let (mut pa, mut pb, mut best) = (0, 1, -1.0);
    for a in 0..m {
        for b in a + 1..m {
            let det = (c[(0, a)] * c[(1, b)] - c[(0, b)] * c[(1, a)]).abs();
            if det > best {
                (pa, pb, best) = (a, b, det);
            }
        }
    }
    let cb = Matrix2::new(c[(0, pa)], c[(0, pb)], c[(1, pa)], c[(1, pb)]);
    let cb_inv = cb.try_inverse().unwrap_or_else(Matrix2::zeros);
    zero_dm(z, m, m - 2);
    let mut k = 0;
    for col in 0..m {
        if col == pa || col == pb {
            continue;
        }
        let y = -(cb_inv * Vec2::new(c[(0, col)], c[(1, col)]));
        z[(pa, k)] = y.x;
        z[(pb, k)] = y.y;
        z[(col, k)] = 1.0;
        k += 1;
    }
}

/// The smallest eigenvalue of a small symmetric matrix (closed form up to 2×2).
pub(crate) fn min_eigen(m: &DMatrix<f64>) -> f64 {
    match m.nrows() {
        0 => f64::INFINITY,
        1 => m[(0, 0)],
        2 => {
            let (a, b, d) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
            let mean = 0.5 * (a + d);
            let half = 0.5 * (a - d);
            // The smaller root of λ² − (a + d) λ + (ad − b²), without cancellation.
            let r = half.hypot(b);
            if mean > 0.0 {
                // λ_min = mean − r = (ad − b²)/(mean + r).
                (a * d - b * b) / (mean + r)
            } else {
                mean - r
            }
        }
        _ => m
            .clone()
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
    }
}

/// Fills `k` with the KKT matrix `[[A, −Cᵀ], [−C, 0]]` of the leading m×m block of `a` and
/// the first m columns of `c`.
pub(crate) fn kkt_into(a: &DMatrix<f64>, c: &Matrix2xX<f64>, m: usize, k: &mut DMatrix<f64>) {
    zero_dm(k, m + 2, m + 2);
    for r in 0..m {
        for s in 0..m {
            k[(r, s)] = a[(r, s)];
        }
    }
    for r in 0..2 {
        for j in 0..m {
            k[(j, m + r)] = -c[(r, j)];
            k[(m + r, j)] = -c[(r, j)];
        }
    }
}

/// Solves `K Y = B` in place (Gaussian elimination with partial pivoting; `K` is destroyed,
/// `B` becomes Y). `false` when a pivot is zero or not finite: K is singular. Works on the
/// column-major storage directly (entry (r, s) of an n-row matrix at `r + s·n`).
pub(crate) fn solve_in_place(k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) -> bool {
    let n = k.nrows();
    let rhs = b.ncols();
    if k.ncols() != n || b.nrows() != n {
        return false;
    }
    let kd = k.as_mut_slice();
    let bd = b.as_mut_slice();
    for col in 0..n {
        let column = &kd[col * n..(col + 1) * n];
        let mut p = col;
        for r in col + 1..n {
            if column[r].abs() > column[p].abs() {
                p = r;
            }
        }
        let pivot = column[p];
        if pivot == 0.0 || !pivot.is_finite() {
            return false;
        }
        if p != col {
            for s in 0..n {
                kd.swap(p + s * n, col + s * n);
            }
            for s in 0..rhs {
                bd.swap(p + s * n, col + s * n);
            }
        }
        for r in col + 1..n {
            let factor = kd[r + col * n] / pivot;
            if factor == 0.0 {
                continue;
            }
            for s in col + 1..n {
                kd[r + s * n] -= factor * kd[col + s * n];
            }
            for s in 0..rhs {
                bd[r + s * n] -= factor * bd[col + s * n];
            }
        }
    }
    for col in (0..n).rev() {
        let pivot = kd[col + col * n];
        for s in 0..rhs {
            let mut v = bd[col + s * n];
            for r in col + 1..n {
                v -= kd[col + r * n] * bd[r + s * n];
            }
            bd[col + s * n] = v / pivot;
        }
    }
    true
}
