//! Building the `analyze` report of one point: evaluating it (a grid point, or values off the
//! grid), with the derived analyses and the exact-energy check where asked for. The one
//! implementation behind the command line's `analyze` and Python's `Scenario.analyze`.

use super::*;

/// The point an `analyze` report describes: grid point `index`, or the variable values
/// `vars` (one per sweep variable, a string variable as its value's index; `--set`, or a
/// refined best-list row), with the `index` JSON reports and the name text gives the point.
#[derive(Clone, Copy, Debug)]
pub struct ReportPoint<'a> {
    /// The grid point evaluated (without `vars`), or whose values `vars` started from.
    pub index: u64,
    /// JSON `index` (`None` under `--set`).
    pub json_index: Option<u64>,
    /// Values off the grid, evaluated in place of grid point `index`'s.
    pub vars: Option<&'a [f64]>,
    /// How text names the point; `grid point N` when `None`.
    pub place: Option<&'a str>,
}

/// The `analyze` report of grid point `index` (which must lie in the grid), as
/// `graspopt analyze FILE --index INDEX [--verify] [--detail]` prints it.
pub fn analyze_report(
    scenario: &Scenario,
    index: u64,
    verify: bool,
    detail: bool,
    stop: Option<&(dyn Fn() -> bool + Sync)>,
) -> AnalyzeReport {
    let point = ReportPoint {
        index,
        json_index: Some(index),
        vars: None,
        place: None,
    };
    analyze_point(scenario, &point, verify, detail, stop)
}

/// The `analyze` report of `point`: its evaluation, with the derived analyses (`detail`) and
/// the exact-energy check (`verify`) where asked for. The one implementation behind the
/// command line's `analyze` and Python's `Scenario.analyze`. With `stop`, the evaluation asks
/// it between the perturbations of `[select] robust` (see
/// [`PointEvaluator::with_stop`](crate::run::point::PointEvaluator::with_stop)); a caller that
/// was asked to stop discards the report.
pub fn analyze_point(
    scenario: &Scenario,
    point: &ReportPoint<'_>,
    verify: bool,
    detail: bool,
    stop: Option<&(dyn Fn() -> bool + Sync)>,
) -> AnalyzeReport {
    let mut ev = crate::run::point::PointEvaluator::new(scenario);
    if let Some(stop) = stop {
        ev = ev.with_stop(stop);
    }
    match point.vars {
        None => {
            ev.evaluate(point.index);
        }
        Some(vars) => {
            ev.evaluate_values(vars);
        }
    }
    let mut report =
        AnalyzeReport::new(scenario, point.index, ev.vars(), ev.grasp(), ev.analysis());
    report.index = point.json_index;
    if let Some(place) = point.place {
        place.clone_into(&mut report.place);
    }
    report.reason = ev.invalid_reason();
    if detail {
        let names: Vec<&str> = scenario.fingers.iter().map(|f| f.name.as_str()).collect();
        match crate::analysis::detail::grasp_detail(ev.grasp(), ev.analysis()) {
            Some(d) => {
                report.detail = Some(detail_json(&d, &names));
                report.detail_text = Some(detail_text(&d, &names));
            }
            None => {
                report.detail = Some(serde_json::Value::Null);
                report.detail_text = Some(
                    if ev.grasp().fingers.iter().all(|f| f.joint_count() == 2)
                        || ev.analysis().h.is_none()
                    {
                        format!(
                            "  not available: H is undefined at status {}",
                            ev.analysis().status
                        )
                    } else {
                        "  not available: the derived analyses (Q, ∂H/∂κo, rolling − sliding) are \
                     two-joint closed forms; this grasp has a finger of more than two joints"
                            .to_owned()
                    },
                );
            }
        }
    }
    if verify {
        report.verify = Some(match ev.analysis().h {
            None => VerifyReport {
                max_rel_diff: None,
                h_exact: None,
                g_exact: None,
                error: Some(format!("H is undefined at status {}", ev.analysis().status)),
            },
            Some(h) => {
                let s: Vec<_> = ev
                    .analysis()
                    .fingers()
                    .iter()
                    .map(|f| f.joint_stiffness.clone())
                    .collect();
                let mut grasp = ev.grasp().clone();
                for (finger, fo) in grasp.fingers.iter_mut().zip(ev.analysis().fingers()) {
                    finger.force = fo.force;
                }
                match crate::exact::exact_stiffness(&grasp, &s).map_err(|e| e.to_string()) {
                    Ok((g, he)) => VerifyReport {
                        max_rel_diff: Some(crate::exact::max_rel_diff(&h, &he)),
                        h_exact: Some(std::array::from_fn(|i| std::array::from_fn(|j| he[(i, j)]))),
                        g_exact: Some([g.x, g.y, g.z]),
                        error: None,
                    },
                    Err(e) => VerifyReport {
                        max_rel_diff: None,
                        h_exact: None,
                        g_exact: None,
                        error: Some(e),
                    },
                }
            }
        });
    }
    report
}
