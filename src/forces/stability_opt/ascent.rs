//! Local ascent of `λ_min(B(f))` inside the polytope where H is not affine in the forces
//! (sliding contacts, fingers of more than two joints): a trust-region method on affine models
//! built by central differences.

use super::*;

/// The result of [`local_ascent`].
#[derive(Clone, Debug, PartialEq)]
pub struct Ascent {
    /// The best forces found (N).
    pub forces: Vec<f64>,
    /// The objective there.
    pub value: f64,
    /// Evaluations of the grasp used.
    pub evaluations: usize,
}

/// What [`local_ascent`] learns from one evaluation of the grasp at forces f.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// The objective's matrix `B(f) = W H(f) Wᵀ`, wherever H exists (also at forces off
    /// equilibrium: the affine models are built from such evaluations).
    pub matrix: Mat3,
    /// The objective `λ_min(B(f))` as reported, where the forces count (admissible forces at
    /// which the grasp is `ok`, a sliding finger's `U_αα > 0` above all); `None` elsewhere.
    pub value: Option<f64>,
}

/// Initial trust-region radius of [`local_ascent`], relative to the force scale F (the largest
/// bound of a variable).
pub(super) const ASCENT_RADIUS: f64 = 0.1;
/// Radius below which the ascent stops (relative to F).
pub(super) const ASCENT_MIN_RADIUS: f64 = 1e-9;
/// Central-difference step of the affine models (relative to F).
pub(super) const ASCENT_STEP: f64 = 1e-6;
/// Predicted gain (relative to the value) below which the ascent has converged.
pub(super) const ASCENT_PREDICTED: f64 = 1e-12;
/// Halvings of a rejected step that the ascent tries along it.
pub(super) const ASCENT_HALVINGS: usize = 6;
/// The eigenvalue cap of the ascent's models, in units of the model's largest change over its
/// box.
pub(super) const ASCENT_CAP: f64 = 1e3;

