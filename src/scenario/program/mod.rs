//! From a validated scenario to the concrete grasp of a grid point.
//!
//! Two paths, both derived from the one field walk of `slots.rs` and the rules of
//! `rules.rs`, so they cannot drift apart:
//!
//! * [`Scenario::instantiate`], the general path: shape the grasp, write every field,
//!   check every per-point rule.
//! * [`PointProgram`], the fast path used by sweeps: [`Scenario::compile`] fills a template
//!   grasp with the constants once, and keeps one compiled binding per swept slot plus the
//!   rules that read a swept slot. Instantiating a point evaluates those bindings into a copy
//!   of the template and runs those rules; it allocates nothing and walks no tree.
//!
//! Force bounds of `[forces]` (N) are handled the same way ([`PointProgram::force_bounds`]).
//! Forces that are assigned are left at zero in the grasp. Planning (inverse kinematics, joint
//! limits, contacts `at` the outline) is `plan.rs`; both paths call it.

use super::errors::{PointError, PointProblem};
use super::memo::{CollisionTable, FingerTable, PlanMemo, Solved, MAX_PERTURBED, MAX_VALUES};
use super::plan::{
    at_s, is_status, locate, mode_of, place_at, solve_finger, solve_hands, store, worse,
    write_placed, Ranges,
};
use super::rules::{AtPoint, Rule, Violation};
use super::slots::{Field, ForceBounds, Slot};
use super::spec::{ForceMethod, ModeSpec, Param, Scenario};
use crate::math::geometry::Pose;
use crate::mechanics::ik::Ik;
use crate::model::Grasp;
use crate::scenario::expr::Expr;

/// One swept value and where it goes.
#[derive(Clone, Debug)]
struct Binding {
    slot: Slot,
    expr: Expr,
}

impl Binding {
    #[inline]
    fn apply(
        &self,
        vars: &[f64],
        grasp: &mut Grasp,
        bounds: &mut ForceBounds,
    ) -> Result<(), PointError> {
        let v = self.expr.eval(vars).map_err(|e| PointError {
            field: self.slot.field(),
            problem: PointProblem::Eval(e),
        })?;
        self.slot.write(grasp, bounds, v).map_err(|r| PointError {
            field: self.slot.field(),
            problem: PointProblem::Rule(r),
        })
    }
}

/// A contact placed `at` a swept location: finger `finger`, the fraction `expr`.
#[derive(Clone, Debug)]
struct AtBinding {
    finger: usize,
    /// An expression, or (with a swept shape, where every contact is placed per point) a
    /// constant.
    at: Param,
}

/// A swept contact mode: finger `finger` takes the mode of variable `var`.
#[derive(Clone, Copy, Debug)]
struct ModeBinding {
    finger: usize,
    var: usize,
}

/// A rule's failure at a point, as a [`PointError`] naming the rule's field.
fn rule_error(rule: Rule, scenario: &Scenario, v: Violation) -> PointError {
    PointError {
        field: rule.field_slot(scenario).field(),
        problem: PointProblem::Rule(match v {
            Violation::Rule(msg) => msg,
            Violation::Curvature { .. } => "κo + κf must be > 0",
            Violation::BaseMiss(_) => "the fingertip misses its contact",
        }),
    }
}

