//! `[forces] assign = "max_stability"` for one grasp: among the admissible contact forces
//! (equilibrium, `grip ≤ λ_i ≤ limit`, the friction cones of rolling contacts, normal forces at
//! sliding ones), those that maximise the `[select]` objective evaluated on H of those forces.
//!
//! Frames and units as in [`crate::forces::equilibrium`]: everything in Σb, forces in N, the force
//! variables `f = [λ_1, γ_1, λ_2, γ_2, …]` (normal push and tangential force per contact), the
//! force on finger i `λ_i n_i − γ_i t_i` ([`finger_force`]). The objective is
//! `weighted_lambda_min` (`λ_min(D H D)`, units of `[select] scale`) or `modal_lambda_min`
//! (`λ_min(L⁻¹ H L⁻ᵀ)`, 1/s², `M = L Lᵀ`), chosen by the [`Weighting`].
//!
//! # All contacts roll, every finger has two joints
//! H is affine in the forces (Eqs. 44–47 and 58–59 are linear in `f_Lf` at a fixed
//! configuration; `tests/max_stability.rs` and `tests/max_stability_cli.rs` check it), so the
//! model `H(f) = H0 + Σ_k f_k H_k` is read off the analysis itself ([`analyze_into`]) at `f = 0`
//! and at `limit·e_k` ([`AffineStiffness::from_fn`]): no second formula for H. The objective is
//! then concave and [`maximize`] returns the least-norm forces within a certified gap of the
//! global optimum, with the bound. Its least-norm stage answers the least-norm admissible forces
//! whose objective is within [`LEAST_NORM_SLACK`] of the bound; where the `min_norm` forces (the
//! least-norm admissible forces of all) are within it, they are that answer exactly, and are
//! reported (the barrier only approaches such a vertex from the interior: Example 1 with a
//! weight, where the cones set the least squeeze and the stiffness falls with squeeze). The
//! forces are checked like every other assignment ([`verify_forces`]). Where [`maximize`]
//! certifies no optimum (admissible forces without an interior, as where the weight needs
//! exactly the friction that `limit` allows) or its forces fail that check, the local path below
//! answers instead: the forces the LP methods find are never lost. Where there was no interior,
//! the local answer is certified from that point alone ([`bound_at`], on the same affine
//! model); where the bound meets it to [`GAP_TOL`] (always where the admissible forces are one
//! point) it is reported as the global optimum with that bound, else without a bound.
//!
//! # A contact slides, or a finger has more than two joints
//! H is not affine there (U_αα enters non-linearly; the internal motion of a redundant finger
//! enters through a Schur complement of the general route). First, each sliding contact of a
//! two-joint finger keeps only the normal pushes at which U_αα > 0 (U_αα is affine in that
//! finger's push: `MostStable::narrow_to_stable_sliding`); where none is left no forces count
//! and the point is `infeasible`. The LP methods `min_norm`, `min_max` and
//! (with a rolling contact) `max_margin` give admissible starts; each is scored by the true
//! objective (through the analysis), forces at which the analysis is not `ok` (a sliding
//! finger's U_αα ≤ 0 above all) not counting; [`local_ascent`] climbs from the best start (the
//! first in that order on ties), and its end replaces the start only where it gains more than
//! [`ASCENT_NOISE`] (relative). The result is never worse than that start, the optimum is
//! local, and no bound is certified. Where no start has an objective, the forces of the first
//! method that solved (`min_norm` first) are written and the analysis' status tells why
//! ([`Found::NoObjective`]).
//!
//! Every score is the analysis' own number (`weighted_lambda_min` of [`analyze_into`] with the
//! scenario's scale, or `modal_lambda_min` of [`modal_min`]), so the value the point evaluator
//! reports at the written forces is the value the search saw. Nothing here depends on an earlier
//! call (the scratch grasp is rewritten from the grasp every time), so results are the same for
//! any thread count or shard.

