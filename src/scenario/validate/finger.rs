//! `[[finger]]`: chains (links, joints, angles, limits, stiffness), bases, locators and
//! their springs, validated into a `FingerSpec`.

use super::*;

/// The joint stiffness of a finger of n joints (path `sp`): a diagonal n-vector or an n×n
/// matrix, by rows (its symmetry and definiteness are [`Rule::JointStiffness`]'s), or for two
/// joints `{ prismatic = [sx, sy] }`. The messages for two joints name the lengths of the
/// two-joint form.
pub(super) fn stiffness_spec(
    raw: &RawStiffness,
    n: usize,
    sp: &str,
    names: &Names<'_>,
) -> Result<StiffnessSpec, ScenarioError> {
    if n == 2 {
        return Ok(match raw {
            RawStiffness::Diagonal(d) => {
                let [s1, s2]: [Param; 2] =
                    names.array(d, sp, "2 (a diagonal [s1, s2]) or a 2×2 matrix")?;
                StiffnessSpec::Joint(vec![s1, Param::ZERO, Param::ZERO, s2])
            }
            RawStiffness::Full(rows) => {
                if rows.len() != 2 {
                    return Err(ScenarioError::Length {
                        path: sp.to_owned(),
                        expected: "2 rows",
                        found: rows.len(),
                    });
                }
                let [a, b]: [Param; 2] = names.array(&rows[0], &format!("{sp}[0]"), "2")?;
                let [c, d]: [Param; 2] = names.array(&rows[1], &format!("{sp}[1]"), "2")?;
                StiffnessSpec::Joint(vec![a, b, c, d])
            }
            RawStiffness::Prismatic(s) => {
                StiffnessSpec::Prismatic(names.array(s, &format!("{sp}.prismatic"), "2")?)
            }
        });
    }
    let mismatch = |what: String| {
        ScenarioError::value(
            sp,
            show_stiffness(raw),
            format!("{what}; this finger has {n} joints (give an {n}-vector or an {n}×{n} matrix)"),
        )
    };
    let mut entries = vec![Param::ZERO; n * n];
    match raw {
        RawStiffness::Diagonal(d) => {
            if d.len() != n {
                return Err(mismatch(format!("has {} entries", d.len())));
            }
            for (k, v) in names.list(d, sp)?.into_iter().enumerate() {
                entries[k * n + k] = v;
            }
        }
        RawStiffness::Full(rows) => {
            if let Some(r) = rows
                .iter()
                .position(|r| r.len() != n)
                .filter(|_| rows.len() == n)
            {
                return Err(mismatch(format!("row {r} has {} entries", rows[r].len())));
            }
            if rows.len() != n {
                return Err(mismatch(format!("has {} rows", rows.len())));
            }
            for (r, row) in rows.iter().enumerate() {
                for (c, v) in names
                    .list(row, &format!("{sp}[{r}]"))?
                    .into_iter()
                    .enumerate()
                {
                    entries[r * n + c] = v;
                }
            }
        }
        RawStiffness::Prismatic(_) => {
            return Err(ScenarioError::value(
                sp,
                show_stiffness(raw),
                format!(
                    "the stiffness at the contact (`prismatic`) is for two-joint fingers; \
                     this finger has {n} joints"
                ),
            ))
        }
    }
    Ok(StiffnessSpec::Joint(entries))
}