/// Writes the constant fields of `scenario` into `grasp` and `bounds` (shaped first), and
/// with `vars` the swept ones too. Stops at the first value that cannot be stored.
pub(crate) fn fill(
    scenario: &Scenario,
    vars: Option<&[f64]>,
    grasp: &mut Grasp,
    bounds: &mut ForceBounds,
) -> Result<(), PointError> {
    scenario.shape_into(grasp);
    *bounds = ForceBounds::default();
    // The outline: the scenario's, or with a swept shape value the point's (built here; the
    // compiled program keeps the outlines it built). Without values a swept shape places no
    // contact.
    let shape = scenario.object.shape.as_ref();
    let swept = shape.is_some_and(|s| s.swept.is_some());
    let outline = match (shape, vars) {
        (Some(s), Some(vars)) if swept => Some(s.outline_at(vars)?),
        (Some(s), _) => Some(s.outline.clone()),
        (None, _) => None,
    };
    let mut result = Ok(());
    // The first planning status (a contact at a corner); the walk goes on so that every
    // other field, and every other contact, is still filled in.
    let mut status = None;
    scenario.fields(|field| {
        if result.is_err() {
            return;
        }
        match field {
            Field::Num(Slot::At(i), p) => {
                let s = match (p, vars) {
                    (Param::Const(v), _) => *v,
                    (Param::Expr(e), Some(vars)) => match e.eval(vars) {
                        Ok(v) => v,
                        Err(e) => {
                            result = Err(PointError {
                                field: Slot::At(i).field(),
                                problem: PointProblem::Eval(e),
                            });
                            return;
                        }
                    },
                    (Param::Expr(_), None) => return,
                };
                if swept && vars.is_none() {
                    return;
                }
                let s = match at_s(scenario, i, s, outline.as_deref()) {
                    Ok(s) => s,
                    Err(e) => {
                        result = Err(e);
                        return;
                    }
                };
                match place_at(outline.as_deref(), i, s, grasp) {
                    Err(e) if matches!(e.problem, PointProblem::Status(_)) => {
                        status = status.or(Some(e));
                    }
                    other => result = other,
                }
            }
            Field::Num(slot, p) => result = store(slot, p, vars, grasp, bounds),
            Field::Mode {
                finger,
                mode: ModeSpec::Var(k),
            } => {
                if let (Some(vars), Some(f)) = (vars, grasp.fingers.get_mut(finger)) {
                    f.contact.mode = mode_of(scenario, k, vars);
                }
            }
            Field::Mode { .. } => {}
        }
    });
    result?;
    if let (Some(o), Some(vars), true) = (&outline, vars, swept) {
        scenario.object_from_outline(vars, o, &mut grasp.object)?;
    }
    if let (None, Some(vars)) = (status, vars) {
        status = solve_hands(scenario, vars, grasp);
    }
    status.map_or(Ok(()), Err)
}

/// A grasp without fingers, for the force slots (which never touch it).
fn scratch_grasp() -> Grasp {
    Grasp {
        object: crate::model::Object {
            pose: Pose::IDENTITY,
            mass: 0.0,
            com: crate::math::geometry::Vec2::zeros(),
            gravity: crate::math::geometry::Vec2::zeros(),
        },
        fingers: Vec::new(),
    }
}

/// Whether some input of `rule` is swept in `scenario` (the mass is where a swept shape's
/// area gives it).
pub(crate) fn is_swept(scenario: &Scenario, rule: Rule) -> bool {
    let mut swept = scenario.object.from_outline.mass && rule.reads(Slot::Mass);
    scenario.fields(|field| {
        if let Field::Num(slot, p) = field {
            swept |= !p.is_constant() && rule.reads(slot);
        }
    });
    swept
}

impl Scenario {
    /// Fills `out` (from [`Scenario::empty_grasp`]) with the grasp at the grid point whose
    /// variable values are `vars` (see [`Grid::point`](super::Grid::point)), and checks the
    /// rules a point can break. With `vars = None` only the constants are written and only
    /// the rules that read no swept value are checked. Allocation-free when `out` has the
    /// right number of fingers.
    pub fn instantiate(&self, vars: Option<&[f64]>, out: &mut Grasp) -> Result<(), PointError> {
        let mut bounds = ForceBounds::default();
        let status = match fill(self, vars, out, &mut bounds) {
            Err(e) if is_status(&e) => Some(e),
            other => {
                other?;
                None
            }
        };
        // A broken rule (`invalid_input`) comes before a planning status.
        self.check_point_rules(vars.is_some(), |r| !r.on_forces(), out, &bounds)?;
        status.map_or(Ok(()), Err)
    }

    /// The force-assignment method and bounds `(method, grip, limit)` at a grid point, or
    /// `None` when forces are given. `vars = None` as in [`Scenario::instantiate`].
    pub fn force_bounds(
        &self,
        vars: Option<&[f64]>,
    ) -> Result<Option<(ForceMethod, f64, Option<f64>)>, PointError> {
        let Some(method) = self.assign_method() else {
            return Ok(None);
        };
        // Force slots never touch the grasp: an empty one is enough (and allocates nothing).
        let mut grasp = scratch_grasp();
        let mut bounds = ForceBounds::default();
        let mut result = Ok(());
        self.fields(|field| {
            if let (Field::Num(slot, p), Ok(())) = (field, &result) {
                if slot.is_force_bound() {
                    result = store(slot, p, vars, &mut grasp, &mut bounds);
                }
            }
        });
        result?;
        self.check_point_rules(vars.is_some(), Rule::on_forces, &grasp, &bounds)?;
        Ok(Some((method, bounds.grip, bounds.limit)))
    }