use crate::analysis::modal::modal_min;
use crate::analysis::{analyze_into, Analysis, ForceOptimum};
use crate::forces::equilibrium::{
    verify_forces, AssignMethod, ForceAssigner, ForceContact, ForceProblem, ForceStatus,
};
use crate::forces::stability_opt::{
    bound_at, finger_force, local_ascent, maximize, AffineStiffness, ForcePolytope, OptStatus,
    PolytopeContact, Probe, Weighting, GAP_TOL, LEAST_NORM_SLACK,
};
use crate::math::eigen::min_eigenvalue_fast as sym_min;
use crate::math::geometry::{Mat3, Vec2, Vec3};
use crate::mechanics::contact::ContactMode;
use crate::model::status::Status;
use crate::model::Grasp;

/// Objective evaluations allowed to the local ascent of a grasp with sliding contacts.
pub const ASCENT_EVALUATIONS: usize = 2000;

/// Relative gain below which the local ascent's end is not preferred to its start.
pub const ASCENT_NOISE: f64 = 1e-9;

/// One `max_stability` problem: the grasp's contacts and bounds and the objective.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    /// The contacts in finger order (Σb), as for the equilibrium programs.
    pub contacts: &'a [ForceContact],
    /// Minimum normal push (N) at every contact without its own ([`ForceContact::grip`]).
    pub grip: f64,
    /// Maximum normal push (N) at every contact without its own ([`ForceContact::limit`]).
    pub limit: f64,
    /// The objective's weighting.
    pub weighting: Weighting,
    /// The `[select] scale` the analysis is run with (D of `weighted_lambda_min`).
    pub scale: Vec3,
}

/// What [`MostStable::assign`] wrote into the grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Found {
    /// The most stable forces found.
    Optimum {
        /// Global (all contacts roll) or local.
        kind: ForceOptimum,
        /// A certified upper bound on the objective (global optima only).
        bound: Option<f64>,
    },
    /// No admissible forces that were tried have an objective (H undefined, or a sliding
    /// finger unstable at every start): the forces of the first LP method that solved
    /// (`min_norm`, else `min_max`, else `max_margin`) were written.
    NoObjective,
}

/// The score of an analysed grasp under `weighting`, as the point evaluator reports it.
pub fn score(weighting: &Weighting, a: &Analysis) -> Option<f64> {
    match weighting {
        Weighting::Scale(_) => a.weighted_lambda_min,
        Weighting::Modal(m) => a.h.as_ref().map(|h| modal_min(h, m).0),
    }
}

/// Solves `max_stability` problems, reusing a scratch grasp and analysis. Keep one per worker.
#[derive(Clone, Debug)]
pub struct MostStable {
    scratch: Grasp,
    analysis: Analysis,
    polytope_contacts: Vec<PolytopeContact>,
    /// Each contact's interval of normal pushes (N) for the current request, narrowed where a
    /// sliding finger's U_αα ≤ 0 (see [`MostStable::narrow_to_stable_sliding`]).
    bounds: Vec<(f64, f64)>,
    /// The request's contacts with those intervals as their own bounds.
    contacts: Vec<ForceContact>,
    /// Finger forces of the last candidate checked.
    forces: Vec<Vec2>,
    /// Normal pushes of the last candidate checked.
    normal: Vec<f64>,
    /// The force variables last accepted, `[λ_1, γ_1, …]`.
    accepted: Vec<f64>,
}

/// Writes the force variables `f` into the fingers of `grasp`.
fn write_forces(grasp: &mut Grasp, contacts: &[ForceContact], f: &[f64]) {
    for (i, (finger, c)) in grasp.fingers.iter_mut().zip(contacts).enumerate() {
        finger.force = finger_force(c.normal, f[2 * i], f[2 * i + 1]);
    }
}

