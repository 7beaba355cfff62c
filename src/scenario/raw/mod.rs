//! The raw TOML layer of a scenario file: syntax and types only.
//!
//! The types here mirror the file format of `docs/scenario.md` one to one. Every table
//! rejects unknown keys, required keys must be present and values must have the right
//! TOML type; nothing else is checked (array lengths, ranges, combinations of keys and
//! the meaning of expressions are the validation layer's job).
//!
//! [`parse_raw`] reports the first problem as a [`RawError`]: a TOML syntax error with
//! its line and column, or a schema error with the dotted path of the offending value
//! (`finger[1].contact.curvature`, `object.pose[2]`, `sweep.theta.steps`), the line it
//! is on, and a message such as ``unknown key `curvatur` (did you mean `curvature`?)``.

use std::fmt;

use crate::scenario::suggest::suggest;

use serde::de::{self, value::MapAccessDeserializer, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

/// A number, or a string holding an expression (parsed later).
///
/// TOML integers and floats (also `inf` and `nan`, which validation rejects) become
/// [`RawNum::Num`]; strings become [`RawNum::Expr`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RawNum {
    /// A TOML integer or float.
    Num(f64),
    /// A string, holding an expression.
    Expr(String),
}

impl<'de> Deserialize<'de> for RawNum {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct NumVisitor;

        impl Visitor<'_> for NumVisitor {
            type Value = RawNum;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an expression string")
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawNum, E> {
                Ok(RawNum::Num(v as f64))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawNum, E> {
                Ok(RawNum::Num(v as f64))
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawNum, E> {
                Ok(RawNum::Num(v))
            }

            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawNum, E> {
                Ok(RawNum::Expr(v.to_owned()))
            }

            fn visit_string<E: de::Error>(self, v: String) -> Result<RawNum, E> {
                Ok(RawNum::Expr(v))
            }
        }

        deserializer.deserialize_any(NumVisitor)
    }
}

/// A value of a `values = [...]` sweep list: a number or a string (a contact mode).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RawValue {
    /// A TOML integer or float.
    Num(f64),
    /// A string (a contact mode, or an expression).
    Str(String),
}

impl<'de> Deserialize<'de> for RawValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ValueVisitor;

        impl Visitor<'_> for ValueVisitor {
            type Value = RawValue;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or a string")
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawValue, E> {
                Ok(RawValue::Num(v as f64))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawValue, E> {
                Ok(RawValue::Num(v as f64))
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawValue, E> {
                Ok(RawValue::Num(v))
            }

            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawValue, E> {
                Ok(RawValue::Str(v.to_owned()))
            }

            fn visit_string<E: de::Error>(self, v: String) -> Result<RawValue, E> {
                Ok(RawValue::Str(v))
            }
        }

        deserializer.deserialize_any(ValueVisitor)
    }
}

/// The whole scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawScenario {
    /// `name`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
    /// `[object]`.
    #[serde(default, deserialize_with = "some_table")]
    pub object: Option<RawObject>,
    /// The `[[finger]]` tables, in file order (empty when there are none).
    #[serde(default)]
    pub finger: Vec<RawFinger>,
    /// `[sweep]`.
    #[serde(default, deserialize_with = "some_table")]
    pub sweep: Option<RawSweep>,
    /// `[select]`.
    #[serde(default, deserialize_with = "some_table")]
    pub select: Option<RawSelect>,
    /// `[forces]`.
    #[serde(default, deserialize_with = "some_table")]
    pub forces: Option<RawForces>,
    /// `[output]`.
    #[serde(default, deserialize_with = "some_table")]
    pub output: Option<RawOutput>,
}

