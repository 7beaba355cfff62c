//! The `analyze` report: JSON with the keys of `docs/scenario.md#json-keys-of-analyze`, and a text
//! form that reads at a glance (matrix, eigenpairs named as modes, verdict, per-finger table).
//!
//! Values are SI: H in N/m (x, y rows), N (x–ζ, y–ζ) and N·m/rad (ζζ); G in N and N·m.
//! Eigenvectors are unit vectors over `[x, y, ζ]` with the sign rule of [`crate::analysis`].
//! Values that mean nothing at a point's status are `null`.
//!
//! This file holds the JSON schema ([`AnalyzeReport`] and its parts) and the number forms the
//! texts share; `text.rs` renders the text form ([`AnalyzeReport::to_text`]), `analyze.rs`
//! builds a report from a grid point (with the exact-energy check of `--verify`). The forms of
//! the derived analyses of [`crate::analysis::detail`] (`--detail`) are [`detail_json`] and
//! [`detail_text`]; [`mode_name`] names an eigenvector in words.

use crate::analysis::{Analysis, FingerOutcome};
use crate::math::geometry::{Mat3, Vec2, Vec3};
use crate::mechanics::contact::ContactMode;
use crate::model::status::Status;
use crate::scenario::Scenario;
use serde::Serialize;

fn v3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
fn v2(v: &Vec2) -> [f64; 2] {
    [v.x, v.y]
}
fn m3(m: &Mat3) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// JSON `robust` of `analyze` (see [`crate::run::robust`]).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RobustReport {
    /// `robust_objective`; null where it is −∞ (it takes a perturbation that is not `ok`).
    pub objective: Option<f64>,
    /// `robust_ok_fraction`.
    pub ok_fraction: f64,
    /// The perturbation of the smallest objective value.
    pub worst: RobustWorst,
    /// The line of the text form (text only).
    #[serde(skip)]
    pub text: String,
}

/// JSON `robust.worst`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RobustWorst {
    /// Its j (0 is the nominal point; the first on a tie).
    pub perturbation: usize,
    /// The varied variables' values there, by name.
    pub values: serde_json::Map<String, serde_json::Value>,
    /// Its status.
    pub status: Status,
}

/// How `[select] robust` measures a point, in words: "worst of 33 within s1 ± 0.002, s2 ±
/// 0.002" or "quantile 0.1 of 33 within …" (`None` without `robust`). `analyze`'s robust line
/// and the sweep summary's best-list heading say it so.
pub fn robust_measure_words(scenario: &Scenario) -> Option<String> {
    let spec = scenario.robust()?;
    let n = spec.samples + 1;
    let how = match spec.measure {
        crate::scenario::Measure::Worst => format!("worst of {n}"),
        crate::scenario::Measure::Quantile(q) => format!("quantile {} of {n}", text_number(q)),
    };
    let within: Vec<String> = spec
        .vary
        .iter()
        .map(|v| {
            format!(
                "{} ± {}",
                scenario.grid.vars[v.var].name,
                text_number(v.tolerance)
            )
        })
        .collect();
    Some(format!("{how} within {}", within.join(", ")))
}