/// The analysis of `scratch` at forces `f` into `out`.
fn analyse_at(
    scratch: &mut Grasp,
    out: &mut Analysis,
    contacts: &[ForceContact],
    scale: &Vec3,
    f: &[f64],
) {
    write_forces(scratch, contacts, f);
    out.reset(Status::Ok);
    analyze_into(scratch, scale, out);
}

impl MostStable {
    /// A solver for grasps shaped like `template` (its scratch grasp starts as a copy).
    #[must_use]
    pub fn new(template: &Grasp) -> Self {
        let n = template.fingers.len();
        Self {
            scratch: template.clone(),
            analysis: Analysis::with_capacity(n),
            polytope_contacts: Vec::with_capacity(n),
            bounds: Vec::with_capacity(n),
            contacts: Vec::with_capacity(n),
            forces: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            accepted: Vec::with_capacity(2 * n),
        }
    }

    /// Finds the most stable admissible forces of `grasp` (geometry and stiffness as
    /// instantiated; its finger forces are overwritten) and writes them into its fingers.
    /// `lp` runs the equilibrium programs (starts for sliding grasps).
    ///
    /// # Errors
    /// [`Status::Infeasible`] when no forces are admissible, [`Status::SolverFailed`] when none
    /// could be found or certified, [`Status::InvalidInput`] for a malformed request (contacts
    /// that do not match the fingers, non-finite bounds).
    pub fn assign(
        &mut self,
        grasp: &mut Grasp,
        request: &Request<'_>,
        lp: &mut ForceAssigner,
    ) -> Result<Found, Status> {
        let contacts = request.contacts;
        if contacts.len() != grasp.fingers.len() || contacts.is_empty() {
            return Err(Status::InvalidInput);
        }
        if !(request.grip.is_finite() && request.limit.is_finite()) {
            return Err(Status::InvalidInput);
        }
        let bounds = |c: &ForceContact| {
            (
                c.grip.unwrap_or(request.grip),
                c.limit.unwrap_or(request.limit),
            )
        };
        if contacts.iter().any(|c| {
            let (grip, limit) = bounds(c);
            !(grip.is_finite() && limit.is_finite())
        }) {
            return Err(Status::InvalidInput);
        }
        if contacts.iter().any(|c| {
            let (grip, limit) = bounds(c);
            limit < grip
        }) {
            return Err(Status::Infeasible);
        }
        self.scratch.clone_from(grasp);
        let object = grasp.object;
        // H is affine in the forces where every contact rolls and every finger has two joints
        // (with more, the internal joint motion enters through a Schur complement).
        let affine = grasp
            .fingers
            .iter()
            .all(|f| f.contact.mode == ContactMode::Rolling && f.joint_count() == 2);
        // Each contact's interval of normal pushes, narrowed for a sliding two-joint finger to
        // where its U_αα > 0 (forces elsewhere do not count); an empty one: no forces count.
        self.bounds.clear();
        self.bounds.extend(contacts.iter().map(bounds));
        if !affine {
            self.narrow_to_stable_sliding(grasp, request)?;
        }
        // Moved out of `self` while the search borrows it mutably (their buffers are kept).
        let own = std::mem::take(&mut self.bounds);
        let mut narrowed = std::mem::take(&mut self.contacts);
        narrowed.clear();
        narrowed.extend(
            contacts
                .iter()
                .zip(&own)
                .map(|(c, &(grip, limit))| ForceContact {
                    grip: Some(grip),
                    limit: Some(limit),
                    ..*c
                }),
        );
        let contacts = &narrowed[..];
        self.polytope_contacts.clear();
        self.polytope_contacts
            .extend(contacts.iter().map(|c| PolytopeContact {
                point: c.point,
                normal: c.normal,
                friction: c.friction,
            }));
        let polytope = ForcePolytope::with_bounds(
            &self.polytope_contacts,
            object.pose.p,
            object.com_b(),
            object.weight(),
            |i| own[i],
        );
        let problem = ForceProblem {
            contacts,
            origin: object.pose.p,
            com: object.com_b(),
            weight: object.weight(),
            grip: request.grip,
            limit: Some(request.limit),
            method: AssignMethod::MinNorm,
        };
        let found = if affine {
            self.global(&polytope, &problem, request, lp)
        } else {
            self.local(&polytope, &problem, request, lp)
        };
        if found.is_ok() {
            write_forces(grasp, contacts, &self.accepted);
        }
        self.bounds = own;
        self.contacts = narrowed;
        found
    }

