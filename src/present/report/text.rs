//! The text form of the `analyze` report: what a person reads at a glance, in the order
//! name and point, verdict and status, equilibrium and forces, H with its eigenpairs named as
//! modes (and the natural modes), the per-finger table, the object block, the derived analyses
//! and the exact-energy check. Units as in the JSON ([`super`]).

use super::{list, mode_name, text_value, AnalyzeReport};
use crate::math::geometry::Vec3;
use crate::model::status::Status;
use std::fmt::Write as _;

impl AnalyzeReport {
    /// The text form.
    pub fn to_text(&self, description: Option<&str>) -> String {
        let mut s = String::new();
        self.head_text(&mut s, description);
        self.stiffness_text(&mut s);
        self.fingers_text(&mut s);
        self.tail_text(&mut s);
        s
    }

    /// The name, the point, the verdict, the status and the equilibrium and force lines.
    fn head_text(&self, s: &mut String, description: Option<&str>) {
        let _ = writeln!(s, "graspopt analyze: {}", self.name);
        if let Some(d) = description {
            let _ = writeln!(s, "  {d}");
        }
        if !self.point.is_empty() {
            let vals: Vec<String> = self
                .point
                .iter()
                .map(|(k, v)| format!("{k} = {}", text_value(v)))
                .collect();
            let _ = writeln!(s, "  {}: {}", self.place, vals.join(", "));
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
        match &self.reason {
            Some(r) => {
                let _ = writeln!(s, "Status:  {} ({r})", self.status);
            }
            None => {
                let _ = writeln!(s, "Status:  {}", self.status);
            }
        }
        match (self.residual, self.g) {
            (Some(r), Some(g)) => {
                let _ = writeln!(
                    s,
                    "Equilibrium residual max|G| = {r:.3e}   G = [{:.3e}, {:.3e}, {:.3e}]",
                    g[0], g[1], g[2]
                );
            }
            _ => {
                let why = if self.status.has_equilibrium(self.h.is_some()) {
                    "no forces were assigned"
                } else {
                    "no grasp is built"
                };
                let _ = writeln!(
                    s,
                    "Equilibrium: no equilibrium computed ({why} at status {})",
                    self.status
                );
            }
        }
        match (self.force_optimum, self.force_objective) {
            (Some(kind), Some(obj)) => {
                let gap = self
                    .force_gap
                    .map_or("none certified".to_owned(), |g| format!("{g:.3e}"));
                let _ = writeln!(
                    s,
                    "Most stable forces ({} optimum): {} = {obj:.6e}   gap = {gap}",
                    kind.as_str(),
                    self.objective_label
                );
            }
            (None, Some(obj)) => {
                let _ = writeln!(s, "Force assignment objective = {obj:.6e}");
            }
            _ => {}
        }
    }

    /// H, its eigenpairs named as modes, the weighted λ_min, the robust line and the natural modes.
    fn stiffness_text(&self, s: &mut String) {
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
        if let Some(r) = &self.robust {
            let _ = writeln!(s, "  {}", r.text);
        }
        if let Some(m) = &self.modal {
            let _ = writeln!(
                s,
                "\nNatural modes (H v = μ M v; μ in 1/s², f = √μ/2π in Hz; shapes [x, y, ζ], vᵀMv = 1):"
            );
            for k in 0..3 {
                let v = m.vectors[k];
                let f =
                    m.natural_freqs[k].map_or("       -".to_owned(), |f| format!("{f:>12.6} Hz"));
                let _ = writeln!(
                    s,
                    "  μ{} = {:>14.6e}   f{} = {}   [{:>11.4e}, {:>11.4e}, {:>11.4e}]   {}",
                    k + 1,
                    m.lambdas[k],
                    k + 1,
                    f,
                    v[0],
                    v[1],
                    v[2],
                    m.names[k]
                );
            }
        }
    }

    /// The per-finger table, each finger's joints and contact, reach and springs.
    fn fingers_text(&self, s: &mut String) {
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
            // Only the fingers the analysis ran for have a row here.
            let (Some(force), Some(parts), Some(tau), Some(status)) =
                (f.force, f.force_parts, &f.tau, f.status)
            else {
                continue;
            };
            let uaa = f
                .u_alpha_alpha
                .map_or("-".to_owned(), |u| format!("{u:.5e}"));
            let fu = parts
                .friction_use
                .map_or("-".to_owned(), |u| format!("{:.1}%", 100.0 * u));
            let _ = writeln!(
                s,
                "  {:<10} {:<8} {:>24} {:>11.4e} {:>11.4e} {:>24} {:>12} {:>11}  {}",
                f.name,
                f.mode,
                format!("[{:.4e}, {:.4e}]", force[0], force[1]),
                parts.normal,
                parts.tangential,
                list(tau, |t| format!("{t:.4e}")),
                uaa,
                fu,
                status
            );
        }
        let opt = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.6}"));
        for f in &self.fingers {
            let q = match &f.q {
                _ if f.locator => "none (a locator)".to_owned(),
                q => q
                    .as_ref()
                    .map_or("-".to_owned(), |q| list(q, |v| format!("{v:.6}"))),
            };
            if let Some(c) = &f.contact {
                let _ = writeln!(
                    s,
                    "  {}: q = {}, contact at [{:.6e}, {:.6e}] m, normal {} rad, κo {} 1/m",
                    f.name,
                    q,
                    c.point[0],
                    c.point[1],
                    opt(c.normal),
                    opt(c.curvature)
                );
            }
        }
        for f in &self.fingers {
            if let Some(r) = &f.reach {
                let max = if r.max.is_finite() {
                    format!("{:.6e} m", r.max)
                } else {
                    "unbounded".to_owned()
                };
                let from = if r.from_slide {
                    "line of the chain's first joint, a slide"
                } else {
                    "chain's first joint"
                };
                let _ = writeln!(
                    s,
                    "  {}: unreachable: the target (fingertip-circle centre) is {:.6e} m from the \
                     {from}; the chain reaches {:.6e} m to {max}",
                    f.name, r.distance, r.min
                );
            }
        }
        for f in &self.fingers {
            if let (true, Some(sp)) = (f.locator, f.prismatic_stiffness) {
                let _ = writeln!(
                    s,
                    "  {}: locator springs [{:.6e}, {:.6e}] N/m along the contact normal and tangent (the prismatic model, Eqs. {})",
                    f.name,
                    sp[0],
                    sp[1],
                    if f.mode == "sliding" { "70–71" } else { "77–78" }
                );
            } else if let (Some(sp), Some(s_)) = (f.prismatic_stiffness, &f.joint_stiffness) {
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
    }

    /// The object block, the derived analyses and the exact-energy check.
    fn tail_text(&self, s: &mut String) {
        if let Some(o) = &self.object {
            s.push_str(&o.to_text());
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
    }
}
