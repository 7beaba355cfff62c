//! The two kinds of failure of the scenario layer.
//!
//! A [`ScenarioError`] rejects a file (the command exits with code 2): the first problem,
//! named by its field path (`finger[1].contact.curvature`) and, where there is one, the
//! offending value. A [`PointError`] is a rule broken by a swept value at one grid point: it
//! is data, reported as the point's status `invalid_input`, and never aborts a sweep. A rule
//! is checked by one function for both (see `rules.rs`): constant inputs at validation, which
//! gives a [`ScenarioError`]; swept inputs per point, which gives a [`PointError`].

use super::raw::RawError;
use crate::model::status::Status;
use crate::scenario::expr::{EvalError, ExprError};
use std::fmt;
use thiserror::Error;

/// Why a scenario was rejected. Each variant names the field as a path
/// (`finger[1].contact.curvature`) and, where there is one, the offending value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Syntax, unknown keys, missing keys and wrong types.
    #[error("{0}")]
    Raw(#[from] RawError),
    /// An expression that does not parse or names an unknown variable.
    #[error("{path}: {source}")]
    Expression {
        /// The field.
        path: String,
        /// What is wrong with it.
        #[source]
        source: ExprError,
    },
    /// A constant expression that has no finite value.
    #[error("{path}: expression \"{expr}\" has no finite value: {source}")]
    Evaluation {
        /// The field.
        path: String,
        /// The expression.
        expr: String,
        /// The evaluation failure.
        #[source]
        source: EvalError,
    },
    /// A value that breaks a rule of the format.
    #[error("{path}: {problem} (got {value})")]
    Value {
        /// The field.
        path: String,
        /// The value as written or computed.
        value: String,
        /// The rule it breaks.
        problem: String,
    },
    /// An array of the wrong length.
    #[error("{path}: expected {expected} values, found {found}")]
    Length {
        /// The field.
        path: String,
        /// Required length.
        expected: &'static str,
        /// Actual length.
        found: usize,
    },
    /// A finger with fewer than two joints.
    #[error("{path}: a finger needs at least two joints, found {found}")]
    JointCount {
        /// The field that sets the count.
        path: String,
        /// How many joints it has.
        found: usize,
    },
    /// Keys that exclude each other, or one that needs another.
    #[error("{path}: {message}")]
    Conflict {
        /// The table.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Two fingers with the same name.
    #[error("{path}: duplicate finger name `{name}` (also used by finger[{first}])")]
    DuplicateName {
        /// The field.
        path: String,
        /// The name.
        name: String,
        /// Index of the first finger with this name.
        first: usize,
    },
    /// An `[object.shape]` that is no valid outline (a self-intersecting polygon, a fillet
    /// too large, SVG data that does not parse or is not one closed subpath).
    #[error("{path}: {source}")]
    Shape {
        /// The table (`object.shape`); the message names the key and the value.
        path: String,
        /// What is wrong.
        #[source]
        source: crate::mechanics::shape::ShapeError,
    },
    /// A fixed base that does not put the fingertip on its contact.
    #[error("{path}: the fingertip misses its contact by {distance:.3e} m (normal off by {angle:.3e} rad); allowed 1e-9")]
    BaseMiss {
        /// The field.
        path: String,
        /// Distance between the fingertip-circle centre and where it must be (m).
        distance: f64,
        /// Normal misalignment (rad).
        angle: f64,
    },
}

/// A number as messages print it: the shortest decimal that reads back as the same double,
/// in scientific form where the plain one would be long (`1e308`, not 309 digits; `1e-7`,
/// not `0.0000001`); `0.005`, `-1` and `1000000000` as they are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shortest(pub f64);

impl fmt::Display for Shortest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v.is_finite() && v != 0.0 && !(1e-4..1e16).contains(&a) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

impl ScenarioError {
    /// A [`ScenarioError::Value`].
    pub(crate) fn value(
        path: impl Into<String>,
        value: impl fmt::Display,
        problem: impl Into<String>,
    ) -> Self {
        ScenarioError::Value {
            path: path.into(),
            value: value.to_string(),
            problem: problem.into(),
        }
    }
}

/// Where in the scenario a value of one grid point comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldPath {
    /// Finger index, if the field belongs to a finger.
    pub finger: Option<usize>,
    /// Joint index, if the field belongs to a joint of that finger.
    pub joint: Option<usize>,
    /// The field within the joint, the finger or the scenario (`contact.radius`,
    /// `object.mass`, `q`).
    pub name: &'static str,
}