    /// Narrows `self.bounds` of each sliding contact of a two-joint finger to the normal pushes
    /// at which its U_αα > 0. For two joints U_αα is affine in the finger's force (the force
    /// Hessian `S_kf` and the curvature term of Eq. 28 are linear in it, the springs' part does
    /// not depend on it), and a sliding finger's force is its normal push λ times −n: so
    /// U_αα(λ) = a + b λ, read from the analysis at λ = 1 and 2 and checked at λ = 1/2. Forces
    /// outside the narrowed interval do not count for `max_stability` (SCENARIO.md); where it
    /// is empty no forces count: [`Status::Infeasible`]. A finger whose U_αα is not defined
    /// there, or not affine to 1e-9, keeps its interval (the search then scores as before).
    fn narrow_to_stable_sliding(
        &mut self,
        grasp: &Grasp,
        request: &Request<'_>,
    ) -> Result<(), Status> {
        let n = grasp.fingers.len();
        let sliding: Vec<usize> = (0..n)
            .filter(|&i| {
                let f = &grasp.fingers[i];
                f.contact.mode == ContactMode::Sliding && f.joint_count() == 2
            })
            .collect();
        if sliding.is_empty() {
            return Ok(());
        }
        let mut u = [vec![None; n], vec![None; n], vec![None; n]];
        for (k, push) in [1.0, 2.0, 0.5].into_iter().enumerate() {
            let f: Vec<f64> = (0..n).flat_map(|_| [push, 0.0]).collect();
            analyse_at(
                &mut self.scratch,
                &mut self.analysis,
                request.contacts,
                &request.scale,
                &f,
            );
            for &i in &sliding {
                u[k][i] = self
                    .analysis
                    .fingers()
                    .get(i)
                    .and_then(|fo| fo.stiffness.u_alpha_alpha)
                    .filter(|v| v.is_finite());
            }
        }
        for &i in &sliding {
            let (Some(u1), Some(u2), Some(uh)) = (u[0][i], u[1][i], u[2][i]) else {
                continue;
            };
            let b = u2 - u1;
            let a = u1 - b;
            let scale = a.abs() + b.abs();
            if (a + 0.5 * b - uh).abs() > 1e-9 * scale {
                continue;
            }
            let (grip, limit) = &mut self.bounds[i];
            if b.abs() <= 1e-12 * scale {
                if a <= 0.0 {
                    return Err(Status::Infeasible);
                }
                continue;
            }
            // The root, moved 1e-6 (relative) to the stable side.
            let root = -a / b;
            let margin = 1e-6 * root.abs().max(f64::MIN_POSITIVE);
            if b < 0.0 {
                *limit = limit.min(root - margin);
            } else {
                *grip = grip.max(root + margin);
            }
            if *limit < *grip {
                return Err(Status::Infeasible);
            }
        }
        Ok(())
    }

    /// Accepts `f` when it passes the equilibrium module's final check.
    fn accept(&mut self, problem: &ForceProblem<'_>, f: &[f64]) -> bool {
        self.forces.clear();
        self.forces.extend(
            problem
                .contacts
                .iter()
                .enumerate()
                .map(|(i, c)| finger_force(c.normal, f[2 * i], f[2 * i + 1])),
        );
        self.normal.clear();
        self.normal.extend(f.iter().step_by(2));
        if f.len() == 2 * problem.contacts.len()
            && f.iter().all(|v| v.is_finite())
            && verify_forces(problem, &self.normal, &self.forces)
        {
            self.accepted.clear();
            self.accepted.extend_from_slice(f);
            true
        } else {
            false
        }
    }