/// `[object]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawObject {
    /// `pose = [x, y, angle]`.
    pub pose: Option<Vec<RawNum>>,
    /// `mass`.
    pub mass: Option<RawNum>,
    /// `com = [x, y]`.
    pub com: Option<Vec<RawNum>>,
    /// `gravity = [gx, gy]`.
    pub gravity: Option<Vec<RawNum>>,
    /// `inertia` (kg·m² about the centre of gravity; a constant).
    pub inertia: Option<RawNum>,
    /// `density` (kg/m², with a shape; not with `mass`).
    pub density: Option<RawNum>,
    /// `[object.shape]`.
    #[serde(default, deserialize_with = "some_table")]
    pub shape: Option<RawShape>,
}

/// `[object.shape]`: every key of every shape type; which belong to the given `type` is
/// checked by the validation layer.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawShape {
    /// `type`: `circle`, `ellipse`, `rectangle`, `polygon` or `path`.
    #[serde(rename = "type")]
    pub kind: String,
    /// `radius` (circle).
    pub radius: Option<RawNum>,
    /// `semi_axes = [a, b]` (ellipse).
    pub semi_axes: Option<Vec<RawNum>>,
    /// `size = [width, height]` (rectangle).
    pub size: Option<Vec<RawNum>>,
    /// `vertices = [[x, y], …]` (polygon).
    pub vertices: Option<Vec<Vec<RawNum>>>,
    /// `corner_radius` (rectangle, polygon).
    pub corner_radius: Option<RawNum>,
    /// `svg` path data (path).
    pub svg: Option<String>,
    /// `scale` (path): metres per unit of the SVG data.
    pub scale: Option<RawNum>,
    /// `flip_y` (path): the SVG data is y-down.
    pub flip_y: Option<bool>,
    /// `corner_angle` (rectangle, polygon, path): the turn (rad) above which a junction is a
    /// sharp corner.
    pub corner_angle: Option<RawNum>,
}

/// One `[[finger]]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawFinger {
    /// `name`.
    pub name: String,
    /// `locator = true`: a fixed pin (the paper's prismatic model at the contact).
    pub locator: Option<bool>,
    /// `links = [l1, l2]` (shorthand chain).
    pub links: Option<Vec<RawNum>>,
    /// `angles = [q1, q2]` (with `links`).
    pub angles: Option<Vec<RawNum>>,
    /// `types` of the joints (with `links`).
    pub types: Option<Vec<String>>,
    /// `joints` (general chain).
    pub joints: Option<Vec<RawJoint>>,
    /// `tip` (with `joints`).
    pub tip: Option<Vec<RawNum>>,
    /// `tip_radius`.
    pub tip_radius: RawNum,
    /// `base_angle` (derived base).
    pub base_angle: Option<RawNum>,
    /// `base = [x, y, angle]` (fixed base).
    pub base: Option<Vec<RawNum>>,
    /// `branch`: `high` or `low` (a fixed hand solved by inverse kinematics).
    pub branch: Option<String>,
    /// `limits = [[lo1, hi1], [lo2, hi2]]`.
    pub limits: Option<Vec<Vec<RawNum>>>,
    /// `stiffness`.
    pub stiffness: RawStiffness,
    /// `force = [fx, fy]`.
    pub force: Option<Vec<RawNum>>,
    /// `[finger.contact]`.
    #[serde(deserialize_with = "one_table")]
    pub contact: RawContact,
}

/// One element of a finger's `joints` array.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawJoint {
    #[serde(rename = "type")]
    /// `type`: `revolute` (default) or `prismatic`.
    pub kind: Option<String>,
    /// `offset = [x, y, angle]`.
    pub offset: Option<Vec<RawNum>>,
    /// `q`: the joint value (omitted in every joint of a fixed hand solved by inverse
    /// kinematics).
    pub q: Option<RawNum>,
}

/// A finger's joint stiffness, in one of its three forms.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RawStiffness {
    /// `[s1, s2]`: the diagonal of S.
    Diagonal(Vec<RawNum>),
    /// `[[s11, s12], [s21, s22]]`: the full matrix S, by rows.
    Full(Vec<Vec<RawNum>>),
    /// `{ prismatic = [sx, sy] }`.
    Prismatic(Vec<RawNum>),
}

