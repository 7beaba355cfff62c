//! One grid point, from scenario to result: variable values → concrete grasp → contact
//! forces (given, or assigned by the equilibrium step) → stiffness analysis.
//!
//! A [`PointEvaluator`] owns every buffer the path needs, so evaluating a point allocates
//! nothing once the evaluator exists; keep one per worker thread. `analyze` and `sweep` both
//! go through it, so a sweep row and `analyze` of the same point agree exactly.

use crate::analysis::detail::{grasp_detail_into, GraspDetail};
use crate::analysis::{analyze_into, first_non_finite, first_non_finite_added, Analysis, Invalid};
use crate::forces::equilibrium::{
    AssignMethod, ForceAssigner, ForceContact, ForceProblem, ForceStatus,
};
use crate::forces::stability_forces::{Found, MostStable, Request};
use crate::forces::stability_opt::Weighting;
use crate::math::geometry::wrap_angle;
use crate::math::geometry::{Vec2, Vec3};
use crate::mechanics::collision::{self, FingerBody};
use crate::mechanics::contact::ContactMode;
use crate::model::status::Status;
use crate::model::{BasePlacement, Grasp};
use crate::scenario::{
    known_outputs, FieldPath, FingerKnown, ForceMethod, GridCursor, Objective, PlanMemo,
    PointError, PointProblem, PointProgram, Scenario,
};

/// Evaluates grid points of one scenario, reusing its buffers.
pub struct PointEvaluator<'s> {
    scenario: &'s Scenario,
    program: PointProgram,
    cursor: GridCursor,
    scale: Vec3,
    /// Variable values of the last point.
    vars: Vec<f64>,
    /// The grasp of the last point.
    grasp: Grasp,
    /// The result of the last point.
    analysis: Analysis,
    /// The derived analyses of the last point (only with `[output] detail = true`).
    detail: GraspDetail,
    /// Whether `detail` holds values for the last point.
    has_detail: bool,
    /// The rule of the scenario that the last point breaks, where its status is
    /// `invalid_input` for that reason (see [`PointEvaluator::invalid_reason`]).
    input_error: Option<PointError>,
    /// The planning status that stopped or flagged the last point (`corner`, `unreachable`,
    /// `singular` of the inverse kinematics, `joint_limit`), with the field that names its
    /// finger (see [`PointEvaluator::planning`]).
    planning: Option<PointError>,
    /// The first collision of the last point, where it has one (see
    /// [`PointEvaluator::collision`]).
    collision: Option<collision::Collision>,
    assigner: ForceAssigner,
    most_stable: MostStable,
    contacts: Vec<ForceContact>,
    forces: Vec<Vec2>,
    /// The collision bodies of the fingers (reused buffers).
    bodies: Vec<FingerBody>,
    /// Per finger at the last point, where its own collision result is kept in `memo`
    /// (the entry) and that result where it was already known.
    touch: Vec<(Option<usize>, Option<Option<collision::Collision>>)>,
    known: Vec<FingerKnown>,
    memo: PlanMemo,
    /// Whether the modal outputs of the last point were left for [`PointEvaluator::complete_plan`]
    /// (see [`PointEvaluator::evaluate_unplanned`]).
    modal_deferred: bool,
    /// The mass matrix of the last point with its mass, centre of gravity and inertia: rebuilt
    /// only when they change.
    mass_cache: Option<((f64, Vec2, f64), crate::analysis::modal::MassMatrix)>,
    /// The evaluator of the perturbed points and its buffers (only with `[select] robust`).
    robust: Option<Box<RobustState<'s>>>,
    /// Asked between the perturbations of `[select] robust` ([`PointEvaluator::with_stop`]).
    stop: Option<&'s (dyn Fn() -> bool + Sync)>,
}