    /// All contacts roll: the certified global optimum of the affine model.
    fn global(
        &mut self,
        polytope: &ForcePolytope,
        problem: &ForceProblem<'_>,
        request: &Request<'_>,
        lp: &mut ForceAssigner,
    ) -> Result<Found, Status> {
        let (scratch, analysis) = (&mut self.scratch, &mut self.analysis);
        let model = AffineStiffness::from_fn(polytope.n, request.limit, |f| {
            analyse_at(scratch, analysis, problem.contacts, &request.scale, f);
            analysis.h
        });
        let Some(model) = model else {
            // H is undefined at some of the unit forces (a singular finger, κo + κf ≤ 0): no
            // model; the local path scores the admissible starts themselves.
            return self.local(polytope, problem, request, lp);
        };
        let (b0, bk): (Mat3, Vec<Mat3>) = model.weighted(&request.weighting);
        let r = maximize(polytope, &b0, &bk);
        let found = Found::Optimum {
            kind: ForceOptimum::Global,
            bound: Some(r.bound),
        };
        match r.status {
            OptStatus::Infeasible => return Err(Status::Infeasible),
            // No certified optimum: admissible forces without an interior to follow a barrier
            // path in (the weight needing exactly the friction that `limit` allows, say). The
            // LP methods still find such forces: the local path answers, and its answer is
            // global where a bound from that point alone meets it (`bound_at`: always where
            // the admissible forces are one point). λ_min of the affine model is concave, so a
            // certified local answer is the global optimum.
            OptStatus::SolverFailed => {
                let found = self.local(polytope, problem, request, lp)?;
                return Ok(self.certified(found, polytope, &b0, &bk));
            }
            OptStatus::Optimal => {}
        }
        // The least-norm stage's answer is the least-norm admissible force whose objective is
        // within `LEAST_NORM_SLACK` of the bound. Where the least-norm admissible force of all
        // (`min_norm`) qualifies, it is that answer exactly: the barrier only approaches it
        // from the interior (a vertex optimum, as where the cones set the least squeeze).
        let slack = LEAST_NORM_SLACK * r.bound.abs().max(1.0);
        if let Ok(f) = self.min_norm(problem, lp) {
            analyse_at(
                &mut self.scratch,
                &mut self.analysis,
                problem.contacts,
                &request.scale,
                &f,
            );
            let value = (self.analysis.status == Status::Ok)
                .then(|| score(&request.weighting, &self.analysis))
                .flatten();
            if value.is_some_and(|v| v >= r.bound - slack) && self.accept(problem, &f) {
                return Ok(found);
            }
        }
        if self.accept(problem, &r.forces) {
            Ok(found)
        } else {
            self.local(polytope, problem, request, lp)
        }
    }

    /// `found` (the local path's answer of an all-rolling grasp, `self.accepted`) as the
    /// global optimum where [`bound_at`] certifies it to [`GAP_TOL`] on the affine model
    /// `(b0, bk)`; else as it is.
    fn certified(&self, found: Found, polytope: &ForcePolytope, b0: &Mat3, bk: &[Mat3]) -> Found {
        if !matches!(found, Found::Optimum { .. }) {
            return found;
        }
        let f = &self.accepted;
        let Some(bound) = bound_at(polytope, b0, bk, f) else {
            return found;
        };
        let b = b0 + bk.iter().zip(f).map(|(m, &fk)| m * fk).sum::<Mat3>();
        let value = sym_min(&b);
        if bound.is_finite() && value.is_finite() && bound - value <= GAP_TOL * value.abs().max(1.0)
        {
            Found::Optimum {
                kind: ForceOptimum::Global,
                bound: Some(bound.max(value)),
            }
        } else {
            found
        }
    }