pub(super) fn finger_spec(
    i: usize,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
    has_shape: bool,
) -> Result<FingerSpec, ScenarioError> {
    let p = format!("finger[{i}]");
    if raw.name.is_empty() {
        return Err(ScenarioError::value(
            format!("{p}.name"),
            "\"\"",
            "must not be empty",
        ));
    }
    if raw.name.chars().any(char::is_control) {
        // A line break in a column name splits the CSV header over two lines.
        return Err(ScenarioError::value(
            format!("{p}.name"),
            format!("{:?}", raw.name),
            "must not contain a control character (a line break, a tab): it starts the names \
             of the finger's table columns",
        ));
    }
    if raw.locator == Some(true) {
        return locator_spec(&p, raw, names, assigning, has_shape);
    }
    let zero = || [Param::ZERO, Param::ZERO, Param::ZERO];
    let (joints, tip) = match (&raw.links, &raw.joints) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: "give either `links` (with `angles`) or `joints`, not both".to_owned(),
            })
        }
        (None, None) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: "missing the chain: give `links` and `angles`, or `joints` and `tip`"
                    .to_owned(),
            })
        }
        (Some(links), None) => {
            let n = links.len();
            if n < 2 {
                return Err(ScenarioError::JointCount {
                    path: format!("{p}.links"),
                    found: n,
                });
            }
            for (key, len, shown) in [
                (
                    "angles",
                    raw.angles.as_ref().map(Vec::len),
                    raw.angles.as_deref().map(show_nums),
                ),
                (
                    "types",
                    raw.types.as_ref().map(Vec::len),
                    raw.types.as_deref().map(show_strs),
                ),
            ] {
                if let (Some(len), Some(shown)) = (len, shown) {
                    if len != n {
                        return Err(ScenarioError::value(
                            format!("{p}.{key}"),
                            shown,
                            format!("has {len} entries but `links` has {n} (one per joint)"),
                        ));
                    }
                }
            }
            if raw.tip.is_some() {
                return Err(ScenarioError::Conflict { path: format!("{p}.tip"), message: "`tip` goes with `joints`; with `links` the tip is at the end of the last link".to_owned() });
            }
            let kinds = match &raw.types {
                Some(t) => t
                    .iter()
                    .enumerate()
                    .map(|(j, t)| joint_type(t, &format!("{p}.types[{j}]")))
                    .collect::<Result<Vec<_>, _>>()?,
                None => vec![JointType::Revolute; n],
            };
            let links = names.list(links, &format!("{p}.links"))?;
            let angles = match &raw.angles {
                Some(angles) => names
                    .list(angles, &format!("{p}.angles"))?
                    .into_iter()
                    .map(Some)
                    .collect(),
                None => vec![None; n],
            };
            let specs = kinds
                .iter()
                .zip(angles)
                .enumerate()
                .map(|(j, (&kind, q))| JointSpec {
                    kind,
                    offset: if j == 0 {
                        zero()
                    } else {
                        [links[j - 1].clone(), Param::ZERO, Param::ZERO]
                    },
                    q,
                })
                .collect();
            (specs, [links[n - 1].clone(), Param::ZERO])
        }
        (None, Some(joints)) => {
            if joints.len() < 2 {
                return Err(ScenarioError::JointCount {
                    path: format!("{p}.joints"),
                    found: joints.len(),
                });
            }
            for key in [
                ("angles", raw.angles.is_some()),
                ("types", raw.types.is_some()),
            ] {
                if key.1 {
                    return Err(ScenarioError::Conflict {
                        path: format!("{p}.{}", key.0),
                        message: format!("`{}` goes with `links`, not with `joints`", key.0),
                    });
                }
            }
            let mut specs = Vec::with_capacity(joints.len());
            for (j, rj) in joints.iter().enumerate() {
                let jp = format!("{p}.joints[{j}]");
                let kind = match &rj.kind {
                    Some(t) => joint_type(t, &format!("{jp}.type"))?,
                    None => JointType::Revolute,
                };
                specs.push(JointSpec {
                    kind,
                    offset: names.opt_array(&rj.offset, &format!("{jp}.offset"), "3", [0.0; 3])?,
                    q: rj
                        .q
                        .as_ref()
                        .map(|q| names.param(q, &format!("{jp}.q")))
                        .transpose()?,
                });
            }
            let Some(tip) = &raw.tip else {
                return Err(ScenarioError::Conflict { path: p, message: "`joints` needs `tip`, the fingertip-circle centre in the last joint's frame".to_owned() });
            };
            if tip.len() != 2 && tip.len() != 3 {
                return Err(ScenarioError::Length {
                    path: format!("{p}.tip"),
                    expected: "2 (or 3)",
                    found: tip.len(),
                });
            }
            let tip: [Param; 2] = names.array(&tip[..2], &format!("{p}.tip"), "2")?;
            (specs, tip)
        }
    };
    let base = match (&raw.base_angle, &raw.base) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: "give `base_angle` or a fixed `base`, not both".to_owned(),
            })
        }
        (Some(a), None) => BaseSpec::Derived(names.param(a, &format!("{p}.base_angle"))?),
        (None, Some(b)) => BaseSpec::Fixed(names.array(b, &format!("{p}.base"), "3")?),
        (None, None) => BaseSpec::Derived(Param::ZERO),
    };
    let given = joints.iter().filter(|j| j.q.is_some()).count();
    let n = joints.len();
    if n > 2 {
        // No inverse kinematics for n > 2 (`docs/scenario.md#fingers-of-more-than-two-joints`).
        if let Some(b) = &raw.branch {
            return Err(ScenarioError::value(
                format!("{p}.branch"),
                format!("\"{b}\""),
                format!("`branch` is for two-joint fingers; this finger has {n} joints"),
            ));
        }
        if given == 0 && matches!(base, BaseSpec::Fixed(_)) {
            return Err(ScenarioError::Conflict {
                path: p,
                message: format!(
                    "a fixed `base` with {n} joints needs the joint values (`angles`, or `q` \
                     in every joint): inverse kinematics is for two-joint fingers"
                ),
            });
        }
    }
    // A branch variable: its index, and the first value's branch as the constant one.
    let branch_var = match &raw.branch {
        Some(b) if Branch::from_name(b).is_none() => names
            .names
            .iter()
            .position(|n| n == b)
            .filter(|&k| names.branches[k].is_some()),
        _ => None,
    };
    let solve = match (given, &base, &raw.branch) {
        (0, BaseSpec::Fixed(_), branch) => Some(match (branch, branch_var) {
            (_, Some(k)) => names.branches[k].unwrap_or(Branch::High),
            (None, _) => Branch::High,
            (Some(b), None) => Branch::from_name(b).ok_or_else(|| {
                // A sweep variable of another kind, named as a branch.
                if let Some(k) = names.names.iter().position(|n| n == b) {
                    return ScenarioError::value(
                        format!("{p}.branch"),
                        format!("\"{b}\""),
                        if names.modes[k] {
                            "this sweep variable holds contact modes, not branches (\"high\", \"low\")"
                        } else {
                            "this sweep variable holds numbers, not branches (\"high\", \"low\")"
                        },
                    );
                }
                let mut options = vec!["high", "low"];
                options.extend(
                    names
                        .names
                        .iter()
                        .zip(&names.branches)
                        .filter(|(_, b)| b.is_some())
                        .map(|(n, _)| *n),
                );
                ScenarioError::value(
                    format!("{p}.branch"),
                    format!("\"{b}\""),
                    format!(
                        "must be \"high\", \"low\" or a branch sweep variable{}",
                        did_you_mean(b, options.iter().copied())
                    ),
                )
            })?,
        }),
        (0, _, _) => {
            return Err(ScenarioError::Conflict {
                path: p,
                message: if raw.links.is_some() {
                    "`links` needs `angles`, unless a fixed `base` lets inverse kinematics \
                     solve them"
                } else {
                    "every joint needs `q`, unless a fixed `base` lets inverse kinematics \
                     solve them"
                }
                .to_owned(),
            })
        }
        (_, _, Some(b)) if given == joints.len() => {
            return Err(ScenarioError::value(
                format!("{p}.branch"),
                format!("\"{b}\""),
                "`branch` chooses an inverse-kinematics solution; this finger's joint \
                 values are given",
            ))
        }
        (_, _, _) if given < joints.len() => {
            return Err(ScenarioError::Conflict {
                path: format!("{p}.joints"),
                message: format!(
                    "`q` is given for {given} of {} joints: give every joint value, or \
                     none (with a fixed `base`, to solve them)",
                    joints.len()
                ),
            })
        }
        _ => None,
    };
    let limits = raw
        .limits
        .as_ref()
        .map(|rows| limits_rows(rows, &joints, &format!("{p}.limits"), names))
        .transpose()?;
    let sp = format!("{p}.stiffness");
    let stiffness = stiffness_spec(&raw.stiffness, n, &sp, names)?;
    let force = match &raw.force {
        Some(f) => Some(names.array(f, &format!("{p}.force"), "2")?),
        None if assigning => None,
        None => {
            return Err(ScenarioError::Conflict { path: p, message: "missing `force` (the force of the object on the finger, [fx, fy] in Σb); it is required unless [forces] assigns forces".to_owned() })
        }
    };
    let contact = finger_contact(&p, raw, names, assigning, has_shape)?;
    let tip_radius = names.param(&raw.tip_radius, &format!("{p}.tip_radius"))?;
    Ok(FingerSpec {
        name: raw.name.clone(),
        locator: false,
        joints,
        tip,
        tip_radius,
        base,
        solve,
        branch_var,
        limits,
        stiffness,
        force,
        contact,
    })
}