/// An element of a stiffness array: a number (diagonal form) or a row (full form).
enum StiffnessEntry {
    Num(RawNum),
    Row(Vec<RawNum>),
}

impl<'de> Deserialize<'de> for StiffnessEntry {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct EntryVisitor;

        impl<'de> Visitor<'de> for EntryVisitor {
            type Value = StiffnessEntry;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number, an expression string or an array of them (a matrix row)")
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<StiffnessEntry, E> {
                Ok(StiffnessEntry::Num(RawNum::Num(v as f64)))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<StiffnessEntry, E> {
                Ok(StiffnessEntry::Num(RawNum::Num(v as f64)))
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<StiffnessEntry, E> {
                Ok(StiffnessEntry::Num(RawNum::Num(v)))
            }

            fn visit_str<E: de::Error>(self, v: &str) -> Result<StiffnessEntry, E> {
                Ok(StiffnessEntry::Num(RawNum::Expr(v.to_owned())))
            }

            fn visit_string<E: de::Error>(self, v: String) -> Result<StiffnessEntry, E> {
                Ok(StiffnessEntry::Num(RawNum::Expr(v)))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<StiffnessEntry, A::Error> {
                let mut row = Vec::new();
                while let Some(x) = seq.next_element::<RawNum>()? {
                    row.push(x);
                }
                Ok(StiffnessEntry::Row(row))
            }
        }

        deserializer.deserialize_any(EntryVisitor)
    }
}

/// The table form of a stiffness, `{ prismatic = [sx, sy] }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table `{ prismatic = [sx, sy] }`")]
struct PrismaticTable {
    prismatic: Vec<RawNum>,
}

impl<'de> Deserialize<'de> for RawStiffness {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct StiffnessVisitor;

        impl<'de> Visitor<'de> for StiffnessVisitor {
            type Value = RawStiffness;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "a diagonal `[s1, s2]`, a matrix `[[s11, s12], [s21, s22]]` \
                     or a table `{ prismatic = [sx, sy] }`",
                )
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawStiffness, A::Error> {
                let mut nums = Vec::new();
                let mut rows = Vec::new();
                while let Some(entry) = seq.next_element::<StiffnessEntry>()? {
                    match entry {
                        StiffnessEntry::Num(x) => nums.push(x),
                        StiffnessEntry::Row(r) => rows.push(r),
                    }
                }
                match (nums.is_empty(), rows.is_empty()) {
                    (_, true) => Ok(RawStiffness::Diagonal(nums)),
                    (true, false) => Ok(RawStiffness::Full(rows)),
                    (false, false) => Err(de::Error::custom(
                        "a stiffness array mixes numbers and rows: write a diagonal \
                         `[s1, s2]` or a matrix `[[s11, s12], [s21, s22]]`",
                    )),
                }
            }

            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawStiffness, A::Error> {
                let table = PrismaticTable::deserialize(MapAccessDeserializer::new(map))?;
                Ok(RawStiffness::Prismatic(table.prismatic))
            }
        }

        deserializer.deserialize_any(StiffnessVisitor)
    }
}

/// The message of [`one_table`] for an array of tables, which [`schema_error`] replaces by one
/// naming the table.
const ARRAY_OF_TABLES: &str = "found an array of tables";

/// Deserializes a table that the format has once (`[object]`, `[finger.contact]`), refusing an
/// array of tables (`[[object]]`) with [`ARRAY_OF_TABLES`]: serde reads a struct from a
/// sequence too, and then named the type of its first field (`object[0]: expected an array,
/// found a table`).
fn one_table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<T, D::Error> {
    struct OneTable<T>(std::marker::PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for OneTable<T> {
        type Value = T;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a table")
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::deserialize(MapAccessDeserializer::new(map))
        }

        fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<T, A::Error> {
            Err(de::Error::custom(ARRAY_OF_TABLES))
        }
    }
    d.deserialize_any(OneTable(std::marker::PhantomData))
}