impl RobustReport {
    /// The report of the robust outcome `r` of the point with variable values `vars`.
    pub fn new(
        scenario: &Scenario,
        vars: &[f64],
        r: &crate::run::robust::RobustOutcome,
    ) -> Option<Self> {
        let spec = scenario.robust()?;
        let mut moved = vars.to_vec();
        crate::run::robust::perturbed(spec, vars, r.worst, &mut moved);
        let names = |k: usize| scenario.grid.vars[k].name.clone();
        let values: serde_json::Map<String, serde_json::Value> = spec
            .vary
            .iter()
            .map(|v| (names(v.var), serde_json::json!(moved[v.var])))
            .collect();
        let n = spec.samples + 1;
        let value = if r.objective.is_finite() {
            format!("{:.6e}", r.objective)
        } else {
            "−∞ (a perturbation that is not ok)".to_owned()
        };
        let at: Vec<String> = spec
            .vary
            .iter()
            .map(|v| format!("{} = {}", names(v.var), text_number(moved[v.var])))
            .collect();
        let text = format!(
            "robust ({}): {} = {value}, stable at {}/{n}, worst at perturbation {}: {}, status {}",
            robust_measure_words(scenario).unwrap_or_default(),
            scenario.objective().label(),
            r.ok_stable,
            r.worst,
            at.join(", "),
            r.worst_status.as_str(),
        );
        Some(RobustReport {
            objective: r.objective.is_finite().then_some(r.objective),
            ok_fraction: r.ok_fraction,
            worst: RobustWorst {
                perturbation: r.worst,
                values,
                status: r.worst_status,
            },
            text,
        })
    }
}

/// The normal/tangential split of a contact force and its friction use.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ForceParts {
    /// Normal push `λ = f·n` (N), n the object's outward normal.
    pub normal: f64,
    /// Tangential part `f·t` of the force on the finger (N), `t = Ω n`.
    pub tangential: f64,
    /// `|γ|/(μ λ)` for a rolling contact with friction (1 at the cone's edge); null otherwise.
    pub friction_use: Option<f64>,
}

/// One finger in the JSON report.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FingerReport {
    /// Finger name.
    pub name: String,
    /// `sliding` or `rolling`.
    pub mode: &'static str,
    /// Force of the object on the finger, Σb (N). This and the analysis' other values
    /// below are null where the analysis did not run (`corner`, `unreachable`, an
    /// inverse-kinematics `singular`, a force-assignment failure): the finger is then listed
    /// with its location only (`q`, `base`, `contact`).
    pub force: Option<[f64; 2]>,
    /// Its normal and tangential parts.
    pub force_parts: Option<ForceParts>,
    /// `true` for a locator (absent otherwise, so other reports are unchanged).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub locator: bool,
    /// The number of joints n (a locator: its two springs).
    pub n_joints: usize,
    /// Joint torques τ (n entries).
    pub tau: Option<Vec<f64>>,
    /// Spring pre-compression q_c = S⁻¹τ (n entries).
    pub q_c: Option<Vec<f64>>,
    /// The spring rest position q̄ = q − q_c (n entries); null where the joint values are not
    /// known.
    pub q_rest: Option<Vec<f64>>,
    /// Internal degrees of freedom: n − 2 rolling, n − 1 sliding.
    pub internal_dof: usize,
    /// Whether they form a strict constrained minimum (for n = 2: true rolling, U_αα > 0
    /// sliding); null where the checks before it (`singular`, `invalid_curvature`) failed or
    /// the analysis did not run.
    pub internal_stable: Option<bool>,
    /// The joint stiffness S used (n×n).
    pub joint_stiffness: Option<Vec<Vec<f64>>>,
    /// `[sx, sy]` when the stiffness was given at the contact (`{ prismatic = [sx, sy] }`):
    /// then `joint_stiffness` is the S that realises it (Eq. 35 or 49).
    pub prismatic_stiffness: Option<[f64; 2]>,
    /// The finger's wrench G_i.
    #[serde(rename = "G")]
    pub g: Option<[f64; 3]>,
    /// The finger's stiffness H_i.
    #[serde(rename = "H")]
    pub h: Option<[[f64; 3]; 3]>,
    /// U_αα (Eq. 28), sliding only.
    pub u_alpha_alpha: Option<f64>,
    /// `ok` or the finger's failed check.
    pub status: Option<Status>,
    /// Whether the finger passes its own checks; null where it was not analysed (the CSV's
    /// `<name>_ok` is empty there).
    pub ok: Option<bool>,
    /// The joint values used (given or solved, n entries); null where they were not solved.
    pub q: Option<Vec<f64>>,
    /// `[x, y, angle]` of the finger base used, Σb (for a `joints` chain the frame before
    /// joint 1's offset); null where it cannot be placed.
    pub base: Option<[f64; 3]>,
    /// The contact in Σb.
    pub contact: Option<ContactReport>,
    /// At `unreachable`, for a finger whose inverse kinematics cannot reach its target: the
    /// distance the chain must span and the interval it can span ([`crate::mechanics::ik::Reach`]);
    /// null elsewhere.
    pub reach: Option<crate::mechanics::ik::Reach>,
}

