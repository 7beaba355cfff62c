//! The mathematics the model stands on: planar rigid motions (SE(2), the Ω operator, the planar
//! cross product), the symmetric 3×3 eigen-solver and small in-place dense kernels
//! ([`linalg`]: null space, KKT, elimination). No physics, no units beyond metres and
//! radians.

pub mod eigen;
pub mod geometry;
pub mod linalg;