/// Local ascent of `λ_min(B(f))` inside the polytope, for grasps whose H is not affine in the
/// forces (sliding contacts, fingers of more than two joints).
///
/// `probe(f)` evaluates the grasp at forces `f = [λ_1, γ_1, …]` ([`Probe`]; `None` where H does
/// not exist). From the admissible `start` (with a value) it runs a trust-region method on
/// affine models. At the current forces x, B is linearised by central differences (step 1e-6
/// of the force scale F) in every variable that is not fixed; the model's λ_min, a concave
/// function, is maximised over the polytope shifted to x and cut to the box `|f − x|∞ ≤ r` by the
/// barrier method of [`maximize`] (phase 1 and 2, to a gap of 1e-12 of the model's scale, without
/// certificate or least-norm choice), and its answer replaces x where the true objective rises.
/// The model is written in B(x)'s eigenbasis with the eigenvalues that lie more than 1e3 times the
/// model's largest change over the box above λ_min capped there: they cannot become the minimum
/// in the box, the cap moves the model's λ_min by at most 1e-3 of its change, and it scales the
/// subproblem to λ_min rather than to λ_max (which is 1e3–1e4 times larger in typical grasps, and
/// would otherwise limit the solve to ~1e-8 relative). The radius doubles after a step that
/// gains at least ¾ of the predicted gain, halves after one below ¼; a step that loses is
/// halved along its direction up to six times on the true objective (its points are admissible),
/// and where that fails too the radius shrinks fourfold. The ascent stops where the model
/// predicts no gain above 1e-12 (relative) on a box small enough for the cap to resolve that,
/// where r falls below 1e-9 F, or after `max_evaluations`.
///
/// Why this and not a derivative-free simplex (the method before): the optimum of such grasps
/// often lies on the polytope's boundary (the cones of the rolling contacts, the grip) or where
/// λ_min is double, and a simplex that ranks outside points worst creeps towards a boundary
/// optimum and stops short of it, or, from an LP method's vertex whose neighbourhood is a thin
/// wedge, does not move at all (up to 8.7 % short on `max_stability_sliding_below` swept over the
/// height of the centre of gravity and the friction coefficient). Each
/// model solve lands on the boundary or the eigenvalue crossing as the global solver does; at a
/// smooth interior optimum the steps converge linearly, about fivefold per solve.
///
/// The start must be admissible to 1e-9 of F (the tolerance of the crate's force checks), as the
/// other methods' forces are; every trial point is admissible to the start's violation or 1e-12
/// F. The result is never worse than the start; `None` when `start` is not admissible or has no
/// value.
pub fn local_ascent(
    polytope: &ForcePolytope,
    start: &[f64],
    max_evaluations: usize,
    mut probe: impl FnMut(&[f64]) -> Option<Probe>,
) -> Option<Ascent> {
    let n = polytope.n;
    if start.len() != n || polytope.lo.len() != n || polytope.hi.len() != n {
        return None;
    }
    let fscale = polytope
        .lo
        .iter()
        .chain(&polytope.hi)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if !(fscale.is_finite() && fscale > 0.0 && start.iter().all(|v| v.is_finite())) {
        return None;
    }
    let start_violation = polytope.violation(start);
    if start_violation > 1e-9 * fscale.max(1.0) {
        return None;
    }
    let tol = start_violation.max(1e-12 * fscale);
    let first = probe(start)?;
    let mut value = first.value.filter(|v| v.is_finite())?;
    let mut evaluations = 1;
    let mut x = start.to_vec();
    let mut bx = first.matrix;
    let free: Vec<usize> = (0..n)
        .filter(|&k| polytope.hi[k] - polytope.lo[k] > ROW_TOL * fscale)
        .collect();
    let step = ASCENT_STEP * fscale;
    let mut radius = ASCENT_RADIUS * fscale;
    // The model at x: B(x)'s eigenvalues and, rotated into its eigenbasis, ∂B/∂f_k.
    let mut model: Option<(Vec3, Vec<Mat3>)> = None;
    let mut sub = polytope.clone();
    let mut probe_at = x.clone();
    while !free.is_empty() && radius >= ASCENT_MIN_RADIUS * fscale {
        if model.is_none() {
            if evaluations + 2 * free.len() > max_evaluations {
                break;
            }
            let e = crate::math::eigen::eigen_sym(&bx);
            let v = Mat3::from_columns(&[e.vector(0), e.vector(1), e.vector(2)]);
            let mut bk = vec![Mat3::zeros(); n];
            for &k in &free {
                probe_at.copy_from_slice(&x);
                probe_at[k] = x[k] + step;
                let up = probe(&probe_at);
                probe_at[k] = x[k] - step;
                let down = probe(&probe_at);
                evaluations += 2;
                let (Some(up), Some(down)) = (up, down) else {
                    return Some(Ascent {
                        forces: x,
                        value,
                        evaluations,
                    });
                };
                let d = v.transpose() * ((up.matrix - down.matrix) / (2.0 * step)) * v;
                bk[k] = (d + d.transpose()) * 0.5;
            }
            model = Some((e.values, bk));
        }
        let Some((lambda, bk)) = model.as_ref() else {
            break;
        };
        if evaluations >= max_evaluations {
            break;
        }
        // The step u = f − x on the polytope shifted to x (a row that x violates within the
        // tolerance counts as met there) and cut to the box |u|∞ ≤ r.
        for (i, row) in polytope.a.chunks(n).enumerate() {
            sub.b[i] = polytope.b[i] - dot(row, &x);
        }
        for (i, row) in polytope.g.chunks(n).enumerate() {
            sub.h[i] = (polytope.h[i] - dot(row, &x)).max(0.0);
        }
        for k in 0..n {
            let (lo, hi) = (polytope.lo[k] - x[k], polytope.hi[k] - x[k]);
            if free.contains(&k) {
                sub.lo[k] = lo.min(0.0).max(-radius);
                sub.hi[k] = hi.max(0.0).min(radius);
            } else {
                sub.lo[k] = 0.0;
                sub.hi[k] = 0.0;
            }
        }
        // In B(x)'s eigenbasis, eigenvalues more than K times the model's largest change over
        // the box above λ_min cannot become the minimum there: capping them at that level
        // changes the model's λ_min by at most 1/K of its change, and scales the subproblem to
        // what matters in the box (so its barrier resolves λ_min, not λ_max).
        let change: f64 = radius * bk.iter().map(|m| m.norm()).sum::<f64>();
        let cap = lambda[0] + ASCENT_CAP * change;
        let b0 = Mat3::from_diagonal(&Vec3::new(
            lambda[0],
            lambda[1].min(cap),
            lambda[2].min(cap),
        ));
        let Some((u, predicted_value)) = model_optimum(&sub, &b0, bk) else {
            radius *= 0.25;
            continue;
        };
        let predicted = predicted_value - lambda[0];
        if predicted <= ASCENT_PREDICTED * value.abs().max(1e-300) {
            // No gain the model resolves. Its solve resolves ~1e-12 of its scale, which the cap
            // brings down to a few |λ_min| only on a small enough box: shrink to that box once
            // before concluding.
            let total: f64 = bk.iter().map(|m| m.norm()).sum();
            let resolving = 10.0 * lambda[0].abs() / (ASCENT_CAP * total);
            // (A NaN, from a zero derivative, ends the ascent too.)
            if resolving.is_nan() || resolving >= 0.5 * radius {
                break;
            }
            radius = resolving;
            continue;
        }
        for k in 0..n {
            probe_at[k] = if free.contains(&k) { x[k] + u[k] } else { x[k] };
        }
        if polytope.violation(&probe_at) > tol {
            radius *= 0.25;
            continue;
        }
        evaluations += 1;
        let trial = probe(&probe_at);
        let gain = trial
            .and_then(|t| t.value.filter(|v| v.is_finite()).map(|v| (v - value, t)))
            .filter(|(g, _)| *g > 0.0);
        match gain {
            Some((g, t)) => {
                let moved = u.iter().fold(0.0f64, |a, q| a.max(q.abs()));
                x.copy_from_slice(&probe_at);
                value = t.value.unwrap_or(value);
                bx = t.matrix;
                model = None;
                let ratio = g / predicted;
                if ratio >= 0.75 && moved >= 0.5 * radius {
                    radius = (2.0 * radius).min(fscale);
                } else if ratio < 0.25 {
                    radius *= 0.5;
                }
            }
            None => {
                // The model overshoots along u: the true objective along the segment, halving
                // the step (points between x and x + u are admissible as both ends are).
                let moved = u.iter().fold(0.0f64, |a, q| a.max(q.abs()));
                let mut alpha = 0.5;
                let mut found = None;
                for _ in 0..ASCENT_HALVINGS {
                    if evaluations >= max_evaluations {
                        break;
                    }
                    for k in 0..n {
                        probe_at[k] = if free.contains(&k) {
                            x[k] + alpha * u[k]
                        } else {
                            x[k]
                        };
                    }
                    evaluations += 1;
                    let better = probe(&probe_at).and_then(|t| {
                        t.value
                            .filter(|v| v.is_finite() && *v > value)
                            .map(|v| (v, t))
                    });
                    if better.is_some() {
                        found = better;
                        break;
                    }
                    alpha *= 0.5;
                }
                match found {
                    Some((v, t)) => {
                        x.copy_from_slice(&probe_at);
                        value = v;
                        bx = t.matrix;
                        model = None;
                        radius = (2.0 * alpha * moved).min(radius);
                    }
                    None => radius *= 0.25,
                }
            }
        }
    }
    Some(Ascent {
        forces: x,
        value,
        evaluations,
    })
}