/// A finger's contact location in the JSON report, Σb.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ContactReport {
    /// The contact point (m).
    pub point: [f64; 2],
    /// The outward object normal's angle, in (−π, π]; null at a corner.
    pub normal: Option<f64>,
    /// The object curvature κo there (1/m); null at a corner.
    pub curvature: Option<f64>,
}

/// The `--verify` result.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct VerifyReport {
    /// `max|H_analytic − H_exact| / max|H_analytic|`.
    pub max_rel_diff: Option<f64>,
    /// The exact-energy H.
    #[serde(rename = "H_exact")]
    pub h_exact: Option<[[f64; 3]; 3]>,
    /// The exact-energy G.
    #[serde(rename = "G_exact")]
    pub g_exact: Option<[f64; 3]>,
    /// Why the exact route could not run, if it could not.
    pub error: Option<String>,
}

/// The modes of `H v = μ M v` ([`crate::analysis::modal::modal`]).
#[derive(Clone, Debug, Serialize)]
pub struct ModalReport {
    /// μ₁ ≤ μ₂ ≤ μ₃ (1/s²).
    pub lambdas: [f64; 3],
    /// Mode shapes over `[x, y, ζ]`, same order, M-normalised (`vᵀ M v = 1`), the
    /// largest-magnitude component positive.
    pub vectors: [[f64; 3]; 3],
    /// `√μ/(2π)` (Hz) per mode, null where `μ ≤ 1e-9·max|μ|`.
    pub natural_freqs: [Option<f64>; 3],
    /// Each mode's name by where its kinetic energy goes ([`crate::analysis::modal::mode_name`]).
    pub names: [String; 3],
}

impl ModalReport {
    /// The report of the modes `m` of the mass matrix `mass`.
    pub fn new(
        m: &crate::analysis::modal::Modal,
        mass: &crate::analysis::modal::MassMatrix,
    ) -> Self {
        ModalReport {
            lambdas: v3(&m.lambdas),
            vectors: std::array::from_fn(|k| v3(&m.vector(k))),
            natural_freqs: m.natural_freqs,
            names: std::array::from_fn(|k| crate::analysis::modal::mode_name(&m.vector(k), mass)),
        }
    }
}