/// [`one_table`] for an optional table.
fn some_table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    one_table(d).map(Some)
}

/// `[finger.contact]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawContact {
    /// `point = [x, y]` in Σo (not with `at`).
    pub point: Option<Vec<RawNum>>,
    /// `normal`: outward normal angle in Σo (not with `at`).
    pub normal: Option<RawNum>,
    /// `at`: arc-length fraction on `[object.shape]`, or `{ piece = K, t = u }` /
    /// `{ edge = K, t = u }`, instead of point, normal, curvature.
    pub at: Option<RawAt>,
    /// `curvature` κo.
    pub curvature: Option<RawNum>,
    /// `radius` 1/κo.
    pub radius: Option<RawNum>,
    /// `mode`.
    pub mode: String,
    /// `friction` μ.
    pub friction: Option<RawNum>,
    /// `grip`: this contact's minimum normal push (N), over `[forces] grip`.
    pub grip: Option<RawNum>,
    /// `limit`: this contact's maximum normal push (N), over `[forces] limit`.
    pub limit: Option<RawNum>,
    /// `push`: this contact's set normal push (N), a clamp (grip = limit = push).
    pub push: Option<RawNum>,
}

/// `[finger.contact] at`: an arc-length fraction `s`, or a place on a piece or an edge.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RawAt {
    /// `at = s` (a number or an expression).
    Fraction(RawNum),
    /// `at = { piece = K, t = u }` or `at = { edge = K, t = u }` (exactly one of the two).
    Table(RawAtTable),
}

/// The table form of `at`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table `{ piece = K, t = u }` or `{ edge = K, t = u }`"
)]
pub struct RawAtTable {
    /// `piece = K`: the piece of `graspopt outline`.
    pub piece: Option<RawNum>,
    /// `edge = K`: the edge of a rectangle or polygon.
    pub edge: Option<RawNum>,
    /// `t = u`: the fraction of the piece's length, counter-clockwise.
    pub t: RawNum,
}

impl<'de> Deserialize<'de> for RawAt {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct AtVisitor;

        impl<'de> Visitor<'de> for AtVisitor {
            type Value = RawAt;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "a number or an expression string (the arc-length fraction s), or a table \
                     `{ piece = K, t = u }` or `{ edge = K, t = u }`",
                )
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawAt, E> {
                Ok(RawAt::Fraction(RawNum::Num(v as f64)))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawAt, E> {
                Ok(RawAt::Fraction(RawNum::Num(v as f64)))
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawAt, E> {
                Ok(RawAt::Fraction(RawNum::Num(v)))
            }

            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawAt, E> {
                Ok(RawAt::Fraction(RawNum::Expr(v.to_owned())))
            }

            fn visit_string<E: de::Error>(self, v: String) -> Result<RawAt, E> {
                Ok(RawAt::Fraction(RawNum::Expr(v)))
            }

            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawAt, A::Error> {
                RawAtTable::deserialize(MapAccessDeserializer::new(map)).map(RawAt::Table)
            }
        }

        deserializer.deserialize_any(AtVisitor)
    }
}

/// `[sweep]`: the sweep variables in declaration order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RawSweep(pub Vec<(String, RawSweepVar)>);

impl<'de> Deserialize<'de> for RawSweep {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct SweepVisitor;

        impl<'de> Visitor<'de> for SweepVisitor {
            type Value = RawSweep;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a table of sweep variables")
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawSweep, A::Error> {
                let mut vars = Vec::new();
                while let Some(name) = map.next_key::<String>()? {
                    let var = map.next_value::<RawSweepVar>()?;
                    vars.push((name, var));
                }
                Ok(RawSweep(vars))
            }
        }

        deserializer.deserialize_map(SweepVisitor)
    }
}

