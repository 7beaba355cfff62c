//! The one row definition of every writer ([`fill_row`] through a [`RowSink`]), and the CSV
//! text of it: the header of `docs/scenario.md#csv-columns` and fast row formatting.
//!
//! Rows are formatted in the workers into byte buffers, with the shortest round-trip float
//! formatting of `zmij` (Schubfach-based, several times faster than Ryū) and integers by `itoa`; the header goes through the `csv` crate so that
//! unusual finger names are quoted correctly. An empty field means "undefined at this
//! point" (H and what derives from it where the status makes it meaningless, `u_aa` of a
//! rolling finger; the planning outputs `<name>_q1` … `<name>_kappa_o` that do not exist at an
//! unbuilt point, [`crate::analysis::FingerPlan`]). Values are SI; points and normal angles in Σb.
//!
//! The CSV columns of the derived analyses of [`crate::analysis::detail`] (`[output] detail = true`) are
//! [`detail_columns`] and [`write_detail_fields`].
//!
//! One row format, two writers: [`fill_row`] is the only definition of what each column of
//! [`header`] holds at a point, and it hands the fields to a [`RowSink`]. [`RowWriter`] turns
//! them into CSV text; the Arrow column builder of [`crate::run::columns`] (Parquet and in-memory
//! tables) stores them column-wise. The sinks share the value rules of the contract: a
//! non-finite float is an empty field (a null), and −0.0 is written as 0.

use crate::analysis::detail::GraspDetail;
use crate::analysis::Analysis;
use crate::math::geometry::Vec3;
use crate::mechanics::contact::ContactMode;
use crate::scenario::{ForceMethod, ForceSpec, Scenario};

use crate::scenario::names::{DETAIL_COLUMN, DETAIL_FINGER_COLUMNS};
pub use crate::scenario::names::{FINGER_COLUMNS, GRASP_COLUMNS, ROBUST_COLUMNS};

/// Whether the scenario assigns `max_stability` forces: only then does the CSV have
/// `force_gap` (right after `force_objective`), so that no other scenario's CSV changes.
fn most_stable(scenario: &Scenario) -> bool {
    matches!(
        scenario.forces,
        ForceSpec::Assign {
            method: ForceMethod::MaxStability,
            ..
        }
    )
}

/// The CSV header of a scenario's sweep.
pub fn header(scenario: &Scenario) -> Vec<String> {
    let mut cols = vec!["index".to_owned()];
    cols.extend(scenario.grid.vars.iter().map(|v| v.name.clone()));
    for c in GRASP_COLUMNS {
        cols.push(c.to_owned());
        if c == "weighted_lambda_min" && scenario.robust().is_some() {
            cols.extend(ROBUST_COLUMNS.iter().map(|c| (*c).to_owned()));
        }
    }
    for f in &scenario.fingers {
        let n = f.joint_count();
        // n joints: `tau1 … tau<n>` and `q1 … q<n>` in the places of the two-joint columns.
        for c in FINGER_COLUMNS {
            match c {
                "tau1" | "q1" => {
                    let stem = &c[..c.len() - 1];
                    cols.extend((1..=n).map(|j| format!("{}_{stem}{j}", f.name)));
                }
                "tau2" | "q2" => {}
                c => cols.push(format!("{}_{c}", f.name)),
            }
        }
    }
    if !matches!(scenario.forces, ForceSpec::Given) {
        cols.push("force_objective".to_owned());
    }
    if most_stable(scenario) {
        cols.push("force_gap".to_owned());
    }
    if scenario.detail {
        let names: Vec<&str> = scenario.fingers.iter().map(|f| f.name.as_str()).collect();
        cols.extend(detail_columns(&names));
    }
    cols
}

/// The header as one CSV line (with `rank` first when `rank` is set).
pub fn header_line(scenario: &Scenario, rank: bool) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let mut cols = header(scenario);
    if rank {
        cols.insert(0, "rank".to_owned());
    }
    w.write_record(&cols).expect("writing to memory");
    w.into_inner().expect("writing to memory")
}

/// The fields of a CSV header line as CSV reads them (a finger name with a comma or a quote is
/// quoted in it): what [`header_line`] wrote, read back. Empty for a line that is not CSV.
pub fn header_fields(line: &[u8]) -> csv::StringRecord {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line)
        .records()
        .next()
        .and_then(Result::ok)
        .unwrap_or_default()
}

