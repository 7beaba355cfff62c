//! graspopt: static stability of a planar object grasped by fingers of two or more joints, by the
//! potential-energy method of Yamada et al. ("Static Stability Analysis of a Single Planar
//! Object Grasped by a Multifingered Hand").
//!
//! # The main path
//!
//! A scenario (the TOML format of `docs/scenario.md`) is parsed and validated once into a
//! [`Scenario`]; a [`PointEvaluator`] builds the grasp of one grid point, assigns the contact
//! forces when the scenario asks for it, and analyses it into an [`Analysis`]: the stiffness
//! matrix H (Eq. 62), its eigen-decomposition, the verdict and a [`Status`] (an unstable,
//! infeasible or singular grasp is data, not an error). A [`ForceAssigner`] solves the
//! equilibrium force-assignment problem ([`ForceProblem`], [`AssignMethod`]) on its own too.
//! Sweeping a whole grid in parallel is [`run::sweep::run`].
//!
//! ```
//! use graspopt::{PointEvaluator, Scenario, Status};
//!
//! // Example 1 of the paper: two 2R fingers squeezing the object with rolling contacts.
//! let toml = r#"
//! name = "squeeze"
//!
//! [[finger]]
//! name = "f1"
//! links = [0.03, 0.03]
//! angles = ["pi/4", "pi/2"]
//! tip_radius = 0.005
//! stiffness = [1, 1]
//! force = [3, 0]
//! [finger.contact]
//! point = [0.02, 0]
//! normal = 0
//! curvature = 100
//! mode = "rolling"
//!
//! [[finger]]
//! name = "f2"
//! links = [0.03, 0.03]
//! angles = ["3*pi/4", "-pi/2"]
//! tip_radius = 0.005
//! stiffness = [1, 1]
//! force = [-3, 0]
//! [finger.contact]
//! point = [-0.02, 0]
//! normal = "pi"
//! curvature = 100
//! mode = "rolling"
//! "#;
//! let scenario = Scenario::from_toml(toml)?;
//! let mut evaluator = PointEvaluator::new(&scenario);
//! let analysis = evaluator.evaluate(0);
//! assert_eq!(analysis.status, Status::Ok);
//! let eigen = analysis.eigen.as_ref().expect("H of an analysed grasp");
//! let lambda_min = eigen.values[0]; // ascending
//! assert!(lambda_min > 0.0 && analysis.stable);
//! println!("λ_min = {lambda_min:.4} along {:?}", eigen.vector(0));
//! # Ok::<(), graspopt::ScenarioError>(())
//! ```
//!
//! `examples/stability_of_a_squeeze.rs` does the same from a shipped scenario file and also
//! assigns the forces. The format, the conventions (frames, signs, units) and the corrections to
//! the paper are in `docs/scenario.md`, `docs/conventions.md` and `docs/errata.md`.
//!
//! # Layers
//!
//! The folders of `src/` are the layers, in this order; each imports only from the layers
//! above it (`tests/architecture.rs` checks the order folder by folder):
//!
//! | layer (folder) | modules |
//! |---|---|
//! | [`math`] | [`geometry`](math::geometry) (SE(2), Ω, ×), [`eigen`](math::eigen) (symmetric 3×3 eigen-solver), [`linalg`](math::linalg) (in-place dense kernels) |
//! | [`mechanics`] | [`chain`](mechanics::chain) (finger chains of n ≥ 2 joints, Jacobians), [`ik`](mechanics::ik) (closed-form inverse kinematics of two joints, joint limits), [`contact`](mechanics::contact) (frames, curvature), [`shape`](mechanics::shape) (object outlines), [`collision`](mechanics::collision) (fingers against the object) |
//! | [`model`] | a concrete grasp (fingers, locators, the object), [`status`](model::status) (what became of a point, with its precedence), [`tolerances`](model::tolerances) (every tolerance of a status check) |
//! | [`stiffness`] | the one entry point (Eqs. 22–62 in closed form for two joints, the constrained-Hessian route [`general`](stiffness::general) for more), [`design`](stiffness::design) (Eqs. 33–35, 49) |
//! | [`analysis`] | H, its eigen-decomposition, the verdict and weighting; [`detail`](analysis::detail) (Eqs. 36–37, 52–55); [`modal`](analysis::modal) (mass matrix, `H v = μ M v`) |
//! | [`forces`] | [`equilibrium`](forces::equilibrium) (force assignment in the friction cones), [`stability_opt`](forces::stability_opt) (the most stable forces), [`stability_forces`](forces::stability_forces) (`max_stability` on one grasp) |
//! | [`exact`] | the check: the exact-energy route, independent of the formulas |
//! | [`scenario`] | raw TOML → validated scenario → per-point program, with [`expr`](scenario::expr), [`suggest`](scenario::suggest) and [`names`](scenario::names) (the output columns' names) |
//! | [`run`] | [`point`](run::point) (one grid point end to end), [`row`](run::row) (the one row definition; CSV text), [`columns`](run::columns) (the same rows as Arrow columns), [`sweep`](run::sweep), [`select`](run::select) and [`refine`](run::refine) (the best list), [`resume`](run::resume), [`merge`](run::merge) and [`merge_best`](run::merge_best) (shards' tables and best lists), [`parquet_out`](run::parquet_out), [`robust`](run::robust) (placement-error perturbations) |
//! | [`present`] | [`report`](present::report) (analyze text/JSON, detail forms, mode names), [`outline_report`](present::outline_report), [`sweep_report`](present::sweep_report) (the summary of a finished sweep), [`draw`](present::draw) (pictures: model → SVG) |
//!
//! The command line is not part of the library. `src/main.rs` parses the arguments, and the
//! commands behind it (`src/cli/commands/`: reading files, choosing output paths, writing
//! atomically, mapping errors to exit codes) are CLI glue compiled only into the binary; they
//! call the modules above and nothing else.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

/// The crate's version (as in `graspopt.version` of a Parquet file's metadata).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub use analysis::Analysis;
pub use forces::equilibrium::{
    AssignMethod, ForceAssigner, ForceContact, ForceOutcome, ForceProblem, ForceStatus,
};
pub use math::eigen::Eigen;
pub use model::status::Status;
pub use model::Grasp;
pub use run::point::PointEvaluator;
pub use scenario::{Scenario, ScenarioError};

pub mod analysis;
pub mod exact;
pub mod forces;
pub mod math;
pub mod mechanics;
pub mod model;
pub mod present;
pub mod run;
pub mod scenario;
pub mod stiffness;
