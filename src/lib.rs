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
//! Sweeping a whole grid in parallel is [`sweep::run`].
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
//! Each layer depends only on those above it (`tests/architecture.rs` checks that there is no
//! import circle and that the computation does not reach the presentation):
//!
//! | layer | modules |
//! |---|---|
//! | mathematics | [`geometry`] (SE(2), Ω, ×), [`eigen`] (symmetric 3×3 eigen-solver) |
//! | mechanics | [`chain`] (finger chains of n ≥ 2 joints, Jacobians), [`ik`] (closed-form inverse kinematics of two joints, joint limits), [`contact`] (frames, curvature), [`shape`] (object outlines), [`collision`] (fingers against the object), [`status`] |
//! | the paper's model | [`stiffness`] (the one entry point: Eqs. 22–62 for two joints, the constrained-Hessian route [`stiffness::general`] for more), [`design`] (Eqs. 33–35, 49), [`model`] (a concrete grasp), [`analysis`] (H, verdict, weighting), [`detail`] (Eqs. 36–37, 52–55), [`equilibrium`] (force assignment), [`modal`] (mass matrix, `H v = μ M v`), [`stability_opt`] (the most stable forces), [`stability_forces`] (`max_stability` on a grasp) |
//! | the check | [`exact`] (the exact-energy route, independent of the formulas) |
//! | input | [`expr`], [`suggest`], [`scenario`] (raw TOML → validated model → per-point program) |
//! | running | [`point`] (one grid point end to end), [`refine`] (local polish of the best list), [`select`] (the best list's `distinct` and `on_border` rules and its rows), [`sweep`] (parallel, ordered, bounded), [`rows`] (the row format's Arrow columns and batches, evaluation of index lists), [`resume`] (reading back a killed sweep), [`merge`] (joining shard tables) |
//! | output | [`output`] (the one row definition: CSV rows, detail columns, progress), [`parquet_out`] (the resumable Parquet writer, row-group merge), [`report`] (analyze text/JSON, detail forms, mode names), [`outline_report`] (the `outline` listing, `analyze`'s object block), [`draw`] (pictures: model → SVG) |
//!
//! The command line is not part of the library. `src/main.rs` parses the arguments, and the
//! commands behind it (`src/cli/commands.rs`: reading files, choosing output paths, writing
//! atomically, mapping errors to exit codes) are CLI glue compiled only into the binary; they
//! call the modules above and nothing else.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

/// The crate's version (as in `graspopt.version` of a Parquet file's metadata).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub use analysis::Analysis;
pub use eigen::Eigen;
pub use equilibrium::{
    AssignMethod, ForceAssigner, ForceContact, ForceOutcome, ForceProblem, ForceStatus,
};
pub use model::Grasp;
pub use point::PointEvaluator;
pub use scenario::{Scenario, ScenarioError};
pub use status::Status;

pub mod analysis;
pub mod chain;
pub mod collision;
pub mod contact;
pub mod design;
pub mod detail;
pub mod draw;
pub mod eigen;
pub mod equilibrium;
pub mod exact;
pub mod expr;
pub mod geometry;
pub mod ik;
pub mod merge;
pub mod modal;
pub mod model;
pub mod outline_report;
pub mod output;
pub mod parquet_out;
pub mod point;
pub mod refine;
pub mod report;
pub mod resume;
pub mod robust;
pub mod rows;
pub mod scenario;
pub mod select;
pub mod shape;
pub mod stability_forces;
pub mod stability_opt;
pub mod status;
pub mod stiffness;
pub mod suggest;
pub mod sweep;
