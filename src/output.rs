//! CSV output: the header of `docs/scenario.md#csv-columns` and fast row formatting, plus the
//! progress bar.
//!
//! Rows are formatted in the workers into byte buffers, with the shortest round-trip float
//! formatting of `zmij` (Schubfach-based, several times faster than Ryū) and integers by `itoa`; the header goes through the `csv` crate so that
//! unusual finger names are quoted correctly. An empty field means "undefined at this
//! point" (H and what derives from it where the status makes it meaningless, `u_aa` of a
//! rolling finger; the planning outputs `<name>_q1` … `<name>_kappa_o` that do not exist at an
//! unbuilt point, [`super::analysis::FingerPlan`]). Values are SI; points and normal angles in Σb.
//!
//! The CSV columns of the derived analyses of [`super::detail`] (`[output] detail = true`) are
//! [`detail_columns`] and [`write_detail_fields`].

use crate::analysis::Analysis;
use crate::contact::ContactMode;
use crate::detail::GraspDetail;
use crate::geometry::Vec3;
use crate::scenario::{ForceMethod, ForceSpec, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// The fixed columns after `index` and the sweep variables.
pub const GRASP_COLUMNS: [&str; 19] = [
    "status",
    "stable",
    "lambda_min",
    "lambda_1",
    "lambda_2",
    "lambda_3",
    "weighted_lambda_min",
    "v_min_x",
    "v_min_y",
    "v_min_zeta",
    "h_xx",
    "h_xy",
    "h_xzeta",
    "h_yy",
    "h_yzeta",
    "h_zetazeta",
    "residual",
    "modal_lambda_min",
    "natural_freq_min",
];

/// Per-finger column suffixes of a two-joint finger (a finger of n joints has `tau1 … tau<n>`
/// and `q1 … q<n>` in the places of `tau1, tau2` and `q1, q2`).
pub const FINGER_COLUMNS: [&str; 12] = [
    "fx", "fy", "tau1", "tau2", "u_aa", "ok", "q1", "q2", "px", "py", "normal", "kappa_o",
];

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
    cols.extend(GRASP_COLUMNS.iter().map(|c| (*c).to_owned()));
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

    /// A float, or an empty field when it is not finite.
    #[inline]
    pub fn float(&mut self, v: f64) {
        self.sep();
        if v == 0.0 {
            // Exact zeros are common (forces along an axis, a symmetric H); skip the formatter.
            self.buf.extend_from_slice(if v.is_sign_negative() {
                b"-0.0"
            } else {
                b"0.0"
            });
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
            w.repeat_last(); // lambda_1 = lambda_min
            w.float(e.values[1]);
            w.float(e.values[2]);
        }
        None => (0..4).for_each(|_| w.float(f64::NAN)),
    }
    w.opt(a.weighted_lambda_min);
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
    w.float(a.residual);
    w.opt(a.modal_lambda_min);
    w.opt(a.natural_freq_min);
    for (k, spec) in scenario.fingers.iter().enumerate() {
        write_finger(&mut w, a, k, spec.joint_count());
    }
    if !matches!(scenario.forces, ForceSpec::Given) {
        w.opt(a.force_objective);
    }
    if most_stable(scenario) {
        w.opt(a.force_gap);
    }
    if scenario.detail {
        write_detail_fields(&mut w, detail, scenario.fingers.len());
    }
    w.end();
}

/// The per-finger fields of finger `k` of `n` joints (columns of [`header`]); empty where
/// they do not exist at this point.
fn write_finger(w: &mut RowWriter<'_>, a: &Analysis, k: usize, n: usize) {
    match a.fingers().get(k) {
        Some(f) => {
            w.float(f.force.x);
            w.float(f.force.y);
            f.stiffness.tau.iter().for_each(|&t| w.float(t));
            match f.mode {
                ContactMode::Sliding => w.opt(f.stiffness.u_alpha_alpha),
                ContactMode::Rolling => w.float(f64::NAN),
            }
            w.bool(f.stiffness.status == crate::status::Status::Ok);
        }
        None => {
            (0..n + 3).for_each(|_| w.float(f64::NAN));
            w.raw("");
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

/// A progress bar on stderr: points done and total, rate and ETA. Hidden when `quiet` or
/// when stderr is not a terminal.
pub fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} points  {per_sec}  ETA {eta}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// The CSV columns of `[output] detail = true`: per finger `<name>_Q_x`, `<name>_Q_y`,
/// `<name>_Q_zeta` (the finger's Q of Eq. 37 or 53), then `curvature_sensitivity_min_eig`.
pub fn detail_columns(finger_names: &[&str]) -> Vec<String> {
    let mut cols: Vec<String> = finger_names
        .iter()
        .flat_map(|n| ["Q_x", "Q_y", "Q_zeta"].map(|c| format!("{n}_{c}")))
        .collect();
    cols.push("curvature_sensitivity_min_eig".to_owned());
    cols
}

/// Writes the fields of [`detail_columns`] for `n_fingers` fingers; empty where `detail` is
/// `None` (H undefined) or lacks a finger.
pub fn write_detail_fields(w: &mut RowWriter<'_>, detail: Option<&GraspDetail>, n_fingers: usize) {
    for k in 0..n_fingers {
        let q = detail
            .and_then(|d| d.fingers.get(k))
            .map_or(Vec3::repeat(f64::NAN), |f| f.q);
        q.iter().for_each(|&v| w.float(v));
    }
    w.opt(detail.map(|d| d.curvature_sensitivity_min_eig));
}