/// What [`PointEvaluator`] needs for `[select] robust` ([`crate::run::robust`]): a second evaluator
/// for the perturbed points, so that the nominal point's outputs stay where they are, and the
/// buffers of the values and the objective values (one per perturbation). The second
/// evaluator's tables have an entry per (grid value, perturbation) of each varied variable
/// ([`PointProgram::memo_perturbed`]): perturbation j of a variable is the same offset at every
/// grid point, so its perturbed values repeat as the grid values do and are looked up as they
/// are (`scenario/memo.rs`).
struct RobustState<'s> {
    inner: PointEvaluator<'s>,
    values: Vec<f64>,
    o: Vec<f64>,
    scratch: Vec<f64>,
}

impl<'s> PointEvaluator<'s> {
    /// An evaluator for `scenario`.
    pub fn new(scenario: &'s Scenario) -> Self {
        let mut ev = PointEvaluator::plain(scenario);
        if let Some(r) = scenario.robust() {
            let mut inner = PointEvaluator::plain(scenario);
            // δ_j of each varied variable, from the function `perturbed` adds.
            let mut offsets = vec![Vec::new(); scenario.grid.vars.len()];
            for v in &r.vary {
                if let Some(o) = offsets.get_mut(v.var) {
                    *o = (0..=r.samples)
                        .map(|j| crate::run::robust::offset(j, v.tolerance, v.prime))
                        .collect();
                }
            }
            inner.memo = inner.program.memo_perturbed(&offsets);
            ev.robust = Some(Box::new(RobustState {
                inner,
                values: vec![0.0; scenario.grid.vars.len()],
                o: vec![f64::NEG_INFINITY; r.samples + 1],
                scratch: vec![0.0; r.samples + 1],
            }));
        }
        ev
    }

    /// The evaluator, asking `stop` between the perturbations of `[select] robust` (thousands
    /// of evaluations per point, seconds with `max_stability`): once it says true, the point's
    /// remaining perturbations are skipped and its robust outputs are left out, so that an
    /// interrupted caller (Ctrl-C in Python) is answered within a perturbation, not a point.
    /// The caller, asking `stop` again after the point, then discards it.
    #[must_use]
    pub fn with_stop(mut self, stop: &'s (dyn Fn() -> bool + Sync)) -> Self {
        self.stop = Some(stop);
        self
    }