/// The whole `analyze` report.
#[derive(Clone, Debug, Serialize)]
pub struct AnalyzeReport {
    /// Scenario name.
    pub name: String,
    /// Grid point reported (0 unless `--index N`, `--best` or `--rank` chose another; with
    /// `--rank`, the grid point refinement started from); null under `--set`.
    pub index: Option<u64>,
    /// How the text names the point (`grid point 12`, `best-list rank 2 (…)`, …).
    #[serde(skip)]
    pub place: String,
    /// The sweep-variable values of that point.
    pub point: serde_json::Map<String, serde_json::Value>,
    /// `ok` or the first failed check.
    pub status: Status,
    /// Why the status is `invalid_input` (the field and the rule, or the output that is not
    /// finite); only at such a point (set by the caller from
    /// [`PointEvaluator::invalid_reason`](crate::run::point::PointEvaluator::invalid_reason)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The stability verdict.
    pub stable: bool,
    /// H of Eq. (62).
    #[serde(rename = "H")]
    pub h: Option<[[f64; 3]; 3]>,
    /// G of Eq. (61); null where no grasp is built ([`Analysis::residual_computed`]).
    #[serde(rename = "G")]
    pub g: Option<[f64; 3]>,
    /// max |G_k|; null with `G`.
    pub residual: Option<f64>,
    /// Eigenvalues, ascending.
    pub eigenvalues: Option<[f64; 3]>,
    /// Unit eigenvectors, same order.
    pub eigenvectors: Option<[[f64; 3]; 3]>,
    /// The smallest eigenvalue.
    pub lambda_min: Option<f64>,
    /// The smallest eigenvalue of D·H·D.
    pub weighted_lambda_min: Option<f64>,
    /// Optimal value of the force assignment, when forces were assigned.
    pub force_objective: Option<f64>,
    /// `max_stability`: certified upper bound minus `force_objective`, null where no bound is
    /// certified.
    pub force_gap: Option<f64>,
    /// `max_stability`: `"global"` or `"local"` optimum (text only).
    #[serde(skip)]
    pub force_optimum: Option<crate::analysis::ForceOptimum>,
    /// The `[select]` objective's name in messages (text only).
    #[serde(skip)]
    pub objective_label: &'static str,
    /// `[select] robust`: the measure over the perturbations (only with it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustReport>,
    /// The smallest μ of `H v = μ M v` (1/s²), where H and the mass matrix exist.
    pub modal_lambda_min: Option<f64>,
    /// The lowest natural frequency (Hz), null where `μ₁ ≤ 1e-9·max|μ|`.
    pub natural_freq_min: Option<f64>,
    /// The modes of `H v = μ M v`, where H and the mass matrix exist.
    pub modal: Option<ModalReport>,
    /// The mass, centre of gravity and inertia the analysis used, with the outline's area,
    /// perimeter and centroid: wherever a shape is given (not at `invalid_input`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<crate::present::outline_report::ObjectReport>,
    /// Per-finger results.
    pub fingers: Vec<FingerReport>,
    /// The exact-energy check, with `--verify`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verify: Option<VerifyReport>,
    /// The derived analyses, with `--detail`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<serde_json::Value>,
    /// The derived analyses as text, with `--detail`.
    #[serde(skip)]
    pub detail_text: Option<String>,
}

/// The normal/tangential parts of a finger force.
pub fn force_parts(
    force: Vec2,
    normal: Vec2,
    mode: ContactMode,
    friction: Option<f64>,
) -> ForceParts {
    let t = crate::math::geometry::perp(normal);
    let (fn_, ft) = (force.dot(&normal), force.dot(&t));
    let friction_use = match (mode, friction) {
        (ContactMode::Rolling, Some(mu)) if mu * fn_ > 0.0 => Some(ft.abs() / (mu * fn_)),
        (ContactMode::Rolling, Some(_)) if ft == 0.0 => Some(0.0),
        _ => None,
    };
    ForceParts {
        normal: fn_,
        tangential: ft,
        friction_use,
    }
}

/// `[a, b, …]` with each entry formatted by `fmt`.
fn list(v: &[f64], fmt: impl Fn(f64) -> String) -> String {
    let items: Vec<String> = v.iter().map(|&x| fmt(x)).collect();
    format!("[{}]", items.join(", "))
}

/// A number for text output with at most 12 significant digits, in its shortest form
/// (`0.97`, not `0.9700000000000001`; `1.5e-7`; CSV, Parquet and JSON keep every digit).
pub fn text_number(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{}", if v == 0.0 { 0.0 } else { v });
    }
    // Rounded to 12 significant digits, then written in the shortest form that reads back as
    // that rounded value.
    let rounded: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    crate::scenario::Shortest(rounded).to_string()
}

/// A sweep-variable value of [`point_values`] for text output: a number by [`text_number`], a
/// string (a mode or a branch) as it is written in the JSON.
pub fn text_value(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(x) => text_number(x),
        None => v.to_string(),
    }
}