/// One sweep variable: `{ from, to, steps }` or `{ values = [...] }`. Which keys go
/// together is checked by the validation layer.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table `{ from, to, steps }` or `{ values = [...] }`"
)]
pub struct RawSweepVar {
    /// `from`.
    pub from: Option<RawNum>,
    /// `to`.
    pub to: Option<RawNum>,
    /// `steps`.
    pub steps: Option<i64>,
    /// `values`.
    pub values: Option<Vec<RawValue>>,
}

/// `[select]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawSelect {
    /// `objective`.
    pub objective: Option<String>,
    /// `scale = [dx, dy, dzeta]`.
    pub scale: Option<Vec<RawNum>>,
    /// `top`.
    pub top: Option<i64>,
    /// `refine`: polish the best list by a local optimisation (see `run::refine`).
    pub refine: Option<bool>,
    /// `distinct`: how many grid steps apart the points of the best list must be (see
    /// `run::select`).
    pub distinct: Option<RawNum>,
    /// `robust`: rank by the objective under perturbations of sweep variables (see
    /// `run::robust`).
    pub robust: Option<RawRobust>,
}

/// `[select] robust = { vary = { name = t, … }, samples = N, measure = "worst" | q }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawRobust {
    /// `vary`: sweep variable → tolerance (a constant expression).
    pub vary: Option<std::collections::BTreeMap<String, RawNum>>,
    /// `samples`.
    pub samples: Option<i64>,
    /// `measure`: the string `"worst"` or a quantile (a constant expression).
    pub measure: Option<RawNum>,
}

/// `[forces]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawForces {
    /// `assign`.
    pub assign: Option<String>,
    /// `grip`.
    pub grip: Option<RawNum>,
    /// `limit`.
    pub limit: Option<RawNum>,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table")]
pub struct RawOutput {
    /// `detail`.
    pub detail: Option<bool>,
}

/// Why a scenario file could not be read into a [`RawScenario`].
///
/// The messages read well after a file-name prefix (`scenarios/x.toml: ...`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RawError {
    /// The file holds more than [`MAX_SCENARIO_BYTES`] bytes (`check /dev/zero` read until
    /// memory ran out).
    #[error(
        "the file is larger than {} MiB, the most a scenario file may hold (is it a scenario?)",
        MAX_SCENARIO_BYTES >> 20
    )]
    TooLarge,
    /// The file is not UTF-8 text (TOML is): `line` (1-based) holds the first byte that is
    /// not, `byte` (0-based) its offset in the file.
    #[error("line {line}: not UTF-8 text (byte {byte} counted from 0): a TOML file is UTF-8")]
    NotUtf8 {
        /// 1-based line.
        line: usize,
        /// 0-based byte offset.
        byte: usize,
    },
    /// The file is not valid TOML (this includes duplicate keys). `line` and `column`
    /// are 1-based; the column counts characters.
    #[error("line {line}, column {column}: TOML syntax error: {msg}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column (characters).
        column: usize,
        /// The parser's message.
        msg: String,
    },
    /// Valid TOML that does not fit the schema: an unknown key, a missing key or a
    /// value of the wrong type.
    ///
    /// `path` is dotted with 0-based array indices (`finger[1].contact.curvature`;
    /// empty for the root). For an unknown key it ends with the key itself; for a
    /// missing key it is the table. `line` (1-based) is where the problem is, when known.
    ///
    /// Display names the table for an unknown key (the message names the key):
    /// ``finger[1].contact: unknown key `curvatur` (did you mean `curvature`?) (line 14)``.
    #[error("{}", display_schema(.path, *.line, .msg))]
    Schema {
        /// Dotted path of the offending value.
        path: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// What is wrong.
        msg: String,
    },
}