    /// Runs the program-checked rules selected by `which` (all, or with `all = false` only
    /// those that read no swept value).
    fn check_point_rules(
        &self,
        all: bool,
        which: impl Fn(Rule) -> bool,
        grasp: &Grasp,
        bounds: &ForceBounds,
    ) -> Result<(), PointError> {
        for rule in Rule::all(self) {
            if rule.at_point() == AtPoint::Program && which(rule) && (all || !is_swept(self, rule))
            {
                rule.check(grasp, bounds)
                    .map_err(|v| rule_error(rule, self, v))?;
            }
        }
        Ok(())
    }

    /// Per finger, its [`Ik`] built from the template's chain when no offset or tip of that
    /// chain is swept.
    fn constant_iks(&self, template: &Grasp) -> Vec<Option<Ik>> {
        let mut swept = vec![false; self.fingers.len()];
        self.fields(|field| {
            if let Field::Num(slot @ (Slot::Offset(..) | Slot::Tip(..)), p) = field {
                if let (false, Some(i)) = (p.is_constant(), slot.finger()) {
                    swept[i] = true;
                }
            }
        });
        template
            .fingers
            .iter()
            .zip(&swept)
            .map(|(f, &s)| if s { None } else { f.chain().and_then(Ik::new) })
            .collect()
    }

    /// Per finger, how it is tabled (see [`Table`] and `memo.rs`): an `at` reading exactly
    /// one numeric variable of at most [`MAX_VALUES`] values; its solve step too when no
    /// other input of it is swept (the object pose, the finger's chain, joint values, tip,
    /// tip radius and base, a branch variable).
    fn tables(&self, at_bindings: &[AtBinding]) -> Vec<Option<Table>> {
        let swept = self.hand_inputs_swept();
        let (pose_swept, other_swept) = (swept.pose, &swept.hand);
        let mut tables = vec![None; self.fingers.len()];
        for b in at_bindings {
            if self
                .object
                .shape
                .as_ref()
                .is_some_and(|s| s.swept.is_some())
            {
                break; // the outline changes per point: nothing is tabled
            }
            let vars: Vec<usize> = (0..self.grid.vars.len())
                .filter(|&k| b.at.uses(k))
                .collect();
            let [var] = vars[..] else { continue };
            let values = &self.grid.vars[var].values;
            if values.is_strings() || values.len() > MAX_VALUES {
                continue;
            }
            if let Some(t) = tables.get_mut(b.finger) {
                *t = Some(Table {
                    var,
                    len: values.len(),
                    solve: !pose_swept && !other_swept[b.finger],
                });
            }
        }
        tables
    }

    /// Which inputs of the fingers' placement and hand solve are swept (see
    /// [`Scenario::tables`]).
    fn hand_inputs_swept(&self) -> HandInputs {
        let n = self.fingers.len();
        let mut swept = HandInputs {
            pose: false,
            hand: vec![false; n],
            contact: vec![false; n],
        };
        self.fields(|field| {
            if let Field::Num(slot, p) = field {
                if p.is_constant() {
                    return;
                }
                match slot {
                    Slot::ObjectPose(_) => swept.pose = true,
                    Slot::Offset(i, ..)
                    | Slot::Q(i, _)
                    | Slot::Tip(i, _)
                    | Slot::TipRadius(i)
                    | Slot::BaseAngle(i)
                    | Slot::Base(i, _)
                    | Slot::JointLimit(i, ..) => swept.hand[i] = true,
                    Slot::Point(i, _)
                    | Slot::Normal(i)
                    | Slot::Curvature(i)
                    | Slot::Radius(i)
                    | Slot::At(i) => swept.contact[i] = true,
                    _ => {}
                }
            }
        });
        for (swept, spec) in swept.hand.iter_mut().zip(&self.fingers) {
            *swept |= spec.branch_var.is_some();
        }
        swept
    }

