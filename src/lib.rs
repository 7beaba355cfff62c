//! graspopt: static stability of a planar object grasped by two-joint fingers, by the
//! potential-energy method of Yamada et al. ("Static Stability Analysis of a Single Planar
//! Object Grasped by a Multifingered Hand").
//!
//! Dependencies point one way: `geometry` → `finger`, `contact` → `stiffness`, `design` →
//! `model` → `analysis`, `exact` → `scenario` → `sweep` → `output`. The binary only parses the
//! command line, calls into this library and maps the outcome to an exit code.

pub mod analysis;
pub mod contact;
pub mod design;
pub mod detail;
pub mod exact;
pub mod finger;
pub mod geometry;
pub mod model;
pub mod status;
pub mod stiffness;
pub mod suggest;
pub mod equilibrium;
pub mod expr;
pub mod scenario;
pub mod commands;
pub mod output;
pub mod point;
pub mod report;
pub mod sweep;