/// Receives the fields of one row in the order of [`header`], from [`fill_row`]. The kind of
/// call is the column's type: `int` INT64 (`index`), `float`/`opt`/`same_float` DOUBLE, `raw`
/// STRING (status, a string sweep variable's label), `bool` BOOLEAN; `null` is an empty
/// field of a BOOLEAN or STRING column (a missing float is `float(NAN)`).
pub trait RowSink {
    /// An unsigned integer.
    fn int(&mut self, v: u64);
    /// A float: empty (null) when it is not finite, 0 for −0.0.
    fn float(&mut self, v: f64);
    /// The same float as the previous field (a writer may copy instead of formatting again).
    #[inline]
    fn same_float(&mut self, v: f64) {
        self.float(v);
    }
    /// An optional float (`None` is empty).
    #[inline]
    fn opt(&mut self, v: Option<f64>) {
        self.float(v.unwrap_or(f64::NAN));
    }
    /// A string field that needs no quoting (status and mode names).
    fn raw(&mut self, s: &str);
    /// A boolean.
    fn bool(&mut self, b: bool);
    /// An empty field of a BOOLEAN or STRING column.
    fn null(&mut self);
}

/// Appends floats and integers to a row buffer.
pub struct RowWriter<'a> {
    buf: &'a mut Vec<u8>,
    first: bool,
    dtoa: zmij::Buffer,
    itoa: itoa::Buffer,
}

impl<'a> RowWriter<'a> {
    /// Starts a row at the end of `buf`.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        RowWriter {
            buf,
            first: true,
            dtoa: zmij::Buffer::new(),
            itoa: itoa::Buffer::new(),
        }
    }

    #[inline]
    fn sep(&mut self) {
        if !self.first {
            self.buf.push(b',');
        }
        self.first = false;
    }

    /// A float, or an empty field when it is not finite; −0.0 is written as 0.
    #[inline]
    pub fn float(&mut self, v: f64) {
        self.sep();
        if v == 0.0 {
            // Exact zeros are common (forces along an axis, a symmetric H); skip the formatter.
            // Negative zero is written as 0 (the contract: no −0 in any table).
            self.buf.extend_from_slice(b"0.0");
        } else if v.is_finite() {
            self.buf
                .extend_from_slice(self.dtoa.format_finite(v).as_bytes());
        }
    }

    /// The same field again: copies the bytes of the last field instead of reformatting.
    #[inline]
    pub fn repeat_last(&mut self) {
        let start = self
            .buf
            .iter()
            .rposition(|&b| b == b',')
            .map_or(0, |i| i + 1);
        let end = self.buf.len();
        self.sep();
        self.buf.extend_from_within(start..end);
    }

    /// An optional float.
    #[inline]
    pub fn opt(&mut self, v: Option<f64>) {
        self.float(v.unwrap_or(f64::NAN));
    }

    /// An unsigned integer.
    #[inline]
    pub fn int(&mut self, v: u64) {
        self.sep();
        self.buf.extend_from_slice(self.itoa.format(v).as_bytes());
    }

    /// A field that needs no quoting.
    #[inline]
    pub fn raw(&mut self, s: &str) {
        self.sep();
        self.buf.extend_from_slice(s.as_bytes());
    }

    /// A boolean as `true`/`false`.
    #[inline]
    pub fn bool(&mut self, b: bool) {
        self.raw(if b { "true" } else { "false" });
    }

    /// Ends the row.
    #[inline]
    pub fn end(self) {
        self.buf.push(b'\n');
    }
}

impl RowSink for RowWriter<'_> {
    #[inline]
    fn int(&mut self, v: u64) {
        RowWriter::int(self, v);
    }
    #[inline]
    fn float(&mut self, v: f64) {
        RowWriter::float(self, v);
    }
    #[inline]
    fn same_float(&mut self, _v: f64) {
        self.repeat_last();
    }
    #[inline]
    fn raw(&mut self, s: &str) {
        RowWriter::raw(self, s);
    }
    #[inline]
    fn bool(&mut self, b: bool) {
        RowWriter::bool(self, b);
    }
    #[inline]
    fn null(&mut self) {
        self.raw("");
    }
}

/// Formats the row of grid point `index` into `buf` (columns of [`header`]).
/// `detail` is the point's derived analyses when the scenario asks for them.
pub fn write_row(
    buf: &mut Vec<u8>,
    scenario: &Scenario,
    index: u64,
    vars: &[f64],
    a: &Analysis,
    detail: Option<&GraspDetail>,
) {
    let mut w = RowWriter::new(buf);
    fill_row(&mut w, scenario, index, vars, a, detail);
    w.end();
}