    /// An evaluator of single points, without the perturbations of `[select] robust`.
    fn plain(scenario: &'s Scenario) -> Self {
        let n = scenario.fingers.len();
        let program = scenario.compile();
        let grasp = program.grasp();
        PointEvaluator {
            scenario,
            scale: scenario.scale(),
            vars: vec![0.0; scenario.grid.vars.len()],
            most_stable: MostStable::new(&grasp),
            grasp,
            memo: program.memo(),
            program,
            cursor: GridCursor::default(),
            detail: GraspDetail::default(),
            has_detail: false,
            input_error: None,
            planning: None,
            collision: None,
            modal_deferred: false,
            mass_cache: None,
            robust: None,
            stop: None,
            analysis: Analysis::with_capacity(n),
            assigner: ForceAssigner::new(),
            contacts: Vec::with_capacity(n),
            forces: vec![Vec2::zeros(); n],
            bodies: Vec::new(),
            touch: vec![(None, None); n],
            known: vec![
                FingerKnown {
                    q: true,
                    normal: true,
                };
                n
            ],
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &'s Scenario {
        self.scenario
    }

    /// The variable values of the last point, in the sweep's variable order.
    pub fn vars(&self) -> &[f64] {
        &self.vars
    }

    /// The grasp of the last point (contacts placed, joints solved where it plans).
    pub fn grasp(&self) -> &Grasp {
        &self.grasp
    }

    /// The result of the last point.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// The derived analyses of the last point, where `[output] detail = true` computed them.
    pub fn detail(&self) -> Option<&GraspDetail> {
        self.has_detail.then_some(&self.detail)
    }

    /// Evaluates grid point `index`; the result is in [`PointEvaluator::analysis`].
    pub fn evaluate(&mut self, index: u64) -> &Analysis {
        self.cursor.seek(&self.scenario.grid, index, &mut self.vars);
        self.evaluate_current()
    }

    /// Evaluates the grasp at arbitrary variable values (one per sweep variable, in
    /// declaration order; a mode variable holds the index into its list), not only at grid
    /// points: the local refinement of the best list ([`crate::run::refine`]) goes through here.
    /// The values are copied into [`PointEvaluator::vars`]; the result is in
    /// [`PointEvaluator::analysis`].
    pub fn evaluate_values(&mut self, values: &[f64]) -> &Analysis {
        self.vars.copy_from_slice(values);
        // The cursor's digits no longer describe `vars`: the next grid point is sought afresh.
        self.cursor = GridCursor::default();
        self.evaluate_current()
    }

    /// Evaluates grid point `index` like [`PointEvaluator::evaluate`] but leaves
    /// [`Analysis::plan`] empty, and the modal outputs too unless the ranking needs them
    /// (`objective = "natural_freq"`): they are only output columns, and a sweep without CSV
    /// completes them ([`PointEvaluator::complete_plan`]) only for the points whose row it
    /// writes (the best list).
    pub(crate) fn evaluate_unplanned(&mut self, index: u64) -> &Analysis {
        self.cursor.seek(&self.scenario.grid, index, &mut self.vars);
        self.modal_deferred = self.scenario.objective() != Objective::NaturalFreq;
        self.evaluate_grasp();
        self.analysis.clear_plan();
        self.settle_deferred_modal();
        self.robust_outputs();
        &self.analysis
    }

    /// Evaluates the grasp at arbitrary variable values as [`PointEvaluator::evaluate_values`]
    /// does, but without the outputs that are only columns ([`Analysis::plan`], and the modal
    /// outputs unless the ranking needs them), as a sweep without CSV evaluates its grid
    /// points ([`PointEvaluator::evaluate_unplanned`]): what the perturbations of
    /// `[select] robust` need is the status, `stable` and the objective. The values are
    /// perturbation `sample` of a point ([`PlanMemo::set_sample`]).
    fn evaluate_perturbation_unplanned(&mut self, values: &[f64], sample: usize) -> &Analysis {
        self.memo.set_sample(sample);
        self.vars.copy_from_slice(values);
        self.cursor = GridCursor::default();
        self.modal_deferred = self.scenario.objective() != Objective::NaturalFreq;
        self.evaluate_grasp();
        self.analysis.clear_plan();
        self.settle_deferred_modal();
        &self.analysis
    }

    /// The deferred modal outputs of the last point computed now where they might not be
    /// finite, so that its status is the one a sweep with a table gives it (`invalid_input`
    /// where `modal_lambda_min` overflows) and the status counts do not depend on the output.
    /// Elsewhere they stay deferred: with `L⁻¹` the inverse Cholesky factor of M and r its
    /// largest absolute row sum, every entry of `C = L⁻¹ H L⁻ᵀ` is at most r²·max|H|
    /// ([`MassMatrix::reduction_gain`](crate::analysis::modal::MassMatrix::reduction_gain),
    /// computed with the cached matrix), and below 1e100 neither μ nor the cubic whose root
    /// it is can overflow.
    fn settle_deferred_modal(&mut self) {
        if !self.modal_deferred || !self.program.needs.modal {
            return;
        }
        let Some(h_max) = self.analysis.h.as_ref().map(|h| h.amax()) else {
            return;
        };
        let Some(mass) = self.mass_matrix() else {
            return;
        };
        if mass.reduction_gain() * h_max < 1e100 {
            return;
        }
        self.modal_deferred = false;
        self.modal_outputs();
        let found = first_non_finite_added(&self.analysis, true);
        self.settle_with(found);
    }

    /// Evaluates the grasp at the values in [`PointEvaluator::vars`], then its planning
    /// outputs ([`Analysis::plan`]).
    fn evaluate_current(&mut self) -> &Analysis {
        self.evaluate_grasp();
        self.complete_plan();
        self.robust_outputs();
        &self.analysis
    }

    /// [`Analysis::robust`] of the point just evaluated (with `[select] robust`): its
    /// perturbations 1..=samples evaluated as points of their own by the inner evaluator,
    /// perturbation 0 being the nominal point itself (see [`crate::run::robust`]).
    fn robust_outputs(&mut self) {
        let (Some(spec), Some(state)) = (self.scenario.robust(), self.robust.as_deref_mut()) else {
            return;
        };
        let objective = self.scenario.objective();
        let value = |a: &Analysis| {
            if a.status == Status::Ok {
                objective
                    .score(a)
                    .filter(|v| v.is_finite())
                    .unwrap_or(f64::NEG_INFINITY)
            } else {
                f64::NEG_INFINITY
            }
        };
        let nominal = &self.analysis;
        state.o[0] = value(nominal);
        let mut ok_stable = usize::from(nominal.status == Status::Ok && nominal.stable);
        let mut worst = (state.o[0], 0, nominal.status);
        let stop = self.stop;
        for j in 1..=spec.samples {
            if stop.is_some_and(|s| s()) {
                self.analysis.robust = None;
                return;
            }
            crate::run::robust::perturbed(spec, &self.vars, j, &mut state.values);
            let a = state
                .inner
                .evaluate_perturbation_unplanned(&state.values, j);
            let o = value(a);
            state.o[j] = o;
            ok_stable += usize::from(a.status == Status::Ok && a.stable);
            if o < worst.0 {
                worst = (o, j, a.status);
            }
        }
        let n = spec.samples + 1;
        self.analysis.robust = Some(crate::run::robust::RobustOutcome {
            objective: crate::run::robust::measure(spec.measure, &state.o, &mut state.scratch),
            ok_fraction: ok_stable as f64 / n as f64,
            ok_stable,
            worst: worst.1,
            worst_status: worst.2,
        });
    }

    /// The perturbation values and analysis of perturbation `j` of the last point (with
    /// `[select] robust`; `None` without it), evaluated again by the inner evaluator: for
    /// `analyze` and `draw --robust-worst`.
    pub fn perturbation(&mut self, j: usize) -> Option<(&[f64], &Analysis)> {
        let spec = self.scenario.robust()?;
        let state = self.robust.as_deref_mut()?;
        crate::run::robust::perturbed(spec, &self.vars, j, &mut state.values);
        state.inner.memo.set_sample(j);
        state.inner.evaluate_values(&state.values);
        Some((&state.values, &state.inner.analysis))
    }

    /// The evaluator of the perturbed points after evaluating perturbation `j` of the last
    /// point (with `[select] robust`; `None` without it): its grasp, analysis and planning
    /// checks, for `draw --robust-worst`.
    pub fn perturbed_evaluator(&mut self, j: usize) -> Option<&PointEvaluator<'s>> {
        let spec = self.scenario.robust()?;
        let state = self.robust.as_deref_mut()?;
        crate::run::robust::perturbed(spec, &self.vars, j, &mut state.values);
        state.inner.memo.set_sample(j);
        state.inner.evaluate_values(&state.values);
        Some(&state.inner)
    }

