//! The `analyze` report: JSON with the keys of SCENARIO.md, and a text form that reads at a
//! glance (matrix, eigenpairs named as modes, verdict, per-finger table).
//!
//! Values are SI: H in N/m (x, y rows), N (x–ζ, y–ζ) and N·m/rad (ζζ); G in N and N·m.
//! Eigenvectors are unit vectors over `[x, y, ζ]` with the sign rule of [`crate::analysis`].
//! Values that mean nothing at a point's status are `null`.

use crate::analysis::{mode_name, Analysis, FingerOutcome};
use crate::contact::ContactMode;
use crate::geometry::{Mat2, Mat3, Vec2, Vec3};
use crate::scenario::{Scenario, SweepValues};
use crate::status::Status;
use serde::Serialize;
use std::fmt::Write as _;

fn v3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
fn v2(v: &Vec2) -> [f64; 2] {
    [v.x, v.y]
}
fn m3(m: &Mat3) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}
fn m2(m: &Mat2) -> [[f64; 2]; 2] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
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
    /// Force of the object on the finger, Σb (N).
    pub force: [f64; 2],
    /// Its normal and tangential parts.
    pub force_parts: ForceParts,
    /// Joint torques τ.
    pub tau: [f64; 2],
    /// Spring pre-compression q_c = S⁻¹τ.
    pub q_c: [f64; 2],
    /// The joint stiffness S used.
    pub joint_stiffness: [[f64; 2]; 2],
    /// `[sx, sy]` when the stiffness was given at the contact (`{ prismatic = [sx, sy] }`):
    /// then `joint_stiffness` is the S that realises it (Eq. 35 or 49).
    pub prismatic_stiffness: Option<[f64; 2]>,
    /// The finger's wrench G_i.
    #[serde(rename = "G")]
    pub g: [f64; 3],
    /// The finger's stiffness H_i.
    #[serde(rename = "H")]
    pub h: Option<[[f64; 3]; 3]>,
    /// U_αα (Eq. 28), sliding only.
    pub u_alpha_alpha: Option<f64>,
    /// `ok` or the finger's failed check.
    pub status: Status,
    /// Whether the finger passes its own checks.
    pub ok: bool,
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

