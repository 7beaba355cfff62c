//! Scenario files: from TOML text to the concrete grasp of each grid point. The format is
//! `docs/scenario.md`.
//!
//! Three layers, one file each:
//!
//! 1. **raw** ([`raw`]): syntax, keys and types, with serde (`deny_unknown_fields`);
//!    the types mirror the file format one to one.
//! 2. **validated spec** (`spec.rs`, built by `validate.rs`, the `TryFrom<RawScenario>`):
//!    every rule of the format checked, each number a [`Param`] (a constant or a compiled
//!    expression over the sweep variables of the [`Grid`], `grid.rs`). Nothing is validated
//!    again afterwards.
//! 3. **per-point program** (`program.rs`): [`Scenario::compile`] resolves the constants
//!    once into a template [`Grasp`](super::model::Grasp) and keeps one compiled binding per
//!    swept value; [`PointProgram::instantiate`] fills a grid point without allocating.
//!
//! Between 2 and 3 sit the two tables everything else derives from: `slots.rs`, the one walk
//! over the fields ([`Scenario::fields`]) that says where each number goes ([`Slot`]), and
//! `rules.rs`, each rule of the format written once ([`Rule`]). A rule whose inputs are
//! constant is checked at validation (a [`ScenarioError`], exit 2, naming the field and the
//! value); one with a swept input is checked at each point by the same function (a
//! [`PointError`], status `invalid_input`, or the analysis's own status such as
//! `invalid_curvature`). Errors are in `errors.rs`.
//!
//! Where the next features go: a new number of the file (an object's `density`, a finger's
//! joint `limits`) is a raw key, a spec field, a [`Slot`] and one line of
//! [`Scenario::fields`]; a new constraint on it is a [`Rule`]; a new choice (`assign`,
//! `objective`) is a row of [`ASSIGN_METHODS`] or [`Objective::ALL`]. Quantities computed
//! from others per point (a contact from a shape and its `at`, joint values from inverse
//! kinematics) belong after the slot writes of [`PointProgram::instantiate`], reading the
//! grasp the slots filled. Fingers hold a list of joints (n ≥ 2), which fill the chain of
//! the grasp's `Finger` whatever their number.
//!
//! Units are SI (m, rad, N, N·m/rad, N/m, kg, m/s²); object quantities in Σo, poses,
//! gravity and forces in Σb.

pub mod expr;
pub mod suggest;

pub mod names;
pub mod raw;

mod errors;
mod grid;
mod memo;
mod plan;
mod program;
mod rules;
mod slots;
mod spec;
mod validate;

pub use errors::{FieldPath, PointError, PointProblem, ScenarioError, Shortest};
pub use grid::{Grid, GridCursor, SweepValues, SweepVar, MAX_GRID_POINTS};
pub use memo::PlanMemo;
pub use plan::{known_outputs, FingerKnown};
pub use program::{PlanNeeds, PointProgram};
pub use rules::{AtPoint, Rule, Violation};
pub use slots::{Field, ForceBounds, Slot};
pub use spec::{
    BaseSpec, ContactGeometry, ContactSpec, CurvatureSpec, FingerSpec, ForceMethod, ForceSpec,
    FromOutline, Inertia, JointSpec, Measure, ModeSpec, ObjectSpec, Objective, Param, Robust,
    Scenario, Select, ShapeInfo, StiffnessSpec, Varied, ASSIGN_METHODS,
};

impl Scenario {
    /// Reads a scenario from TOML text: [`raw::parse_raw`], then validation.
    pub fn from_toml(src: &str) -> Result<Scenario, ScenarioError> {
        Scenario::try_from(raw::parse_raw(src)?)
    }
}
