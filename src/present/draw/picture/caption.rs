//! The caption of a picture: the point, verdict and mode lines, the contact table (name, `s`,
//! point in mm, normal force), and the number formats they use.

use super::*;

/// The contact table: per finger its name, `s`, contact point (Σb, mm), normal force
/// λ = f·n (N, where the analysis found the forces) and its state.
pub(super) fn contact_table(
    grasp: &Grasp,
    analysis: &Analysis,
    info: &PointInfo,
    failures: &[Option<Failure>],
    forces_known: bool,
    size: f64,
) -> Table {
    let header = [
        "finger",
        "s",
        "contact x (mm)",
        "contact y (mm)",
        "normal force (N)",
        "state",
    ]
    .map(str::to_owned)
    .to_vec();
    let decimals = mm_decimals(size);
    let object = grasp.object.pose;
    let rows = grasp
        .fingers
        .iter()
        .enumerate()
        .map(|(i, finger)| {
            let contact = finger.contact_frame(&object);
            let name = info
                .fingers
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("finger[{i}]"));
            let s = match info.s.get(i).copied().flatten() {
                Some(s) if s.is_finite() => format!("{s:.5}"),
                Some(_) => "not finite".to_owned(),
                None => "–".to_owned(),
            };
            let force = if forces_known && failures[i] != Some(Failure::Corner) {
                sci(finger.force.dot(&contact.n))
            } else {
                "–".to_owned()
            };
            let mut cells = vec![
                name,
                s,
                fixed(contact.p.x * 1e3, decimals),
                fixed(contact.p.y * 1e3, decimals),
                force,
            ];
            let state = match failures[i] {
                Some(f) => f.word().to_owned(),
                None => match analysis.fingers().get(i) {
                    Some(f) => f.stiffness.status.to_string(),
                    None => "–".to_owned(),
                },
            };
            // Nothing says `ok` next to a number that is not finite.
            let state = if state == "ok" && cells.iter().any(|c| c == "not finite") {
                "not finite".to_owned()
            } else {
                state
            };
            cells.push(state);
            TableRow {
                cells,
                failed: failures[i].is_some(),
            }
        })
        .collect();
    Table { header, rows }
}

/// Decimals of a millimetre value in a picture of grasp size `size` (m): a resolution of
/// about 1e-4 of the grasp, between 0 and 6 decimals.
pub(super) fn mm_decimals(size: f64) -> usize {
    let resolution = 1e-4 * size * 1e3;
    if resolution.is_finite() && resolution > 0.0 {
        (-resolution.log10()).ceil().clamp(0.0, 6.0) as usize
    } else {
        3
    }
}

/// `x` with `decimals` decimals, without a negative zero; "not finite" for NaN and ±∞.
pub(super) fn fixed(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return "not finite".to_owned();
    }
    let s = format!("{x:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// A length in mm with 4 significant digits.
pub(super) fn mm(x: f64) -> String {
    format!("{} mm", sci(x * 1e3))
}

/// A role as the caption names it.
pub(super) fn role_name(role: Role) -> &'static str {
    match role {
        Role::Object => "object outline",
        Role::Displaced => "displaced outline",
        Role::ObjectFrame => "object frame",
        Role::Com => "centre of gravity",
        Role::Link => "links",
        Role::Base => "bases",
        Role::Joint => "joints",
        Role::Slider => "sliders",
        Role::Tip => "fingertips",
        Role::Cone => "friction cones",
        Role::Force => "forces",
        Role::Contact => "contacts",
        Role::Motion => "motion arrows",
        Role::Label => "labels",
        Role::Failed => "failed fingers",
        Role::Target => "targets",
        Role::Centre => "centre of rotation",
        Role::Tolerance => "tolerance marks",
    }
}