fn display_schema(path: &str, line: Option<usize>, msg: &str) -> String {
    let mut shown = path;
    // For an unknown key, show the table: the message already names the key.
    if let Some(key) = unknown_key_of(msg) {
        if shown == key {
            shown = "";
        } else if let Some(parent) = shown.strip_suffix(key).and_then(|p| p.strip_suffix('.')) {
            shown = parent;
        }
    }
    let mut out = String::new();
    if !shown.is_empty() {
        out.push_str(shown);
        out.push_str(": ");
    }
    out.push_str(msg);
    if let Some(line) = line {
        out.push_str(&format!(" (line {line})"));
    }
    out
}

/// The key named by an ``unknown key `k`...`` message.
fn unknown_key_of(msg: &str) -> Option<&str> {
    let rest = msg.strip_prefix("unknown key `")?;
    rest.find('`').map(|end| &rest[..end])
}

/// The most bytes a scenario file may hold: 256 MiB, far above any outline's vertices (a
/// polygon of 10⁶ vertices takes about 40 MB), and a bound on what reading a wrong path (a
/// device, a disk image) costs.
pub const MAX_SCENARIO_BYTES: usize = 256 << 20;

/// Reads a scenario file's bytes from `reader`, at most one byte more than
/// [`MAX_SCENARIO_BYTES`] (which [`scenario_text`] then refuses), so that an endless or huge
/// input stops there.
pub fn read_scenario_bytes(reader: impl std::io::Read) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    reader
        .take(MAX_SCENARIO_BYTES as u64 + 1)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// A scenario file's bytes as its text: [`RawError::TooLarge`] above [`MAX_SCENARIO_BYTES`],
/// [`RawError::NotUtf8`] where they are not UTF-8.
pub fn scenario_text(bytes: Vec<u8>) -> Result<String, RawError> {
    if bytes.len() > MAX_SCENARIO_BYTES {
        return Err(RawError::TooLarge);
    }
    String::from_utf8(bytes).map_err(|e| {
        let byte = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..byte].iter().filter(|&&b| b == b'\n').count();
        RawError::NotUtf8 { line, byte }
    })
}

/// Parses a scenario file into its raw form; see the module documentation.
pub fn parse_raw(src: &str) -> Result<RawScenario, RawError> {
    let root = toml::de::DeTable::parse(src).map_err(|err| {
        let (line, column) = err.span().map_or((1, 1), |span| line_col(src, span.start));
        let mut msg = err.message().trim_end().to_owned();
        // The parser says "duplicate key" without the key; its span is the key.
        if msg.starts_with("duplicate") {
            let key = err.span().and_then(|span| src.get(span)).map(str::trim);
            if let Some(key) = key.filter(|k| !k.is_empty() && k.len() <= 200) {
                msg = format!("{msg} `{key}`");
            }
        }
        RawError::Syntax { line, column, msg }
    })?;
    let sweep_order = sweep_declaration_order(root.get_ref());
    let deserializer = toml::Deserializer::from(root);
    let mut scenario: RawScenario =
        serde_path_to_error::deserialize(deserializer).map_err(|err| schema_error(src, &err))?;
    if let Some(sweep) = &mut scenario.sweep {
        // Without toml's `preserve_order` feature its tables iterate in key order;
        // restore the order of the file from the keys' positions.
        sweep.0.sort_by_key(|(name, _)| {
            sweep_order
                .iter()
                .find(|(key, _)| key == name)
                .map_or(usize::MAX, |&(_, pos)| pos)
        });
    }
    Ok(scenario)
}

/// The keys of the `[sweep]` table with the byte offset of their first appearance.
fn sweep_declaration_order(root: &toml::de::DeTable<'_>) -> Vec<(String, usize)> {
    root.iter()
        .find(|(key, _)| key.get_ref() == "sweep")
        .and_then(|(_, value)| value.get_ref().as_table())
        .map(|table| {
            table
                .iter()
                .map(|(key, _)| (key.get_ref().to_string(), key.span().start))
                .collect()
        })
        .unwrap_or_default()
}

/// The key under which the `toml` crate presents a date-time to serde, as a table.
const TOML_DATETIME_KEY: &str = "$__toml_private_datetime";