    /// The `min_norm` force variables `[λ_1, γ_1, …]` of the problem, or the status of the
    /// equilibrium program where it does not solve.
    fn min_norm(
        &mut self,
        problem: &ForceProblem<'_>,
        lp: &mut ForceAssigner,
    ) -> Result<Vec<f64>, ForceStatus> {
        self.forces.clear();
        self.forces.resize(problem.contacts.len(), Vec2::zeros());
        let p = ForceProblem {
            method: AssignMethod::MinNorm,
            ..*problem
        };
        match lp.assign(&p, &mut self.forces).status {
            ForceStatus::Ok => Ok(lp
                .lambda()
                .iter()
                .zip(lp.gamma())
                .flat_map(|(&l, &g)| [l, g])
                .collect()),
            status => Err(status),
        }
    }

    /// A contact slides: local ascent from the best of the LP methods.
    fn local(
        &mut self,
        polytope: &ForcePolytope,
        problem: &ForceProblem<'_>,
        request: &Request<'_>,
        lp: &mut ForceAssigner,
    ) -> Result<Found, Status> {
        let rolling = problem.contacts.iter().any(|c| c.friction.is_some());
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut first: Option<Vec<f64>> = None;
        let mut infeasible = false;
        let mut scratch_forces = vec![Vec2::zeros(); problem.contacts.len()];
        for method in [
            AssignMethod::MinNorm,
            AssignMethod::MinMax,
            AssignMethod::MaxMargin,
        ] {
            if method == AssignMethod::MaxMargin && !rolling {
                continue;
            }
            let p = ForceProblem { method, ..*problem };
            match lp.assign(&p, &mut scratch_forces).status {
                ForceStatus::Ok => {}
                ForceStatus::Infeasible => {
                    // The three methods share their constraints: none can succeed.
                    infeasible = true;
                    break;
                }
                _ => continue,
            }
            let f: Vec<f64> = lp
                .lambda()
                .iter()
                .zip(lp.gamma())
                .flat_map(|(&l, &g)| [l, g])
                .collect();
            analyse_at(
                &mut self.scratch,
                &mut self.analysis,
                problem.contacts,
                &request.scale,
                &f,
            );
            let value = (self.analysis.status == Status::Ok)
                .then(|| score(&request.weighting, &self.analysis))
                .flatten()
                .filter(|v| v.is_finite());
            if let Some(v) = value {
                if best.as_ref().is_none_or(|(b, _)| v > *b) {
                    best = Some((v, f.clone()));
                }
            }
            first.get_or_insert(f);
        }
        let Some((start_value, start)) = best else {
            return match first {
                Some(f) if self.accept(problem, &f) => Ok(Found::NoObjective),
                Some(_) => Err(Status::SolverFailed),
                None if infeasible => Err(Status::Infeasible),
                None => Err(Status::SolverFailed),
            };
        };
        let (scratch, analysis) = (&mut self.scratch, &mut self.analysis);
        let ascent = local_ascent(polytope, &start, ASCENT_EVALUATIONS, |f| {
            analyse_at(scratch, analysis, problem.contacts, &request.scale, f);
            let h = analysis.h?;
            Some(Probe {
                matrix: request.weighting.apply(&h),
                value: (analysis.status == Status::Ok)
                    .then(|| score(&request.weighting, analysis))
                    .flatten(),
            })
        });
        let local = Found::Optimum {
            kind: ForceOptimum::Local,
            bound: None,
        };
        // A gain at the level of rounding is no gain: it would only trade the start's exact
        // bounds for the ascent's tolerance on them.
        let noise = ASCENT_NOISE * start_value.abs().max(1.0);
        match ascent {
            Some(a) if a.value > start_value + noise && self.accept(problem, &a.forces) => {
                Ok(local)
            }
            // The start passed the same check as an LP answer.
            _ if self.accept(problem, &start) => Ok(local),
            _ => Err(Status::SolverFailed),
        }
    }
}
