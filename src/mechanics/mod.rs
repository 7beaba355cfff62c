//! The mechanism and the object: finger chains of n ≥ 2 joints (forward kinematics, Jacobians),
//! inverse kinematics and joint limits, contact frames and curvatures, object outlines, and the
//! collision test of fingers against the object. Everything in Σb, metres and radians.

pub mod chain;
pub mod collision;
pub mod contact;
pub mod ik;
pub mod shape;