/// The reach of a two-joint finger with a fixed base whose inverse kinematics cannot reach its
/// target at this point (`None` when it can, or where the joint values are given).
fn unreachable_reach(
    spec: &crate::scenario::FingerSpec,
    finger: &crate::model::Finger,
    scenario: &Scenario,
    vars: &[f64],
    object: &crate::math::geometry::Pose,
) -> Option<crate::mechanics::ik::Reach> {
    let branch = spec.branch_at(&scenario.grid, vars)?;
    let Some(crate::model::BasePlacement::Fixed(base)) = finger.base() else {
        return None;
    };
    let contact = finger.contact_frame(object);
    let target = contact.p + finger.tip_radius * contact.n;
    let ik = crate::mechanics::ik::Ik::new(finger.chain()?)?;
    match ik.solve(&base, target, branch) {
        crate::mechanics::ik::IkOutcome::Unreachable => ik.reach(&base, target),
        _ => None,
    }
}

/// The sweep-variable values of the point, as JSON.
pub fn point_values(
    scenario: &Scenario,
    vars: &[f64],
) -> serde_json::Map<String, serde_json::Value> {
    let mut map = serde_json::Map::new();
    for (var, &v) in scenario.grid.vars.iter().zip(vars) {
        let value = match var.values.label(v as u64) {
            Some(label) => serde_json::Value::from(label),
            _ => serde_json::Value::from(v),
        };
        map.insert(var.name.clone(), value);
    }
    map
}