/// The fields of grid point `index` (the columns of [`header`], in order) handed to `w`: the
/// one definition of the row that the CSV and the Arrow writers follow.
pub fn fill_row<S: RowSink>(
    w: &mut S,
    scenario: &Scenario,
    index: u64,
    vars: &[f64],
    a: &Analysis,
    detail: Option<&GraspDetail>,
) {
    w.int(index);
    for (var, &v) in scenario.grid.vars.iter().zip(vars) {
        match var.values.label(v as u64) {
            Some(label) => w.raw(label),
            _ => w.float(v),
        }
    }
    w.raw(a.status.as_str());
    w.bool(a.stable);
    match &a.eigen {
        Some(e) => {
            w.float(e.values[0]);
            w.same_float(e.values[0]); // lambda_1 = lambda_min
            w.float(e.values[1]);
            w.float(e.values[2]);
        }
        None => (0..4).for_each(|_| w.float(f64::NAN)),
    }
    w.opt(a.weighted_lambda_min);
    if scenario.robust().is_some() {
        // −∞ (a perturbation that is not `ok`) is an empty field, as every non-finite float.
        match &a.robust {
            Some(r) => {
                w.float(r.objective);
                w.float(r.ok_fraction);
            }
            None => (0..2).for_each(|_| w.float(f64::NAN)),
        }
    }
    match &a.eigen {
        Some(e) => (0..3).for_each(|i| w.float(e.vectors[(i, 0)])),
        None => (0..3).for_each(|_| w.float(f64::NAN)),
    }
    match &a.h {
        Some(h) => {
            for (i, j) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)] {
                w.float(h[(i, j)]);
            }
        }
        None => (0..6).for_each(|_| w.float(f64::NAN)),
    }
    w.opt(a.residual_computed());
    w.opt(a.modal_lambda_min);
    w.opt(a.natural_freq_min);
    for (k, spec) in scenario.fingers.iter().enumerate() {
        write_finger(w, a, k, spec.joint_count());
    }
    if !matches!(scenario.forces, ForceSpec::Given) {
        w.opt(a.force_objective);
    }
    if most_stable(scenario) {
        w.opt(a.force_gap);
    }
    if scenario.detail {
        write_detail_fields(w, detail, scenario.fingers.len());
    }
}

/// The per-finger fields of finger `k` of `n` joints (columns of [`header`]); empty where
/// they do not exist at this point.
fn write_finger<S: RowSink>(w: &mut S, a: &Analysis, k: usize, n: usize) {
    match a.fingers().get(k) {
        Some(f) => {
            w.float(f.force.x);
            w.float(f.force.y);
            f.stiffness.tau.iter().for_each(|&t| w.float(t));
            match f.mode {
                ContactMode::Sliding => w.opt(f.stiffness.u_alpha_alpha),
                ContactMode::Rolling => w.float(f64::NAN),
            }
            w.bool(f.stiffness.status == crate::model::status::Status::Ok);
        }
        None => {
            (0..n + 3).for_each(|_| w.float(f64::NAN));
            w.null();
        }
    }
    // The planning outputs: empty where they do not exist at this point.
    match a.plan().get(k) {
        Some(p) => {
            match p.q() {
                Some(q) => q.iter().for_each(|&v| w.float(v)),
                None => (0..n).for_each(|_| w.float(f64::NAN)),
            }
            w.float(p.point.x);
            w.float(p.point.y);
            w.opt(p.normal);
            w.opt(p.kappa_o);
        }
        None => (0..n + 4).for_each(|_| w.float(f64::NAN)),
    }
}

/// The CSV columns of `[output] detail = true`: per finger `<name>_Q_x`, `<name>_Q_y`,
/// `<name>_Q_zeta` (the finger's Q of Eq. 37 or 53), then `curvature_sensitivity_min_eig`.
pub fn detail_columns(finger_names: &[&str]) -> Vec<String> {
    let mut cols: Vec<String> = finger_names
        .iter()
        .flat_map(|n| DETAIL_FINGER_COLUMNS.map(|c| format!("{n}_{c}")))
        .collect();
    cols.push(DETAIL_COLUMN.to_owned());
    cols
}

/// Writes the fields of [`detail_columns`] for `n_fingers` fingers; empty where `detail` is
/// `None` (H undefined) or lacks a finger.
pub fn write_detail_fields<S: RowSink>(w: &mut S, detail: Option<&GraspDetail>, n_fingers: usize) {
    for k in 0..n_fingers {
        let q = detail
            .and_then(|d| d.fingers.get(k))
            .map_or(Vec3::repeat(f64::NAN), |f| f.q);
        q.iter().for_each(|&v| w.float(v));
    }
    w.opt(detail.map(|d| d.curvature_sensitivity_min_eig));
}