    /// Per finger, how its own collision result is tabled (see [`Touch`]): by the value of
    /// its location variable where its placement and hand solve are (`tables[i]` with
    /// `solve`), once where every input of it is constant; never with a swept shape value
    /// or without a shape.
    fn touches(&self, tables: &[Option<Table>]) -> Vec<Option<Touch>> {
        let constant_outline = self
            .object
            .shape
            .as_ref()
            .is_some_and(|s| s.swept.is_none());
        if !constant_outline {
            return vec![None; self.fingers.len()];
        }
        let swept = self.hand_inputs_swept();
        (0..self.fingers.len())
            .map(|i| match tables.get(i).copied().flatten() {
                Some(t) if t.solve => Some(Touch::ByValue),
                Some(_) => None,
                None if !swept.pose && !swept.hand[i] && !swept.contact[i] => Some(Touch::Constant),
                None => None,
            })
            .collect()
    }

    /// Compiles the scenario for fast per-point instantiation: constants are resolved once
    /// into a template grasp, each swept value becomes a binding, and the rules that read a
    /// swept value are kept to be checked per point.
    pub fn compile(&self) -> PointProgram {
        let mut template = self.empty_grasp();
        let mut bounds = ForceBounds::default();
        // Constants were checked at validation; a scenario built by hand may still hold a
        // value that cannot be stored, and then every point reports it.
        let template_error = fill(self, None, &mut template, &mut bounds).err();
        let mut bindings = Vec::new();
        let mut force_bindings = Vec::new();
        let mut at_bindings = Vec::new();
        let swept_shape = self
            .object
            .shape
            .as_ref()
            .is_some_and(|s| s.swept.is_some());
        let mut modes = Vec::new();
        self.fields(|field| match field {
            Field::Num(Slot::At(finger), p) if !p.is_constant() || swept_shape => {
                at_bindings.push(AtBinding {
                    finger,
                    at: p.clone(),
                })
            }
            // Read by the hand solve at each point (`Ranges::at`).
            Field::Num(Slot::JointLimit(..), _) => {}
            Field::Num(slot, Param::Expr(e)) => {
                let b = Binding {
                    slot,
                    expr: (**e).clone(),
                };
                if slot.is_force_bound() {
                    force_bindings.push(b);
                } else {
                    bindings.push(b);
                }
            }
            Field::Mode {
                finger,
                mode: ModeSpec::Var(var),
            } => modes.push(ModeBinding { finger, var }),
            _ => {}
        });
        let (mut rules, mut force_rules) = (Vec::new(), Vec::new());
        for rule in Rule::all(self) {
            if rule.at_point() == AtPoint::Program && is_swept(self, rule) {
                if rule.on_forces() {
                    force_rules.push(rule);
                } else {
                    rules.push(rule);
                }
            }
        }
        let (template_error, template_status) = match template_error {
            Some(e) if is_status(&e) => (None, Some(e)),
            other => (other, None),
        };
        let iks = self.constant_iks(&template);
        let tables = self.tables(&at_bindings);
        let touches = self.touches(&tables);
        PointProgram {
            needs: PlanNeeds::of(self),
            iks,
            tables,
            touches,
            template,
            bounds,
            method: self.assign_method(),
            template_error,
            template_status,
            bindings,
            force_bindings,
            at_bindings,
            modes,
            rules,
            force_rules,
        }
    }
}

/// How a finger is tabled in a [`PlanMemo`]: its `at` reads only variable `var` (a numeric
/// variable of `len` ≤ [`MAX_VALUES`] values), and with `solve` its fixed-hand step depends
/// on nothing else that is swept.
#[derive(Clone, Copy, Debug)]
struct Table {
    var: usize,
    len: u64,
    solve: bool,
}

/// Which inputs of the fingers' geometry a scenario sweeps ([`Scenario::tables`],
/// [`Scenario::touches`]).
struct HandInputs {
    /// The object pose.
    pose: bool,
    /// Per finger, an input of its placement or hand solve other than its contact: chain
    /// offsets, joint values, tip, tip radius, base, base angle, joint limits, a branch
    /// variable.
    hand: Vec<bool>,
    /// Per finger, its contact: `at`, point, normal, curvature.
    contact: Vec<bool>,
}

