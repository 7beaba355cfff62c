//! The JSON and text forms of the derived analyses of [`crate::analysis::detail`]
//! (`analyze --detail`): the same values as the CSV detail columns, SI units, Σb.

use crate::analysis::detail::{GraspDetail, InvariantDirection};
use crate::math::geometry::{Mat2, Mat3, Vec3};
use serde_json::{json, Value};
use std::fmt::Write as _;

fn v3(v: &Vec3) -> Value {
    json!([v.x, v.y, v.z])
}
fn m3(m: &Mat3) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}
fn m2(m: &Mat2) -> Value {
    json!([[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]])
}
fn directions(list: &[InvariantDirection]) -> Value {
    list.iter()
        .map(|d| json!({ "direction": v3(&d.direction), "value": d.value }))
        .collect()
}

/// The JSON form (`detail` of the `analyze` report): `fingers[i]` with `name`, `mode`, `c1`,
/// `dH_dkappa_o`, `dH_dkappa_f`, `Q`, `b` (null for rolling), `prismatic_equivalent` and
/// `rolling_minus_sliding` (`{H_fd, Q_fd, U_alpha_alpha}` or null); then
/// `curvature_invariant_directions`, `b_invariant_directions`, `fd_invariant_directions`
/// (each a list of `{direction, value}`), `H_fd_sum`, `curvature_sensitivity` and
/// `curvature_sensitivity_min_eig`. Fingers without a name in `finger_names` are named by
/// their index.
pub fn detail_json(detail: &GraspDetail, finger_names: &[&str]) -> Value {
    let fingers: Vec<Value> = detail
        .fingers
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let name = finger_names
                .get(i)
                .map_or_else(|| i.to_string(), |n| (*n).to_owned());
            json!({
                "name": name,
                "mode": f.mode.as_str(),
                "c1": f.c1,
                "dH_dkappa_o": m3(&f.dh_dkappa_o),
                "dH_dkappa_f": m3(&f.dh_dkappa_f),
                "Q": v3(&f.q),
                "b": f.b.as_ref().map(v3),
                "prismatic_equivalent": m2(&f.prismatic_equivalent),
                "rolling_minus_sliding": f.rolling_minus_sliding.map(|r| json!({
                    "H_fd": m3(&r.h_fd),
                    "Q_fd": v3(&r.q_fd),
                    "U_alpha_alpha": r.u_alpha_alpha,
                })),
            })
        })
        .collect();
    json!({
        "fingers": fingers,
        "curvature_invariant_directions": directions(&detail.curvature_invariant_directions),
        "b_invariant_directions": directions(&detail.b_invariant_directions),
        "fd_invariant_directions": directions(&detail.fd_invariant_directions),
        "H_fd_sum": m3(&detail.h_fd_sum),
        "curvature_sensitivity": m3(&detail.curvature_sensitivity),
        "curvature_sensitivity_min_eig": detail.curvature_sensitivity_min_eig,
    })
}

fn fmt_v3(v: &Vec3) -> String {
    format!("[{:>12.5e}, {:>12.5e}, {:>12.5e}]", v.x, v.y, v.z)
}

fn write_matrix(s: &mut String, label: &str, m: &Mat3) {
    for i in 0..3 {
        let head = if i == 0 { label } else { "" };
        let _ = writeln!(s, "    {head:<16}{}", fmt_v3(&m.row(i).transpose()));
    }
}

fn write_directions(s: &mut String, title: &str, value: &str, list: &[InvariantDirection]) {
    let _ = writeln!(s, "  {title}:");
    if list.is_empty() {
        let _ = writeln!(s, "    none");
    }
    for d in list {
        let _ = writeln!(
            s,
            "    ε = {}   {value} = {:.6e}",
            fmt_v3(&d.direction),
            d.value
        );
    }
}

/// The text form: per finger c1, Q, b, the curvature derivatives, the prismatic equivalent
/// and the rolling-minus-sliding difference; then the invariant directions and the curvature
/// sensitivity.
pub fn detail_text(detail: &GraspDetail, finger_names: &[&str]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Derived analyses (ε = [x m, y m, ζ rad]; Q, b per unit ε; dH/dκ in units of H·m):"
    );
    for (i, f) in detail.fingers.iter().enumerate() {
        let name = finger_names
            .get(i)
            .map_or_else(|| i.to_string(), |n| (*n).to_owned());
        let _ = writeln!(
            s,
            "  finger {name} ({}): c1 = fᵀRu1 = {:.6e} N",
            f.mode.as_str(),
            f.c1
        );
        let _ = writeln!(s, "    {:<16}{}", "Q", fmt_v3(&f.q));
        if let Some(b) = &f.b {
            let _ = writeln!(s, "    {:<16}{}", "b", fmt_v3(b));
        }
        write_matrix(&mut s, "dH/dκo", &f.dh_dkappa_o);
        if f.b.is_some() {
            write_matrix(&mut s, "dH/dκf", &f.dh_dkappa_f);
        } else {
            let _ = writeln!(s, "    dH/dκf          = dH/dκo (rolling, Eq. 52)");
        }
        let p = &f.prismatic_equivalent;
        let _ = writeln!(
            s,
            "    {:<16}[[{:.6e}, {:.6e}], [{:.6e}, {:.6e}]] N/m (normal, tangent)",
            "S_p",
            p[(0, 0)],
            p[(0, 1)],
            p[(1, 0)],
            p[(1, 1)]
        );
        match &f.rolling_minus_sliding {
            Some(r) => {
                let _ = writeln!(
                    s,
                    "    {:<16}{}   U_αα = {:.6e}",
                    "Q_fd",
                    fmt_v3(&r.q_fd),
                    r.u_alpha_alpha
                );
                write_matrix(&mut s, "H_fd", &r.h_fd);
            }
            None => {
                let _ = writeln!(s, "    rolling − sliding: not comparable (tangential force, singular J_kf or U_αα = 0)");
            }
        }
    }
    write_directions(
        &mut s,
        "Curvature-invariant directions (ε ⊥ every Q)",
        "εᵀHε",
        &detail.curvature_invariant_directions,
    );
    write_directions(
        &mut s,
        "Tip-curvature-invariant directions (ε ⊥ every b)",
        "εᵀHε",
        &detail.b_invariant_directions,
    );
    write_directions(
        &mut s,
        "Rolling = sliding directions (ε ⊥ every Q_fd)",
        "εᵀΣH_fd ε",
        &detail.fd_invariant_directions,
    );
    let _ = writeln!(
        s,
        "  Curvature sensitivity: λ_min(Σ ∂H_i/∂κo_i) = {:.6e}",
        detail.curvature_sensitivity_min_eig
    );
    s
}