    /// `modal_lambda_min` and `natural_freq_min` of the last point, where the scenario has
    /// modal outputs and H exists.
    fn modal_outputs(&mut self) {
        if !self.program.needs.modal {
            return;
        }
        let Some(mass) = self.mass_matrix() else {
            return;
        };
        let Some(h) = &self.analysis.h else {
            return;
        };
        let (mu, freq) = crate::analysis::modal::modal_min(h, &mass);
        self.analysis.modal_lambda_min = Some(mu);
        self.analysis.natural_freq_min = freq;
    }

    /// The object's mass matrix at the last point (cached while mass, centre and inertia stay
    /// the same), where it has an inertia and a valid one.
    fn mass_matrix(&mut self) -> Option<crate::analysis::modal::MassMatrix> {
        let object = &self.grasp.object;
        let inertia =
            self.scenario
                .inertia(object, self.memo.outline(self.scenario), &self.vars)?;
        let key = (object.mass, object.com, inertia);
        match self.mass_cache {
            Some((k, mass)) if k == key => Some(mass),
            _ => {
                let mass = crate::analysis::modal::MassMatrix::new(key.0, key.1, key.2).ok()?;
                self.mass_cache = Some((key, mass));
                Some(mass)
            }
        }
    }

    /// The per-finger planning outputs of the last point into [`Analysis::plan`]: what
    /// exists is decided from the status ([`known_outputs`]), not from the values the grasp
    /// holds where nothing was built. Also the modal outputs where
    /// [`PointEvaluator::evaluate_unplanned`] left them.
    pub(crate) fn complete_plan(&mut self) {
        let modal = std::mem::take(&mut self.modal_deferred);
        if modal {
            self.modal_outputs();
        }
        self.plan_outputs();
        // The rest was found finite where the grasp was evaluated (`evaluate_grasp`).
        let found = first_non_finite_added(&self.analysis, modal);
        self.settle_with(found);
    }

