//! The names of the output columns (CSV, Parquet, Python tables and best lists) that are not a
//! sweep variable's: the fixed columns, the per-finger suffixes, and the rule that keeps a
//! sweep variable's name apart from them (a table with two columns of one name is refused by
//! polars and ambiguous everywhere). The order and the conditions under which each column
//! appears are `run::row::header`'s, which takes these names from here; no units.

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

/// The columns of `[select] robust` (only with it), right after `weighted_lambda_min`.
pub const ROBUST_COLUMNS: [&str; 2] = ["robust_objective", "robust_ok_fraction"];

/// Per-finger suffixes of `[output] detail = true` (the finger's Q of Eq. 37 or 53).
pub const DETAIL_FINGER_COLUMNS: [&str; 3] = ["Q_x", "Q_y", "Q_zeta"];

/// The column of `[output] detail = true` after the fingers' Q.
pub const DETAIL_COLUMN: &str = "curvature_sensitivity_min_eig";

/// The other columns: `index` (first), the force optimum's, and the best list's.
pub const OTHER_COLUMNS: [&str; 7] = [
    "index",
    "force_objective",
    "force_gap",
    "rank",
    "refined",
    "on_border",
    "steps_to_better",
];

/// Whether `name` is the name of an output column other than a sweep variable's: a fixed
/// column, or `<finger>_<suffix>` of one of `fingers` (its forces, torques `tau<j>`, joint
/// values `q<j>`, contact and detail columns). `tests/scenarios.rs` checks that this covers
/// every column of every shipped scenario's table and best list.
pub fn is_output_column(name: &str, fingers: &[&str]) -> bool {
    let numbered = |rest: &str, stem: &str| {
        rest.strip_prefix(stem)
            .is_some_and(|j| !j.is_empty() && j.bytes().all(|b| b.is_ascii_digit()))
    };
    let per_finger = |rest: &str| {
        FINGER_COLUMNS.contains(&rest)
            || DETAIL_FINGER_COLUMNS.contains(&rest)
            || numbered(rest, "tau")
            || numbered(rest, "q")
    };
    GRASP_COLUMNS.contains(&name)
        || ROBUST_COLUMNS.contains(&name)
        || OTHER_COLUMNS.contains(&name)
        || name == DETAIL_COLUMN
        || fingers.iter().any(|f| {
            name.strip_prefix(f)
                .and_then(|r| r.strip_prefix('_'))
                .is_some_and(per_finger)
        })
}