impl AnalyzeReport {
    /// Builds the report of grid point `index` from its analysis.
    pub fn new(
        scenario: &Scenario,
        index: u64,
        vars: &[f64],
        grasp: &crate::model::Grasp,
        a: &Analysis,
    ) -> Self {
        // Every finger, as the table has every finger's columns: at an unbuilt point only the
        // location exists, at `invalid_input` neither (their values are null).
        let fingers = scenario
            .fingers
            .iter()
            .zip(&grasp.fingers)
            .enumerate()
            .map(|(k, (spec, finger))| {
                let fo: Option<&FingerOutcome> = a.fingers().get(k);
                let normal = finger.contact_frame(&grasp.object.pose).n;
                let plan = a.plan().get(k);
                let n_joints = spec.joint_count();
                let tau = fo.map(|fo| fo.stiffness.tau.clone());
                let q_c = fo.map(|fo| fo.stiffness.q_c.clone());
                let q: Option<Vec<f64>> = plan.and_then(|p| p.q()).map(<[f64]>::to_vec);
                // The S the analysis used: null where it did not run.
                let joint_stiffness = fo.map(|fo| {
                    let s = &fo.joint_stiffness;
                    (0..s.nrows())
                        .map(|r| (0..s.ncols()).map(|c| s[(r, c)]).collect())
                        .collect()
                });
                let mode = fo.map_or(finger.contact.mode, |fo| fo.mode);
                let internal_dof = n_joints - if mode == ContactMode::Sliding { 1 } else { 2 };
                let internal_stable = fo.and_then(|fo| fo.stiffness.internal_stable);
                FingerReport {
                    name: spec.name.clone(),
                    mode: mode.as_str(),
                    force: fo.map(|fo| v2(&fo.force)),
                    force_parts: fo
                        .map(|fo| force_parts(fo.force, normal, fo.mode, finger.contact.friction)),
                    locator: finger.is_locator(),
                    n_joints,
                    q_rest: q
                        .as_ref()
                        .zip(q_c.as_ref())
                        .map(|(q, q_c)| q.iter().zip(q_c).map(|(q, c)| q - c).collect()),
                    tau,
                    q_c,
                    internal_dof,
                    internal_stable,
                    joint_stiffness,
                    prismatic_stiffness: match finger.stiffness {
                        crate::model::Stiffness::AtContact(sp) => Some(sp),
                        crate::model::Stiffness::Joint(_) => None,
                    },
                    g: fo.map(|fo| v3(&fo.stiffness.g)),
                    h: fo.and_then(|fo| fo.stiffness.h.as_ref().map(m3)),
                    u_alpha_alpha: fo.and_then(|fo| fo.stiffness.u_alpha_alpha),
                    status: fo.map(|fo| fo.stiffness.status),
                    ok: fo.map(|fo| fo.stiffness.status == Status::Ok),
                    q,
                    base: plan.and_then(|p| p.base),
                    contact: plan.map(|p| ContactReport {
                        point: v2(&p.point),
                        normal: p.normal,
                        curvature: p.kappa_o,
                    }),
                    reach: if a.status == Status::Unreachable && n_joints == 2 {
                        unreachable_reach(spec, finger, scenario, vars, &grasp.object.pose)
                    } else {
                        None
                    },
                }
            })
            .collect();
        let built = a.residual_computed().is_some();
        // The point's outline (its own where a shape value is swept).
        let outline = scenario
            .object
            .shape
            .as_ref()
            .and_then(|shape| shape.outline_at(vars).ok());
        AnalyzeReport {
            name: scenario.name.clone(),
            index: Some(index),
            place: format!("grid point {index}"),
            point: point_values(scenario, vars),
            status: a.status,
            reason: None,
            stable: a.stable,
            h: a.h.as_ref().map(m3),
            g: built.then(|| v3(&a.g)),
            residual: built.then_some(a.residual),
            eigenvalues: a.eigen.map(|e| v3(&e.values)),
            eigenvectors: a.eigen.map(|e| std::array::from_fn(|k| v3(&e.vector(k)))),
            lambda_min: a.lambda_min(),
            weighted_lambda_min: a.weighted_lambda_min,
            force_objective: a.force_objective,
            force_gap: a.force_gap,
            force_optimum: a.force_optimum,
            objective_label: scenario.objective().label(),
            robust: a
                .robust
                .as_ref()
                .and_then(|r| RobustReport::new(scenario, vars, r)),
            modal_lambda_min: a.modal_lambda_min,
            natural_freq_min: a.natural_freq_min,
            modal: match (
                &a.h,
                scenario.mass_matrix(&grasp.object, outline.as_deref(), vars),
            ) {
                (Some(h), Some(mass)) => Some(ModalReport::new(
                    &crate::analysis::modal::modal(h, &mass),
                    &mass,
                )),
                _ => None,
            },
            object: outline
                .filter(|_| a.status != Status::InvalidInput)
                .map(|o| {
                    crate::present::outline_report::ObjectReport::new(
                        scenario,
                        &grasp.object,
                        &o,
                        vars,
                    )
                }),
            fingers,
            verify: None,
            detail: None,
            detail_text: None,
        }
    }
}

/// A plain-words name of a displacement direction, e.g. "mainly y translation".
pub fn mode_name(v: &Vec3) -> String {
    const AXES: [&str; 3] = ["x translation", "y translation", "rotation"];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let (first, second) = (order[0], order[1]);
    let share = v[first] * v[first] / v.norm_squared();
    if share >= 1.0 - 1e-12 {
        format!("pure {}", AXES[first])
    } else if share >= 0.5 {
        format!("mainly {}", AXES[first])
    } else {
        format!("mixed {} and {}", AXES[first], AXES[second])
    }
}

pub use detail_render::{detail_json, detail_text};

mod analyze;
mod detail_render;
mod text;

pub use analyze::{analyze_point, analyze_report, ReportPoint};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_names() {
        assert_eq!(mode_name(&Vec3::new(0.0, 1.0, 0.0)), "pure y translation");
        assert_eq!(
            mode_name(&Vec3::new(0.9999, 0.0, 0.0012)),
            "mainly x translation"
        );
        assert_eq!(mode_name(&Vec3::new(0.6, 0.0, 0.8)), "mainly rotation");
        assert_eq!(
            mode_name(&Vec3::new(0.6, 0.56, 0.57)),
            "mixed x translation and rotation"
        );
    }
}