/// The whole `analyze` report.
#[derive(Clone, Debug, Serialize)]
pub struct AnalyzeReport {
    /// Scenario name.
    pub name: String,
    /// Grid point reported (0 unless `--index N` or `--best` chose another).
    pub index: u64,
    /// The sweep-variable values of that point.
    pub point: serde_json::Map<String, serde_json::Value>,
    /// `ok` or the first failed check.
    pub status: Status,
    /// The stability verdict.
    pub stable: bool,
    /// H of Eq. (62).
    #[serde(rename = "H")]
    pub h: Option<[[f64; 3]; 3]>,
    /// G of Eq. (61).
    #[serde(rename = "G")]
    pub g: [f64; 3],
    /// max |G_k|.
    pub residual: f64,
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
    let t = crate::geometry::perp(normal);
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

/// The sweep-variable values of the point, as JSON.
pub fn point_values(
    scenario: &Scenario,
    vars: &[f64],
) -> serde_json::Map<String, serde_json::Value> {
    let mut map = serde_json::Map::new();
    for (var, &v) in scenario.grid.vars.iter().zip(vars) {
        let value = match &var.values {
            SweepValues::Modes(m) => serde_json::Value::from(m[v as usize].as_str()),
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
        let fingers = a
            .fingers
            .iter()
            .zip(&scenario.fingers)
            .zip(&grasp.fingers)
            .map(|((fo, spec), finger): ((&FingerOutcome, _), _)| {
                let normal = finger.contact_frame(&grasp.object.pose).n;
                FingerReport {
                    name: spec.name.clone(),
                    mode: fo.mode.as_str(),
                    force: v2(&fo.force),
                    force_parts: force_parts(fo.force, normal, fo.mode, finger.contact.friction),
                    tau: v2(&fo.stiffness.tau),
                    q_c: v2(&fo.stiffness.q_c),
                    joint_stiffness: m2(&fo.joint_stiffness),
                    prismatic_stiffness: match finger.stiffness {
                        crate::model::Stiffness::AtContact(sp) => Some(sp),
                        crate::model::Stiffness::Joint(_) => None,
                    },
                    g: v3(&fo.stiffness.g),
                    h: fo.stiffness.h.as_ref().map(m3),
                    u_alpha_alpha: fo.stiffness.u_alpha_alpha,
                    status: fo.stiffness.status,
                    ok: fo.stiffness.status == Status::Ok,
                }
            })
            .collect();
        AnalyzeReport {
            name: scenario.name.clone(),
            index,
            point: point_values(scenario, vars),
            status: a.status,
            stable: a.stable,
            h: a.h.as_ref().map(m3),
            g: v3(&a.g),
            residual: a.residual,
            eigenvalues: a.eigen.map(|e| v3(&e.values)),
            eigenvectors: a.eigen.map(|e| std::array::from_fn(|k| v3(&e.vector(k)))),
            lambda_min: a.lambda_min(),
            weighted_lambda_min: a.weighted_lambda_min,
            force_objective: a.force_objective,
            fingers,
            verify: None,
            detail: None,
            detail_text: None,
        }
    }

    /// The text form.
    pub fn to_text(&self, description: Option<&str>) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "graspopt analyze: {}", self.name);
        if let Some(d) = description {
            let _ = writeln!(s, "  {d}");
        }
        if !self.point.is_empty() {
            let vals: Vec<String> = self
                .point
                .iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            let _ = writeln!(s, "  grid point {}: {}", self.index, vals.join(", "));
        }
        let _ = writeln!(s);
        let verdict = match (&self.eigenvalues, self.stable) {
            (_, true) => "STABLE (all eigenvalues positive)".to_owned(),
            (Some(ev), false) => {
                let scale = ev.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let neg = ev
                    .iter()
                    .filter(|&&l| l <= crate::analysis::ZERO_MODE * scale)
                    .count();
                if self.status == Status::Ok {
                    format!("UNSTABLE ({neg} of 3 eigenvalues not positive)")
                } else {
                    format!("NOT STABLE (status {})", self.status)
                }
            }
            (None, false) => format!("NO VERDICT (status {}: H is undefined)", self.status),
        };
        let _ = writeln!(s, "Verdict: {verdict}");
        let _ = writeln!(s, "Status:  {}", self.status);
        let _ = writeln!(
            s,
            "Equilibrium residual max|G| = {:.3e}   G = [{:.3e}, {:.3e}, {:.3e}]",
            self.residual, self.g[0], self.g[1], self.g[2]
        );
        if let Some(obj) = self.force_objective {
            let _ = writeln!(s, "Force assignment objective = {obj:.6e}");
        }
        if let Some(h) = &self.h {
            let _ = writeln!(
                s,
                "\nGrasp stiffness H (rows/columns x, y, ζ; N/m, N, N·m/rad):"
            );
            let _ = writeln!(s, "{:>6}{:>16}{:>16}{:>16}", "", "x", "y", "ζ");
            for (name, row) in ["x", "y", "ζ"].iter().zip(h) {
                let _ = writeln!(
                    s,
                    "{:>6}{:>16.6e}{:>16.6e}{:>16.6e}",
                    name, row[0], row[1], row[2]
                );
            }
        }
        if let (Some(ev), Some(vecs)) = (&self.eigenvalues, &self.eigenvectors) {
            let _ = writeln!(s, "\nEigenvalues (ascending) and eigenvectors [x, y, ζ]:");
            for k in 0..3 {
                let v = Vec3::new(vecs[k][0], vecs[k][1], vecs[k][2]);
                let sign = if ev[k] > 0.0 {
                    "restoring"
                } else {
                    "gives way"
                };
                let _ = writeln!(
                    s,
                    "  λ{} = {:>14.6e}   [{:>10.6}, {:>10.6}, {:>10.6}]   {:<34} {}",
                    k + 1,
                    ev[k],
                    v.x,
                    v.y,
                    v.z,
                    mode_name(&v),
                    sign
                );
            }
            if let Some(w) = self.weighted_lambda_min {
                let _ = writeln!(s, "  weighted λ_min (D·H·D) = {w:.6e}");
            }
        }
        let _ = writeln!(s, "\nFingers:");
        let _ = writeln!(
            s,
            "  {:<10} {:<8} {:>24} {:>11} {:>11} {:>24} {:>12} {:>11}  check",
            "name",
            "mode",
            "force on finger [N]",
            "normal",
            "tangential",
            "tau",
            "U_αα",
            "friction"
        );
        for f in &self.fingers {
            let uaa = f
                .u_alpha_alpha
                .map_or("-".to_owned(), |u| format!("{u:.5e}"));
            let fu = f
                .force_parts
                .friction_use
                .map_or("-".to_owned(), |u| format!("{:.1}%", 100.0 * u));
            let _ = writeln!(
                s,
                "  {:<10} {:<8} {:>24} {:>11.4e} {:>11.4e} {:>24} {:>12} {:>11}  {}",
                f.name,
                f.mode,
                format!("[{:.4e}, {:.4e}]", f.force[0], f.force[1]),
                f.force_parts.normal,
                f.force_parts.tangential,
                format!("[{:.4e}, {:.4e}]", f.tau[0], f.tau[1]),
                uaa,
                fu,
                f.status
            );
        }
        for f in &self.fingers {
            if let Some(sp) = f.prismatic_stiffness {
                let s_ = f.joint_stiffness;
                let _ = writeln!(
                    s,
                    "  {}: stiffness by design diag[{:.6e}, {:.6e}] N/m at the contact → joint stiffness S = [[{:.6e}, {:.6e}], [{:.6e}, {:.6e}]] (Eq. {})",
                    f.name,
                    sp[0],
                    sp[1],
                    s_[0][0],
                    s_[0][1],
                    s_[1][0],
                    s_[1][1],
                    if f.mode == "sliding" { "35" } else { "49" }
                );
            }
        }
        if let Some(d) = &self.detail_text {
            let _ = writeln!(s, "\n{d}");
        }
        if let Some(v) = &self.verify {
            let _ = writeln!(s, "\nExact-energy check:");
            match (&v.max_rel_diff, &v.error) {
                (Some(d), _) => {
                    let _ = writeln!(s, "  max|H_analytic − H_exact| / max|H_analytic| = {d:.3e}");
                }
                (None, Some(e)) => {
                    let _ = writeln!(s, "  not available: {e}");
                }
                (None, None) => {
                    let _ = writeln!(s, "  not available: H is undefined at this point");
                }
            }
        }
        s
    }
}
