//! Closed forms of the paper's Example 1 (Sec. 9) that more than one test file compares
//! against, written once. Plain arrays, row-major, so that they depend on no library type.

const SQRT2: f64 = std::f64::consts::SQRT_2;

/// Eq. (72): the joint stiffness of finger 1 (2R, Fig. 15) that behaves at a sliding contact
/// like the prismatic stiffness `diag(sx, sy)`, at contact force `fx`. Finger 2 is the mirror
/// image and has the same joint-space matrix.
pub fn eq72(sx: f64, sy: f64, fx: f64) -> [[f64; 2]; 2] {
    let s11 = 36.0 * sx / 20000.0;
    let s12 = 6.0 * (3.0 * sx + 50.0 * SQRT2 * fx) / 20000.0;
    let s22 = 3.0 * (3.0 * (sx + sy) + 100.0 * SQRT2 * fx) / 20000.0;
    [[s11, s12], [s12, s22]]
}

/// Eq. (79): the same for a rolling contact.
pub fn eq79(sx: f64, sy: f64, fx: f64) -> [[f64; 2]; 2] {
    let s11 = (72.0 * sx + sy + 200.0 * fx) / 40000.0;
    let s12 = (36.0 * sx + (1.0 + 3.0 * SQRT2) * (sy + 200.0 * fx)) / 40000.0;
    let s22 = (18.0 * sx + (19.0 + 6.0 * SQRT2) * sy + 200.0 * (1.0 + 3.0 * SQRT2) * fx) / 40000.0;
    [[s11, s12], [s12, s22]]
}