    /// The outputs of the last point are complete: a non-finite value among them (an
    /// overflow that no rule of the format foresaw) makes the point `invalid_input`, with the
    /// value's name as the reason, so that no output says `ok` (or `stable`) next to a NaN
    /// or an infinity. The one check of every output, run where a point's outputs are
    /// complete: the end of [`PointEvaluator::evaluate_grasp`]; [`PointEvaluator::complete_plan`]
    /// then checks the planning and deferred modal outputs it adds ([`first_non_finite_added`]).
    /// Allocation-free.
    fn settle(&mut self) {
        let found = first_non_finite(&self.analysis);
        self.settle_with(found);
    }

    /// [`PointEvaluator::settle`] with the non-finite output already sought.
    fn settle_with(&mut self, found: Option<(&'static str, Option<usize>)>) {
        if let Some((what, finger)) = found {
            let robust = self.analysis.robust.take();
            self.analysis.reset(Status::InvalidInput);
            self.analysis.robust = robust;
            self.analysis.invalid = Some(Invalid::NonFinite { what, finger });
            self.analysis.clear_plan();
            self.has_detail = false;
        }
    }

    /// Why the last point has status `invalid_input` (`None` at any other status): the rule
    /// of the scenario a value breaks there (`finger[0].limits: …`), or what the analysis
    /// found (a fixed base that misses its contact, an output that is not finite).
    pub fn invalid_reason(&self) -> Option<String> {
        if self.analysis.status != Status::InvalidInput {
            return None;
        }
        Some(match (&self.input_error, &self.analysis.invalid) {
            (Some(e), _) => e.to_string(),
            (None, Some(i)) => i.to_string(),
            (None, None) => "a value of the scenario breaks a rule at this point".to_owned(),
        })
    }

    /// The planning check that stopped or flagged the last point (`corner`, `unreachable`,
    /// `singular` of a fixed hand's inverse kinematics, `joint_limit`): its status and the
    /// field of the finger it names (`finger[1].base`, the first such finger in precedence
    /// order). `None` where no planning check failed (a collision is
    /// [`PointEvaluator::collision`]).
    pub fn planning(&self) -> Option<&PointError> {
        self.planning.as_ref()
    }

    /// The first collision the last point found ([`collision::check`]), where its status
    /// comes from one (`collision`, unless a check earlier in the order failed too).
    pub fn collision(&self) -> Option<collision::Collision> {
        self.collision
    }

    /// The per-finger planning outputs of the last point into [`Analysis::plan`] (see
    /// [`PointEvaluator::complete_plan`]).
    fn plan_outputs(&mut self) {
        self.analysis.clear_plan();
        if self.analysis.status == Status::InvalidInput {
            // A broken rule: the grasp is not a point of the scenario; nothing is reported.
            return;
        }
        if self.program.needs.planning() {
            known_outputs(
                self.scenario,
                &self.vars,
                &self.grasp,
                self.memo.current_outline(),
                self.analysis.status,
                &mut self.known,
            );
        }
        // Without planning every output is known at every point: `known` keeps the
        // all-true value it was created with.
        let pose = self.grasp.object.pose;
        for (i, (finger, k)) in self.grasp.fingers.iter().zip(&self.known).enumerate() {
            let c = finger.contact_frame(&pose);
            // A locator has no joint values and no base (`q`, `base` null).
            let base = match finger.base() {
                Some(BasePlacement::Fixed(b)) => Some(b),
                Some(BasePlacement::Derived { .. }) if k.q && k.normal => {
                    self.analysis.placed_base(i, finger, &c)
                }
                Some(BasePlacement::Derived { .. }) | None => None,
            };
            let plan = self.analysis.push_plan();
            plan.set_q(finger.chain().filter(|_| k.q).map(|chain| chain.q()));
            plan.base = base.map(|b| [b.p.x, b.p.y, b.theta()]);
            plan.point = c.p;
            plan.normal = k.normal.then(|| wrap_angle(c.theta));
            plan.kappa_o = k.normal.then_some(finger.contact.kappa_o);
        }
    }

    /// Evaluates the grasp at the values in [`PointEvaluator::vars`] into
    /// [`PointEvaluator::analysis`].
    fn evaluate_grasp(&mut self) {
        self.analysis.reset(Status::Ok);
        self.has_detail = false;
        self.input_error = None;
        self.planning = None;
        self.collision = None;
        // `invalid_input`, or a planning status: `corner`, `unreachable` and a continuum of
        // inverse-kinematics solutions (`singular`) stop here; at `joint_limit` and
        // `collision` the grasp exists and is analysed, and that status is reported.
        let mut flag = None;
        if let Err(e) = self.program.instantiate_memo(
            self.scenario,
            &self.vars,
            &mut self.grasp,
            &mut self.memo,
        ) {
            match e.status() {
                s @ (Status::JointLimit | Status::Collision) => {
                    flag = Some(s);
                    self.planning = Some(e);
                }
                s => {
                    self.analysis.reset(s);
                    if s == Status::InvalidInput {
                        self.input_error = Some(e);
                    } else {
                        self.planning = Some(e);
                    }
                    return;
                }
            }
        }
        if flag.is_none() && self.collides() {
            flag = Some(Status::Collision);
        }
        self.evaluate_built();
        if let Some(s) = flag {
            // Both precede every status of the analysis and of force assignment; only an
            // `invalid_input` of the force bounds comes first.
            if self.analysis.status > s {
                self.analysis.status = s;
                self.analysis.stable = false;
            }
        }
        self.settle();
    }

    /// Status `invalid_input` because a value breaks a rule at this point (`field`, `rule`).
    fn invalid(&mut self, field: FieldPath, rule: &'static str) -> Status {
        self.input_error = Some(PointError {
            field,
            problem: PointProblem::Rule(rule),
        });
        Status::InvalidInput
    }

    /// Whether the instantiated grasp collides with the object's outline (only with
    /// `[object.shape]`): [`collision::check`] on every finger's chain and tip circle, placed
    /// at its base (fixed, or derived from the contact). A fixed base that misses its
    /// contact is left to the analysis (`invalid_input`). A finger's own part of the test
    /// ([`collision::finger_collision`]) is looked up in the plan tables where its inputs
    /// repeat (`scenario/memo.rs`): the same result, bit for bit, as computing it. The pairs
    /// of tip circles are tested at every point. Allocation-free once the bodies have their
    /// size.
    fn collides(&mut self) -> bool {
        if self.scenario.object.shape.is_none() {
            return false;
        }
        let pose = self.grasp.object.pose;
        let n = self.grasp.fingers.len();
        if self.bodies.len() != n {
            self.bodies.resize_with(n, FingerBody::default);
        }
        self.touch.resize(n, (None, None));
        let fingers = self.grasp.fingers.iter().zip(&mut self.bodies);
        for (i, ((f, body), touch)) in fingers.zip(&mut self.touch).enumerate() {
            let c = f.contact_frame(&pose);
            // The analysis' placement cache: the analysis that follows reuses this placement.
            let Ok(kin) = self.analysis.placed(i, f, &c) else {
                return false;
            };
            let entry = self.program.collision_entry(i, &self.memo);
            let known = entry.and_then(|d| self.memo.collision(i, d));
            *touch = (entry, known);
            if known.is_some() {
                // Only the tip circle is read (by the pair test).
                body.tip = kin.p_kf;
                body.tip_radius = f.tip_radius;
            } else if f.is_locator() {
                // A locator's only body is its tip circle.
                body.set_tip(kin.p_kf, f.tip_radius, Some((c.p, c.n)));
            } else {
                body.set(kin, f.tip_radius, Some((c.p, c.n)));
            }
        }
        // The order of `collision::check`: each finger's own test, then the tip pairs.
        let to_o = pose.inverse();
        for i in 0..n {
            let own = match self.touch[i] {
                (_, Some(known)) => known,
                (entry, None) => {
                    // The point's outline (with a swept shape value) or the scenario's.
                    let Some(outline) = self.memo.outline(self.scenario) else {
                        self.collision = None;
                        return false;
                    };
                    let own = collision::finger_collision(outline, &to_o, i, &self.bodies[i]);
                    if let Some(d) = entry {
                        self.memo.keep_collision(i, d, own);
                    }
                    own
                }
            };
            if own.is_some() {
                self.collision = own;
                return true;
            }
        }
        let bodies = &self.bodies;
        self.collision =
            collision::tip_pair_collision(n, |i| (bodies[i].tip, bodies[i].tip_radius));
        self.collision.is_some()
    }

    /// The object's outline at the last point: its own where a shape value is swept, else
    /// the scenario's (`None` without `[object.shape]`).
    pub fn outline(&self) -> Option<&crate::mechanics::shape::Outline> {
        self.memo.outline(self.scenario)
    }

    /// Forces (given or assigned) and the analysis of the instantiated grasp.
    fn evaluate_built(&mut self) {
        let mut most_stable = None;
        // A swept `inertia` ≤ 0 (or without a value) at this point.
        if let Some(Err(e)) = self.scenario.swept_inertia(&self.vars) {
            self.analysis.reset(Status::InvalidInput);
            self.input_error = Some(e);
            return;
        }
        match self.program.force_bounds(self.scenario, &self.vars) {
            Err(e) => {
                self.analysis.reset(Status::InvalidInput);
                self.input_error = Some(e);
                return;
            }
            Ok(None) => {}
            Ok(Some((ForceMethod::Program(method), grip, limit))) => {
                if let Err(status) = self.assign(method, grip, limit) {
                    self.analysis.reset(status);
                    return;
                }
            }
            Ok(Some((ForceMethod::MaxStability, grip, limit))) => {
                match self.assign_most_stable(grip, limit) {
                    Ok(found) => most_stable = Some(found),
                    Err(status) => {
                        self.analysis.reset(status);
                        return;
                    }
                }
            }
        }
        analyze_into(&self.grasp, &self.scale, &mut self.analysis);
        if !self.modal_deferred {
            self.modal_outputs();
        }
        if let Some(Found::Optimum { kind, bound }) = most_stable {
            // The value at the written forces, from the analysis just made: the reported H is
            // the H of the reported forces.
            let value = self.scenario.objective().score(&self.analysis);
            self.analysis.force_objective = value;
            // The bound is certified on the affine model of H, the value comes from the H of
            // the reported forces: they may differ by rounding, and a gap is never negative.
            self.analysis.force_gap = bound.zip(value).map(|(b, v)| (b - v).max(0.0));
            self.analysis.force_optimum = value.map(|_| kind);
        }
        if self.scenario.detail {
            self.has_detail = grasp_detail_into(&self.grasp, &self.analysis, &mut self.detail);
        }
    }

    /// The contacts of the instantiated grasp, for force assignment, into `self.contacts`
    /// (`invalid_input` for a rolling contact without friction, and for a contact's own bound on
    /// the wrong side of the shared one, `grip` and `limit` of `[forces]` at this point: the
    /// rule `Rule::ContactBounds`, checked here where its inputs are swept).
    fn load_contacts(&mut self, grip: f64, limit: Option<f64>) -> Result<(), Status> {
        let object = self.grasp.object;
        self.contacts.clear();
        for (i, finger) in self.grasp.fingers.iter().enumerate() {
            let c = finger.contact_frame(&object.pose);
            let friction = match (finger.contact.mode, finger.contact.friction) {
                (ContactMode::Sliding, _) => None,
                (ContactMode::Rolling, Some(mu)) => Some(mu),
                (ContactMode::Rolling, None) => {
                    return Err(self.invalid(
                        FieldPath::finger(i, "contact.friction"),
                        "a rolling contact needs `friction` when [forces] assigns forces",
                    ))
                }
            };
            // A set push (a clamp) is its grip and its limit.
            let own = finger.contact.bounds;
            if let Some(rule) = own.against_shared(grip, limit) {
                let key = if own.limit.is_some() {
                    "contact.limit"
                } else {
                    "contact.grip"
                };
                return Err(self.invalid(FieldPath::finger(i, key), rule));
            }
            self.contacts.push(ForceContact {
                point: c.p,
                normal: c.n,
                friction,
                grip: own.push.or(own.grip),
                limit: own.push.or(own.limit),
            });
        }
        Ok(())
    }

    /// `assign = "max_stability"` ([`crate::forces::stability_forces`]) into the grasp's finger
    /// forces, maximising the `[select]` objective.
    fn assign_most_stable(&mut self, grip: f64, limit: Option<f64>) -> Result<Found, Status> {
        self.load_contacts(grip, limit)?;
        // The shared limit, or where every contact has its own, the largest of them (then it
        // only sets the size of the unit forces H is sampled at).
        let limit = limit.or_else(|| {
            self.contacts
                .iter()
                .try_fold(f64::NEG_INFINITY, |m, c| c.limit.map(|l| m.max(l)))
        });
        let Some(limit) = limit.filter(|l| l.is_finite()) else {
            return Err(self.invalid(
                FieldPath::top("forces.limit"),
                "`max_stability` needs a `limit` (here, or at every contact)",
            ));
        };
        let weighting = match self.scenario.objective() {
            Objective::LambdaMin => Weighting::Scale(self.scale),
            Objective::NaturalFreq => match self.scenario.mass_matrix(
                &self.grasp.object,
                self.memo.outline(self.scenario),
                &self.vars,
            ) {
                Some(mass) => Weighting::Modal(mass),
                None => {
                    return Err(self.invalid(
                        FieldPath::top("object.mass"),
                        "must be > 0 for `natural_freq` (the mass matrix needs it)",
                    ))
                }
            },
        };
        let request = Request {
            contacts: &self.contacts,
            grip,
            limit,
            weighting,
            scale: self.scale,
        };
        self.most_stable
            .assign(&mut self.grasp, &request, &mut self.assigner)
    }

    /// Equilibrium force assignment into the grasp's finger forces.
    fn assign(
        &mut self,
        method: AssignMethod,
        grip: f64,
        limit: Option<f64>,
    ) -> Result<(), Status> {
        let object = self.grasp.object;
        self.load_contacts(grip, limit)?;
        if method == AssignMethod::MaxMargin && self.contacts.iter().all(|c| c.friction.is_none()) {
            return Err(self.invalid(
                FieldPath::top("forces.assign"),
                "`max_margin` needs a rolling contact, and every contact slides at this point",
            ));
        }
        let problem = ForceProblem {
            contacts: &self.contacts,
            origin: object.pose.p,
            com: object.com_b(),
            weight: object.weight(),
            grip,
            limit,
            method,
        };
        let outcome = self.assigner.assign(&problem, &mut self.forces);
        match outcome.status {
            ForceStatus::Ok => {
                for (finger, f) in self.grasp.fingers.iter_mut().zip(&self.forces) {
                    finger.force = *f;
                }
                self.analysis.force_objective = Some(outcome.objective);
                Ok(())
            }
            ForceStatus::Infeasible => Err(Status::Infeasible),
            ForceStatus::NumericalFailure => Err(Status::SolverFailed),
        }
    }
}