/// How a finger's own collision result ([`finger_collision`](crate::mechanics::collision::finger_collision):
/// its chain and tip circle against the object) is tabled in a [`PlanMemo`]. That result reads
/// the outline, the object pose, the finger's placed contact (point and normal), its chain with
/// its joint values, its base and its tip radius, nothing else. Where the outline is constant
/// these are either all constant, or (a finger tabled with `solve`, see [`Table`]) functions
/// of the value of the finger's location variable: its contact is tabled per value, and so
/// is (or is constant) its hand solve, which sets the joint values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Touch {
    /// Every input is constant: one entry.
    Constant,
    /// One entry per value of the finger's tabled variable.
    ByValue,
}

/// Which per-point planning and modal work a scenario can need, decided once at compile
/// time: a scenario with none of it (no `[object.shape]`, no fixed hand to solve or limit,
/// no `inertia`) takes the plain path of graspopt 0.1 plus the planning outputs, which are
/// then known at every point ([`known_outputs`](super::known_outputs) is all true).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanNeeds {
    /// `[object.shape]` is given: contacts `at` a location (status `corner`) and collision.
    pub shape: bool,
    /// Some finger's joint values are solved by inverse kinematics or checked against
    /// `limits` (the hand solve; statuses `unreachable`, `joint_limit`, `singular`).
    pub hands: bool,
    /// The object has an `inertia` (given or the shape's): the modal outputs may exist.
    pub modal: bool,
}

impl PlanNeeds {
    /// What `scenario` needs.
    pub fn of(scenario: &Scenario) -> Self {
        PlanNeeds {
            shape: scenario.object.shape.is_some(),
            hands: scenario
                .fingers
                .iter()
                .any(|f| f.solve.is_some() || f.limits.is_some()),
            modal: scenario.object.inertia.is_some(),
        }
    }

    /// Whether a planning status (`corner`, `unreachable`, `joint_limit`, `collision`, an
    /// inverse-kinematics `singular`) can occur at some point.
    pub fn planning(&self) -> bool {
        self.shape || self.hands
    }
}

/// A scenario compiled for fast per-point instantiation (see [`Scenario::compile`]).
#[derive(Clone, Debug)]
pub struct PointProgram {
    /// The planning and modal work the points need.
    pub needs: PlanNeeds,
    /// Per finger, its [`Ik`] when its chain is constant (built once, not per point).
    iks: Vec<Option<Ik>>,
    /// Per finger, how it is tabled in a [`PlanMemo`] (see [`Table`]).
    tables: Vec<Option<Table>>,
    /// Per finger, how its own collision result is tabled (see [`Touch`]).
    touches: Vec<Option<Touch>>,
    template: Grasp,
    bounds: ForceBounds,
    method: Option<ForceMethod>,
    template_error: Option<PointError>,
    /// A planning status of the constants (a constant `at` on a corner): every point's.
    template_status: Option<PointError>,
    bindings: Vec<Binding>,
    force_bindings: Vec<Binding>,
    at_bindings: Vec<AtBinding>,
    modes: Vec<ModeBinding>,
    rules: Vec<Rule>,
    force_rules: Vec<Rule>,
}

impl PointProgram {
    /// A grasp to instantiate into (a copy of the template).
    pub fn grasp(&self) -> Grasp {
        self.template.clone()
    }

    /// Writes the swept values of a point into `out`, which must come from
    /// [`PointProgram::grasp`] (constants are not rewritten), and checks the rules they
    /// feed. Same result as [`Scenario::instantiate`], without allocating.
    pub fn instantiate(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        out: &mut Grasp,
    ) -> Result<(), PointError> {
        self.instantiate_memo(scenario, vars, out, &mut PlanMemo::default())
    }

    /// Empty per-value tables for [`PointProgram::instantiate_memo`] (one per evaluator:
    /// this allocates, the points do not).
    pub fn memo(&self) -> PlanMemo {
        self.memo_perturbed(&[])
    }