fn schema_error(src: &str, err: &serde_path_to_error::Error<toml::de::Error>) -> RawError {
    let mut path = format_path(err.path());
    let inner = err.inner();
    let span = inner.span();
    let mut msg = rewrite_message(inner.message());
    // `toml` hands a date-time to serde as a one-key table: say what it really is.
    let span_text = span.clone().and_then(|s| src.get(s)).unwrap_or_default();
    if unknown_key_of(&msg) == Some(TOML_DATETIME_KEY) {
        path = path
            .strip_suffix(TOML_DATETIME_KEY)
            .map(|p| p.trim_end_matches('.').to_owned())
            .unwrap_or(path);
        msg = "a date-time is not allowed here".to_owned();
    } else if msg.ends_with(", found a table")
        && span_text.starts_with(|c: char| c.is_ascii_digit())
    {
        msg.truncate(msg.len() - "a table".len());
        msg.push_str("a date-time");
    }
    if msg == ARRAY_OF_TABLES {
        // The table's header: the path without its array indices.
        let mut header = path.clone();
        while let (Some(a), Some(b)) = (header.find('['), header.find(']')) {
            if b < a {
                break;
            }
            header.replace_range(a..=b, "");
        }
        msg = format!(
            "expected one table `[{header}]`, found an array of tables `[[{header}]]`: write `[{header}]`"
        );
    }
    // A key missing at the root has the whole document as its span: no useful line.
    let line = match span {
        Some(_) if path.is_empty() && msg.starts_with("missing key") => None,
        Some(span) => Some(line_col(src, span.start).0),
        None => None,
    };
    RawError::Schema { path, line, msg }
}

/// `finger[1].contact.curvature`: keys joined by dots, array indices in brackets.
fn format_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Unknown => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push('?');
            }
        }
    }
    out
}

/// Turns serde's messages into the scenario's wording: "unknown key" with a
/// suggestion, "missing key", and "expected X, found Y" in TOML terms.
fn rewrite_message(msg: &str) -> String {
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        // "unknown field `k`, expected one of `a`, `b`" / "expected `a` or `b`" /
        // "expected `a`" / "there are no fields"
        // Split on backticks: the key, the connecting text, then every other part
        // is a valid key.
        let key = rest.split('`').next().unwrap_or_default();
        let valid = rest.split('`').skip(2).step_by(2);
        let mut out = format!("unknown key `{key}`");
        if let Some(s) = suggest(key, valid) {
            out.push_str(&format!(" (did you mean `{s}`?)"));
        }
        return out;
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let key = rest.split('`').next().unwrap_or_default();
        return format!("missing key `{key}`");
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            if let Some(at) = rest.rfind(", expected ") {
                let found = toml_found(&rest[..at]);
                let expected = toml_expected(&rest[at + ", expected ".len()..]);
                return format!("expected {expected}, found {found}");
            }
        }
    }
    msg.to_owned()
}

/// serde's name of an unexpected value, in TOML terms.
fn toml_found(found: &str) -> String {
    match found {
        "sequence" => "an array".to_owned(),
        "map" => "a table".to_owned(),
        _ => match found.strip_prefix("floating point ") {
            Some(v) => format!("float {v}"),
            None => found.to_owned(),
        },
    }
}

/// serde's description of an expected type, in TOML terms.
fn toml_expected(expected: &str) -> String {
    match expected {
        "i64" | "u64" | "i32" | "u32" | "usize" => "an integer".to_owned(),
        "a sequence" => "an array".to_owned(),
        "a map" => "a table".to_owned(),
        _ => expected.to_owned(),
    }
}

/// 1-based line and character column of byte offset `pos` in `src`.
fn line_col(src: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(src.len());
    let before = &src.as_bytes()[..pos];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = match src.get(line_start..pos) {
        Some(text) => text.chars().count() + 1,
        None => pos - line_start + 1,
    };
    (line, column)
}

#[cfg(test)]
mod tests;
