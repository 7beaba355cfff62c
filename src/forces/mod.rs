//! The contact forces: the equilibrium force assignment inside the friction cones
//! ([`equilibrium`], Clarabel), and the most stable forces ([`stability_opt`] on a polytope of
//! forces, [`stability_forces`] on one grasp). Forces in N, torques in N·m, everything in Σb.

pub mod equilibrium;
pub mod stability_forces;
pub mod stability_opt;
