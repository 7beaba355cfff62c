//! placeholder until the helper delivers (not committed)
pub type Vec2 = nalgebra::Vector2<f64>;
#[derive(Clone, Copy, Debug, PartialEq, Eq)] pub enum AssignMethod { MinNorm, MinMax, MaxMargin }
#[derive(Clone, Copy, Debug)] pub struct ForceContact { pub point: Vec2, pub normal: Vec2, pub friction: Option<f64> }
#[derive(Clone, Copy, Debug)] pub struct ForceProblem<'a> { pub contacts: &'a [ForceContact], pub origin: Vec2, pub com: Vec2, pub weight: Vec2, pub grip: f64, pub limit: Option<f64>, pub method: AssignMethod }
#[derive(Clone, Copy, Debug, PartialEq, Eq)] pub enum ForceStatus { Ok, Infeasible, NumericalFailure }
#[derive(Clone, Copy, Debug)] pub struct ForceOutcome { pub status: ForceStatus, pub objective: f64 }
pub struct ForceAssigner;
impl ForceAssigner { pub fn new() -> Self { ForceAssigner } pub fn assign(&mut self, _p: &ForceProblem<'_>, _f: &mut [Vec2]) -> ForceOutcome { ForceOutcome { status: ForceStatus::NumericalFailure, objective: f64::NAN } } }
