//! Robust planning (`[select] robust`): each point's objective under deterministic
//! perturbations of chosen sweep variables, and the one value the best list ranks it by.
//!
//! Perturbations (docs/scenario.md, "Robust planning"): the varied variables v_1, v_2, … are
//! taken in the sweep's declaration order, v_i with the i-th prime p_i. Perturbation 0 is the
//! nominal point; perturbation j = 1..=samples moves v_i to v_i + t_i·(2·φ(j, p_i) − 1), where
//! φ is the radical inverse ([`radical_inverse`], the Halton sequence), so every perturbation
//! lies in the box v_i ± t_i and the points fill it evenly whatever `samples` is. Values are in
//! the variables' own units (metres, radians, fractions of an outline for `at`); a moved `at`
//! wraps as any `at` does, other moved values are used as they are, even outside the sweep's
//! range.
//!
//! Each perturbed point is evaluated as a grid point with those values would be, by a second
//! [`crate::run::point::PointEvaluator`] owned by the first (placement, inverse kinematics,
//! collision, forces assigned anew, statuses, modal outputs; nothing allocated per point).
//! Perturbation j of a variable is the same [`offset`] at every grid point, so that evaluator
//! keeps the per-value tables of `scenario/memo.rs` per (grid value, perturbation): the
//! placement, hand solve and own collision test of a perturbed value are computed once, not
//! at every grid point that meets it, with the same results bit for bit.
//! o_j is the objective at perturbation j where its status is `ok` and −∞ elsewhere;
//! [`measure`] makes one value of the samples + 1 of them (the smallest, or the k-th smallest
//! for a quantile). Everything depends only on the point's values, so robust sweeps are the
//! same for any `--threads` or `--shard`.

use crate::scenario::{Measure, Robust};

/// φ(j, p): the radical inverse of `j` in base `p` (the digits of j in base p mirrored about
/// the radix point), computed as one division of integers, the reversed digits over p^m.
/// φ(1, 2) = 1/2, φ(2, 2) = 1/4, φ(3, 2) = 3/4, φ(1, 3) = 1/3, … (φ(0, p) = 0).
pub fn radical_inverse(j: u64, p: u64) -> f64 {
    let (mut n, mut reversed, mut scale) = (j, 0u64, 1u64);
    while n > 0 {
        reversed = reversed * p + n % p;
        scale *= p;
        n /= p;
    }
    reversed as f64 / scale as f64
}

/// The offset of perturbation `j` of a variable with tolerance `t` and prime `p`:
/// t·(2·φ(j, p) − 1); 0 for perturbation 0.
#[inline]
pub fn offset(j: usize, t: f64, p: u64) -> f64 {
    if j == 0 {
        return 0.0;
    }
    t * (2.0 * radical_inverse(j as u64, p) - 1.0)
}

/// The values of perturbation `j` of the point `nominal` into `out` (one per sweep variable):
/// the nominal values with each varied one moved by its [`offset`], v + t·(2φ − 1).
#[inline]
pub fn perturbed(robust: &Robust, nominal: &[f64], j: usize, out: &mut [f64]) {
    out.copy_from_slice(nominal);
    for v in &robust.vary {
        out[v.var] = nominal[v.var] + offset(j, v.tolerance, v.prime);
    }
}

/// The robust measure of one point (defined beside [`crate::analysis::Analysis`], which holds
/// it, so that the analysis does not depend on this module).
pub use crate::analysis::RobustOutcome;

/// The k of a quantile q over n values: max(1, ⌈q·n − 1e-9⌉), at most n.
pub fn quantile_rank(q: f64, n: usize) -> usize {
    ((q * n as f64 - 1e-9).ceil().max(1.0) as usize).min(n)
}

/// One value of the o_j (−∞ for a point that is not `ok`): the smallest for `Worst`, the k-th
/// smallest ([`quantile_rank`]) for a quantile. `scratch` (as long as `o`) is reordered; `o`
/// is not. Allocation-free.
pub fn measure(measure: Measure, o: &[f64], scratch: &mut [f64]) -> f64 {
    match measure {
        Measure::Worst => o.iter().copied().fold(f64::INFINITY, f64::min),
        Measure::Quantile(q) => {
            let k = quantile_rank(q, o.len());
            scratch.copy_from_slice(o);
            let (_, kth, _) = scratch.select_nth_unstable_by(k - 1, f64::total_cmp);
            *kth
        }
    }
}

/// The perturbation holding the smallest of the o_j (the first on a tie).
pub fn argmin_first(o: &[f64]) -> usize {
    let mut best = 0;
    for (j, &v) in o.iter().enumerate() {
        if v < o[best] {
            best = j;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_rank_follows_the_contract() {
        assert_eq!(quantile_rank(0.5, 33), 17);
        assert_eq!(quantile_rank(0.01, 17), 1);
        assert_eq!(quantile_rank(0.25, 4), 1);
        assert_eq!(quantile_rank(0.999, 2), 2);
    }
}