    /// Empty tables as [`PointProgram::memo`], for an evaluator of perturbed points
    /// (`[select] robust`): `offsets[v]` holds δ_j, the offset of perturbation j = 0, 1, …
    /// of variable v (empty, or past the end of `offsets`, where v is not perturbed). A
    /// finger whose tabled variable is perturbed gets an entry per (value, perturbation),
    /// as many perturbations as fit in `MAX_PERTURBED` entries (at least perturbation 0);
    /// the point's perturbation is set with [`PlanMemo::set_sample`] (see `memo.rs`).
    pub fn memo_perturbed(&self, offsets: &[Vec<f64>]) -> PlanMemo {
        let fingers: Vec<Option<FingerTable>> = self
            .tables
            .iter()
            .map(|t| {
                t.map(|t| {
                    let kept = (MAX_PERTURBED / t.len.max(1)).max(1) as usize;
                    let offsets = offsets
                        .get(t.var)
                        .filter(|o| !o.is_empty())
                        .map(|o| o[..o.len().min(kept)].into());
                    FingerTable::new(t.len, t.solve, offsets)
                })
            })
            .collect();
        let collisions = self
            .touches
            .iter()
            .zip(&fingers)
            .map(|(touch, table)| {
                let len = match (touch, table) {
                    (Some(Touch::Constant), _) => 1,
                    (Some(Touch::ByValue), Some(t)) => t.len() as u64,
                    _ => return None,
                };
                Some(CollisionTable::new(len))
            })
            .collect();
        PlanMemo {
            entries: vec![None; fingers.len()],
            fingers,
            collisions,
            ..PlanMemo::default()
        }
    }

    /// Where finger `i`'s own collision result at the point last instantiated into `memo`
    /// ([`PointProgram::instantiate_memo`]) is kept in it ([`PlanMemo::collision`]): its
    /// entry, `None` where it is not tabled (and between grid values). Allocation-free.
    #[inline]
    pub(crate) fn collision_entry(&self, i: usize, memo: &PlanMemo) -> Option<usize> {
        match self.touches.get(i).copied().flatten()? {
            Touch::Constant => Some(0),
            Touch::ByValue => memo.entries.get(i).copied().flatten(),
        }
    }

    /// [`PointProgram::instantiate`] with the contacts `at` a location and their fixed
    /// hands looked up in (and filled into) `memo` from [`PointProgram::memo`]; the same
    /// result bit for bit (see `memo.rs`).
    pub fn instantiate_memo(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        out: &mut Grasp,
        memo: &mut PlanMemo,
    ) -> Result<(), PointError> {
        // Each tabled finger's entry at this point, looked up once (placement, hand solve and
        // collision test read it), first, so that none is left from an earlier point.
        for i in 0..memo.entries.len() {
            let entry = self.value_index(scenario, i, vars, memo);
            memo.entries[i] = entry;
        }
        if let Some(e) = self.template_error {
            return Err(e);
        }
        memo.shape_at(scenario, vars)?;
        let mut bounds = self.bounds;
        for b in &self.bindings {
            b.apply(vars, out, &mut bounds)?;
        }
        if let Some(o) = memo.current.as_deref() {
            scenario.object_from_outline(vars, o, &mut out.object)?;
        }
        for m in &self.modes {
            if let Some(f) = out.fingers.get_mut(m.finger) {
                f.contact.mode = mode_of(scenario, m.var, vars);
            }
        }
        // Contacts placed `at` a swept location, after the slot writes (every contact is
        // placed, so that the points of all of them can be reported).
        let mut status = self.template_status;
        for b in &self.at_bindings {
            let s = match &b.at {
                Param::Const(v) => *v,
                Param::Expr(e) => e.eval(vars).map_err(|e| PointError {
                    field: Slot::At(b.finger).field(),
                    problem: PointProblem::Eval(e),
                })?,
            };
            let entry = memo.entries.get(b.finger).copied().flatten();
            let outline = match &memo.current {
                Some(o) => Some(&**o),
                None => scenario.object.shape.as_ref().map(|s| &*s.outline),
            };
            let s = at_s(scenario, b.finger, s, outline)?;
            let table = memo.fingers.get_mut(b.finger).and_then(Option::as_mut);
            let tabled = match (entry, table, outline) {
                (Some(d), Some(t), Some(o)) => t.placed(d, || locate(o, s)),
                _ => None,
            };
            let placed = match tabled {
                Some(p) => write_placed(b.finger, Some(p), out),
                None => place_at(outline, b.finger, s, out),
            };
            match placed {
                Err(e) if is_status(&e) => status = status.or(Some(e)),
                other => other?,
            }
        }
        if status.is_none() && self.needs.hands {
            status = self.solve_hands_memo(scenario, vars, out, memo);
        }
        for &rule in &self.rules {
            rule.check(out, &bounds)
                .map_err(|v| rule_error(rule, scenario, v))?;
        }
        status.map_or(Ok(()), Err)
    }