impl FieldPath {
    /// A field of the scenario outside the fingers.
    pub const fn top(name: &'static str) -> Self {
        FieldPath {
            finger: None,
            joint: None,
            name,
        }
    }

    /// A field of finger `i`.
    pub const fn finger(i: usize, name: &'static str) -> Self {
        FieldPath {
            finger: Some(i),
            joint: None,
            name,
        }
    }

    /// A field of joint `j` of finger `i`.
    pub const fn joint(i: usize, j: usize, name: &'static str) -> Self {
        FieldPath {
            finger: Some(i),
            joint: Some(j),
            name,
        }
    }
}

/// `finger[1].joints[0].q`, `finger[0].contact.radius`, `object.mass`.
impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(i) = self.finger {
            write!(f, "finger[{i}].")?;
        }
        if let Some(j) = self.joint {
            write!(f, "joints[{j}].")?;
        }
        f.write_str(self.name)
    }
}

/// A rule broken by a swept value at one grid point (status `invalid_input`), or a grasp
/// that a planning status prevents ([`PointProblem::Status`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointError {
    /// The field.
    pub field: FieldPath,
    /// What went wrong.
    pub problem: PointProblem,
}

/// What went wrong at a grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum PointProblem {
    /// An expression has no finite value.
    Eval(EvalError),
    /// A value breaks a rule.
    Rule(&'static str),
    /// The point's grasp cannot be built for a planning reason (`corner`: a contact `at` a
    /// sharp corner), which is the point's status rather than `invalid_input`. Such a
    /// status is a status even where its cause is constant (`docs/scenario.md#rules-that-depend-on-swept-values`).
    Status(Status),
}

impl PointError {
    /// The status of a point that failed this way: `invalid_input`, or the planning status.
    pub fn status(&self) -> Status {
        match self.problem {
            PointProblem::Status(s) => s,
            PointProblem::Eval(_) | PointProblem::Rule(_) => Status::InvalidInput,
        }
    }
}

impl fmt::Display for PointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.problem {
            PointProblem::Eval(e) => write!(f, "{}: {e}", self.field),
            PointProblem::Rule(r) => write!(f, "{}: {r}", self.field),
            PointProblem::Status(s) => write!(f, "{}: {s}", self.field),
        }
    }
}

impl std::error::Error for PointError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.problem {
            PointProblem::Eval(e) => Some(e),
            PointProblem::Rule(_) | PointProblem::Status(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn point_errors_name_the_field_and_keep_their_cause() {
        let e = PointError {
            field: FieldPath::joint(1, 0, "q"),
            problem: PointProblem::Eval(EvalError::DivisionByZero),
        };
        assert_eq!(e.to_string(), "finger[1].joints[0].q: division by zero");
        assert_eq!(e.source().unwrap().to_string(), "division by zero");
        let e = PointError {
            field: FieldPath::top("object.mass"),
            problem: PointProblem::Rule("must be ≥ 0"),
        };
        assert_eq!(e.to_string(), "object.mass: must be ≥ 0");
        assert!(e.source().is_none());
        assert_eq!(
            FieldPath::finger(2, "contact.radius").to_string(),
            "finger[2].contact.radius"
        );
    }

    #[test]
    fn numbers_in_messages_are_short_and_read_back() {
        for (v, shown) in [
            (1e308, "1e308"),
            (-1.5e300, "-1.5e300"),
            (1e-7, "1e-7"),
            (0.005, "0.005"),
            (-1.0, "-1"),
            (1e9, "1000000000"),
            (0.0, "0"),
            (0.1 + 0.2, "0.30000000000000004"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
        ] {
            assert_eq!(Shortest(v).to_string(), shown);
            assert_eq!(shown.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }

    #[test]
    fn scenario_errors_keep_their_cause() {
        let e = ScenarioError::Evaluation {
            path: "object.mass".into(),
            expr: "1/0".into(),
            source: EvalError::DivisionByZero,
        };
        assert_eq!(
            e.to_string(),
            "object.mass: expression \"1/0\" has no finite value: division by zero"
        );
        assert_eq!(e.source().unwrap().to_string(), "division by zero");
        let v = ScenarioError::value("finger[0].tip_radius", -1.0, "must be > 0");
        assert_eq!(v.to_string(), "finger[0].tip_radius: must be > 0 (got -1)");
        let raw = RawError::Schema {
            path: "x".into(),
            line: None,
            msg: "missing key `q`".into(),
        };
        let from: ScenarioError = raw.clone().into();
        assert_eq!(from, ScenarioError::Raw(raw));
    }
}
