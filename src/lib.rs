//! graspopt: static stability of a planar object grasped by two-joint fingers, by the
//! potential-energy method of Yamada et al. ("Static Stability Analysis of a Single Planar
//! Object Grasped by a Multifingered Hand").
//!
//! The layers, each depending only on those above it:
//!
//! | layer | modules |
//! |---|---|
//! | mathematics | [`geometry`] (SE(2), Ω, ×), [`eigen`] (symmetric 3×3 eigen-solver) |
//! | mechanics | [`finger`] (chains, Jacobians), [`contact`] (frames, curvature), [`status`] |
//! | the paper's model | [`stiffness`] (Eqs. 22–62), [`design`] (Eqs. 33–35, 49), [`model`] (a concrete grasp), [`analysis`] (H, verdict, weighting), [`detail`] (Eqs. 36–37, 52–55), [`equilibrium`] (force assignment) |
//! | the check | [`exact`] (exact-energy route, independent of the formulas) |
//! | input | [`expr`], [`suggest`], [`scenario`] (raw TOML → validated model → per-point program) |
//! | running | [`point`] (one grid point end to end), [`sweep`] (parallel, ordered, bounded), [`resume`] (reading back a killed sweep), [`merge`] (joining shard CSVs) |
//! | output | [`output`] (CSV rows, detail columns, progress), [`report`] (analyze text/JSON, detail forms, mode names), [`draw`] (pictures: model → SVG), [`commands`] |
//!
//! The binary only parses the command line, calls [`commands`] and maps the outcome to an
//! exit code.

pub mod analysis;
pub mod contact;
pub mod design;
pub mod detail;
pub mod draw;
pub mod eigen;
pub mod equilibrium;
pub mod exact;
pub mod expr;
pub mod finger;
pub mod geometry;
pub mod merge;
pub mod model;
pub mod output;
pub mod point;
pub mod report;
pub mod resume;
pub mod scenario;
pub mod status;
pub mod stiffness;
pub mod suggest;
pub mod sweep;