/// A finger's `[finger.contact]` (path `{p}.contact`) with the rules that depend on how forces
/// are obtained: a rolling contact needs `friction` when they are assigned, and `push` sets an
/// assigned force (with `assign = "given"` it is an error).
pub(super) fn finger_contact(
    p: &str,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
    has_shape: bool,
) -> Result<ContactSpec, ScenarioError> {
    let contact = contact_spec(&raw.contact, &format!("{p}.contact"), names, has_shape)?;
    if assigning
        && contact.friction.is_none()
        && contact.mode != ModeSpec::Fixed(ContactMode::Sliding)
    {
        return Err(ScenarioError::Conflict {
            path: format!("{p}.contact"),
            message: "a rolling contact needs `friction` when [forces] assigns forces".to_owned(),
        });
    }
    if let (false, Some(push)) = (assigning, &contact.push) {
        return Err(ScenarioError::value(
            format!("{p}.contact.push"),
            push,
            "`push` sets the normal force that [forces] assigns; with `assign = \"given\"` \
             give this finger's `force` instead",
        ));
    }
    Ok(contact)
}

/// A `locator = true` finger (path `p`): a fixed pin with `tip_radius`, `stiffness =
/// { prismatic = [s_normal, s_tangent] }` (N/m), a contact and, with given forces, `force`.
/// Every key of a chain is an error naming it.
pub(super) fn locator_spec(
    p: &str,
    raw: &RawFinger,
    names: &Names<'_>,
    assigning: bool,
    has_shape: bool,
) -> Result<FingerSpec, ScenarioError> {
    let chain_keys = [
        ("links", raw.links.is_some()),
        ("joints", raw.joints.is_some()),
        ("angles", raw.angles.is_some()),
        ("types", raw.types.is_some()),
        ("tip", raw.tip.is_some()),
        ("base", raw.base.is_some()),
        ("base_angle", raw.base_angle.is_some()),
        ("branch", raw.branch.is_some()),
        ("limits", raw.limits.is_some()),
    ];
    if let Some((key, _)) = chain_keys.iter().find(|(_, given)| *given) {
        return Err(ScenarioError::Conflict {
            path: format!("{p}.{key}"),
            message: format!(
                "a locator (`locator = true`) is a fixed pin with no chain: `{key}` does not \
                 apply (give `tip_radius`, `stiffness = {{ prismatic = [s_normal, s_tangent] }}` \
                 and the contact)"
            ),
        });
    }
    let sp = format!("{p}.stiffness");
    let stiffness = match &raw.stiffness {
        RawStiffness::Prismatic(s) => {
            StiffnessSpec::Prismatic(names.array(s, &format!("{sp}.prismatic"), "2")?)
        }
        other => {
            return Err(ScenarioError::value(
                sp,
                show_stiffness(other),
                "a locator's stiffness is its two springs at the contact: write \
                 `{ prismatic = [s_normal, s_tangent] }` (N/m)",
            ))
        }
    };
    let force = match &raw.force {
        Some(f) => Some(names.array(f, &format!("{p}.force"), "2")?),
        None if assigning => None,
        None => {
            return Err(ScenarioError::Conflict { path: p.to_owned(), message: "missing `force` (the force of the object on the locator, [fx, fy] in Σb); it is required unless [forces] assigns forces".to_owned() })
        }
    };
    let contact = finger_contact(p, raw, names, assigning, has_shape)?;
    Ok(FingerSpec {
        name: raw.name.clone(),
        locator: true,
        joints: Vec::new(),
        tip: [Param::ZERO, Param::ZERO],
        tip_radius: names.param(&raw.tip_radius, &format!("{p}.tip_radius"))?,
        base: BaseSpec::Derived(Param::ZERO),
        solve: None,
        branch_var: None,
        limits: None,
        stiffness,
        force,
        contact,
    })
}