    /// The entry of finger `i`'s tables in `memo` for the value its tabled variable has at
    /// `vars`: the value's index, or its (value, perturbation) entry in a perturbed table
    /// (see `memo.rs`).
    #[inline]
    fn value_index(
        &self,
        scenario: &Scenario,
        i: usize,
        vars: &[f64],
        memo: &PlanMemo,
    ) -> Option<usize> {
        let t = self.tables.get(i).copied().flatten()?;
        let values = &scenario.grid.vars.get(t.var)?.values;
        let table = memo.fingers.get(i)?.as_ref()?;
        table.entry(values, *vars.get(t.var)?, memo.sample)
    }

    /// [`solve_hands`] with each tabled finger's step looked up in `memo`.
    #[inline]
    fn solve_hands_memo(
        &self,
        scenario: &Scenario,
        vars: &[f64],
        grasp: &mut Grasp,
        memo: &mut PlanMemo,
    ) -> Option<PointError> {
        let pose = grasp.object.pose;
        let mut worst = None;
        for (i, (spec, finger)) in scenario.fingers.iter().zip(&mut grasp.fingers).enumerate() {
            let ik = self.iks.get(i).and_then(Option::as_ref);
            // A locator has no joints: no inverse kinematics, no limits.
            let Some(chain) = finger.chain() else {
                continue;
            };
            let branch = spec.branch_at(&scenario.grid, vars);
            let limits = match Ranges::at(spec, i, chain, vars) {
                Ok(l) => l,
                Err(e) => return Some(e),
            };
            // The table holds the two joint values of a two-joint finger's step.
            let two = chain.len() == 2;
            let entry = memo.entries.get(i).copied().flatten();
            let table = memo
                .fingers
                .get_mut(i)
                .and_then(Option::as_mut)
                .filter(|_| two);
            let flag = match (entry, table) {
                (Some(d), Some(t)) => {
                    let mut computed = None;
                    let solved = t.solved(d, || {
                        let flag = solve_finger(branch, limits, ik, finger, &pose);
                        let q = finger.chain().map_or([0.0; 2], |c| {
                            let j = c.joints();
                            [j[0].q, j[1].q]
                        });
                        computed = Some(flag);
                        Solved { q, flag }
                    });
                    match (computed, solved) {
                        (Some(flag), _) => flag,
                        (None, Some(s)) => {
                            if let Some(chain) = finger.chain_mut() {
                                let joints = chain.joints_mut();
                                joints[0].q = s.q[0];
                                joints[1].q = s.q[1];
                            }
                            s.flag
                        }
                        (None, None) => solve_finger(branch, limits, ik, finger, &pose),
                    }
                }
                _ => solve_finger(branch, limits, ik, finger, &pose),
            };
            worst = worse(worst, i, flag);
        }
        worst
    }

    /// The force-assignment method and bounds at a point, as [`Scenario::force_bounds`].
    pub fn force_bounds(
        &self,
        scenario: &Scenario,
        vars: &[f64],
    ) -> Result<Option<(ForceMethod, f64, Option<f64>)>, PointError> {
        let Some(method) = self.method else {
            return Ok(None);
        };
        let mut bounds = self.bounds;
        if !self.force_bindings.is_empty() {
            let mut scratch = scratch_grasp();
            for b in &self.force_bindings {
                b.apply(vars, &mut scratch, &mut bounds)?;
            }
            for &rule in &self.force_rules {
                rule.check(&scratch, &bounds)
                    .map_err(|v| rule_error(rule, scenario, v))?;
            }
        }
        Ok(Some((method, bounds.grip, bounds.limit)))
    }
}

#[cfg(test)]
mod tests;