/// The caption lines. Each line is a list of entries joined by " · ", so a new quantity is
/// one more entry.
pub(super) fn caption(
    info: &PointInfo,
    analysis: &Analysis,
    displacement: Option<&Displacement>,
    centre: Option<&Centre>,
    force_scale: Option<(f64, bool, bool)>,
    mode: ModeIndex,
    decimals: usize,
) -> Vec<String> {
    let mut lines = Vec::new();
    let point = if info.values.is_empty() {
        info.place.clone()
    } else {
        let v: Vec<String> = info
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        format!("{}: {}", info.place, v.join(", "))
    };
    lines.push(vec![info.name.clone(), point]);

    let mut verdict = vec![format!(
        "status {}{}",
        analysis.status,
        match (analysis.status, analysis.stable) {
            (Status::Ok, true) => ", stable",
            (Status::Ok, false) => ", not stable",
            _ => "",
        }
    )];
    match analysis.lambda_min() {
        Some(l) => verdict.push(format!("λ_min = {}", sci(l))),
        None => verdict.push("λ_min undefined".to_owned()),
    }
    if let (true, Some(w)) = (info.ranked, analysis.weighted_lambda_min) {
        verdict.push(format!("weighted λ_min = {}", sci(w)));
    }
    if let Some(f) = analysis.natural_freq_min {
        verdict.push(format!("natural_freq_min = {} Hz", sci(f)));
    }
    lines.push(verdict);

    let mut shown = Vec::new();
    match displacement {
        Some(d) => {
            shown.push(format!(
                "dashed: the object at ε = {}·v{} (eigenvector {}: λ{} = {}, v = [{}, {}, {}], {})",
                sci(d.amplitude),
                d.mode.get(),
                d.mode.get(),
                d.mode.get(),
                sci(d.eigenvalue),
                fixed3(d.vector.x),
                fixed3(d.vector.y),
                fixed3(d.vector.z),
                mode_name(&d.vector),
            ));
        }
        None => shown.push(format!(
            "no displaced outline: eigenvector {} is undefined at status {}",
            mode.get(),
            analysis.status
        )),
    }
    lines.push(std::mem::take(&mut shown));
    if let (Some(d), Some(c)) = (displacement, centre) {
        let k = d.mode.get();
        lines.push(vec![match *c {
            Centre::Point { at, in_view } => format!(
                "centre of rotation of mode {k} (the point that does not move, ⊕): ({}, {}) mm in Σb{}",
                fixed(at.x * 1e3, decimals),
                fixed(at.y * 1e3, decimals),
                if in_view { "" } else { ", outside the view" }
            ),
            Centre::Translation { direction } => format!(
                "mode {k} is a translation along {} in Σb: no centre of rotation",
                degrees(direction)
            ),
        }]);
    }
    if let Some((s, weight, contacts)) = force_scale {
        shown.push(format!(
            "arrows: {}, 1 mm = {}",
            match (contacts, weight) {
                (true, true) => {
                    "forces on the object (at the contacts, and the weight at the centre of gravity)"
                }
                (true, false) => "forces on the object at the contacts",
                (false, _) => "the weight at the centre of gravity (no contact forces at this status)",
            },
            with_unit(s * 1e-3, "N")
        ));
    }
    if !shown.is_empty() {
        lines.push(shown);
    }
    lines.into_iter().map(|l| l.join(" · ")).collect()
}

/// A number with 4 significant digits: plain between 1e-3 and 1e4, scientific otherwise;
/// "not finite" for NaN and ±∞ (no SVG holds a non-finite number).
pub fn sci(x: f64) -> String {
    if !x.is_finite() {
        "not finite".to_owned()
    } else if x == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e4).contains(&x.abs()) {
        let e = x.abs().log10().floor() as i32;
        let decimals = (3 - e).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// Three decimals, without a "-0.000".
pub(super) fn fixed3(x: f64) -> String {
    if !x.is_finite() {
        return "not finite".to_owned();
    }
    let s = format!("{x:.3}");
    if s == "-0.000" {
        "0.000".to_owned()
    } else {
        s
    }
}

/// An angle (rad) in degrees with one decimal, without a "-0.0".
pub(super) fn degrees(a: f64) -> String {
    format!("{}°", fixed(a.to_degrees(), 1))
}

pub(super) fn with_unit(x: f64, unit: &str) -> String {
    format!("{} {unit}", sci(x))
}