/// The `limits` of a finger (path `lp`): one row `[lo, hi]` per joint, each bound a number
/// or an expression of sweep variables; a row of constants is checked here by the rule of
/// [`check_range`] (a swept one at each point).
pub(super) fn limits_rows(
    rows: &[Vec<RawNum>],
    joints: &[JointSpec],
    lp: &str,
    names: &Names<'_>,
) -> Result<Vec<[Param; 2]>, ScenarioError> {
    let n = joints.len();
    if rows.len() != n {
        return Err(ScenarioError::value(
            lp.to_owned(),
            format!("{} rows", rows.len()),
            format!("needs one [lo, hi] per joint: {n} rows for this finger of {n} joints"),
        ));
    }
    let shown = || {
        let rows: Vec<String> = rows.iter().map(|r| show_nums(r)).collect();
        format!("[{}]", rows.join(", "))
    };
    let mut out = Vec::with_capacity(n);
    for (j, (row, joint)) in rows.iter().zip(joints).enumerate() {
        if row.len() != 2 {
            return Err(ScenarioError::Length {
                path: format!("{lp}[{j}]"),
                expected: "2 ([lo, hi])",
                found: row.len(),
            });
        }
        let lo = names.param(&row[0], &format!("{lp}[{j}][0]"))?;
        let hi = names.param(&row[1], &format!("{lp}[{j}][1]"))?;
        if let (Some(l), Some(h)) = (lo.constant(), hi.constant()) {
            let revolute = joint.kind == JointType::Revolute;
            check_range(j, l, h, revolute)
                .map_err(|e| ScenarioError::value(lp.to_owned(), shown(), limits_message(&e)))?;
        }
        out.push([lo, hi]);
    }
    Ok(out)
}

/// A [`LimitsError`] with its numbers in the shortest form ([`Shortest`]).
pub(super) fn limits_message(e: &LimitsError) -> String {
    match *e {
        LimitsError::Reversed { joint, lo, hi } => {
            format!("limits[{joint}]: lo {} > hi {}", Shortest(lo), Shortest(hi))
        }
        LimitsError::FarFromZero { joint, lo, hi } => format!(
            "limits[{joint}]: a revolute range must reach within {} rad of zero (a joint \
             value shifted by 2kπ into [{}, {}] would lose the precision the kinematics needs)",
            Shortest(MAX_REVOLUTE_REACH),
            Shortest(lo),
            Shortest(hi)
        ),
        _ => e.to_string(),
    }
}
