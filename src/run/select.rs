//! The best list as the user reads it: `[select] distinct` (optima that are more than d grid
//! steps apart, not ten neighbours of one), the `on_border` column (optima on the first or last
//! value of a numeric sweep variable) and the list's final rows, refined or not.
//!
//! Units: distances are in grid steps, not in the variables' units. A point is placed on each
//! numeric variable by its *position*: for a `{ from, to, steps }` range `(v − from)/step`
//! (the grid index of the value), for a `values` list the index of the value among the list's
//! distinct values in ascending order, interpolated linearly between neighbours for a value
//! that refinement moved off the grid. The distance of two points is the largest difference
//! of positions over the numeric variables; two points whose string variables (contact modes,
//! branches) differ are never near (infinite distance). One-value variables add nothing.
//!
//! Greedy rule: walking the ranking (best first, ties by index), a point enters the list if its
//! distance to every point already in it is more than d. The sweep cannot hold the whole
//! ranking, but it does not need to: every point ranked above the `top`-th accepted one is
//! either accepted or lies within d of an accepted point ranked above it, and a grid point has
//! at most N_d grid points within d (the product over the numeric variables of
//! min(2⌊d⌋ + 1, number of values)). So the first `top`·N_d points of the ranking decide the
//! list exactly ([`candidate_capacity`]); the sweep keeps that many (index and score only: the
//! rows of the few points that enter are written afterwards by evaluating them again, which
//! gives the same bytes as a point depends on its index only), and [`best_list`] applies the
//! rule to them. Memory is bounded by `top`·N_d whatever the grid size, and the list is the same
//! for any `--threads`.
//!
//! With `refine`, the greedy list of grid points is refined ([`crate::run::refine::Refiner`]),
//! and the rule is applied again to the refined ranking (refined points count by their
//! fractional positions). Where refinement brings two starts to one point or within d of each
//! other, the list is refilled from the next starts of the greedy list, so that it holds `top`
//! points while there are starts left; the sweep keeps twice the candidates for that.

use crate::run::point::PointEvaluator;
use crate::run::refine::{RefinedPoint, Refiner};
use crate::run::row::{header_line, write_row};
use crate::run::sweep::{Progress, Ranked, Shard, SweepError, SweepOptions};
use crate::scenario::{Grid, Scenario, SweepValues};

/// A position this close to a whole number of steps is that whole number, so that a grid value
/// read back from its rounded decimal form (a best list's CSV) is exactly on its step.
const SNAP: f64 = 1e-9;

/// The ascending distinct values of a list of numbers.
fn sorted_distinct(list: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = list.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Whether a variable takes part in distances and borders: numeric, with more than one value.
pub fn is_numeric_and_varied(values: &SweepValues) -> bool {
    match values {
        SweepValues::Range { from, to, steps } => *steps >= 2 && from != to,
        SweepValues::Numbers(list) => sorted_distinct(list).len() >= 2,
        SweepValues::Modes(_) | SweepValues::Branches(_) => false,
    }
}

/// The position of value `v` of a numeric variable in grid steps (see the module header); 0 for
/// a variable of one value, and the value index itself for a string variable (`v` is its index).
pub fn position(values: &SweepValues, v: f64) -> f64 {
    let raw = match values {
        SweepValues::Modes(_) | SweepValues::Branches(_) => return v,
        SweepValues::Range { from, to, steps } => {
            if *steps < 2 || from == to {
                return 0.0;
            }
            (v - from) / (to - from) * (*steps - 1) as f64
        }
        SweepValues::Numbers(list) => {
            let s = sorted_distinct(list);
            if s.len() < 2 {
                return 0.0;
            }
            // The segment [s_j, s_{j+1}] holding v (the first or last one outside the list).
            let j = s.partition_point(|&x| x <= v).clamp(1, s.len() - 1) - 1;
            j as f64 + (v - s[j]) / (s[j + 1] - s[j])
        }
    };
    let whole = raw.round();
    if (raw - whole).abs() <= SNAP {
        whole
    } else {
        raw
    }
}

/// The positions of grid point `index` into `out` (one per variable): its digits, exactly.
/// For a `values` list the digit is the value's place in ascending order.
pub fn index_positions(grid: &Grid, index: u64, out: &mut [f64]) {
    let mut vars = vec![0.0; grid.vars.len()];
    grid.point(index, &mut vars);
    value_positions(grid, &vars, out);
}

/// The positions of the variable values `vars` into `out` (one per variable).
pub fn value_positions(grid: &Grid, vars: &[f64], out: &mut [f64]) {
    for ((var, &v), o) in grid.vars.iter().zip(vars).zip(out.iter_mut()) {
        *o = position(&var.values, v);
    }
}

/// The distance of `distinct` between two points given by their positions: the largest
/// difference over the numeric variables, infinite where a string variable differs.
pub fn distance(grid: &Grid, a: &[f64], b: &[f64]) -> f64 {
    let mut d = 0.0f64;
    for ((var, &x), &y) in grid.vars.iter().zip(a).zip(b) {
        if var.values.is_strings() {
            if x != y {
                return f64::INFINITY;
            }
        } else {
            d = d.max((x - y).abs());
        }
    }
    d
}

/// N_d: the most grid points within distance `d` of a grid point (itself included).
pub fn neighbourhood(grid: &Grid, d: f64) -> u64 {
    let reach = if d.is_finite() {
        (2.0 * d.floor() + 1.0).min(u64::MAX as f64) as u64
    } else {
        u64::MAX
    };
    grid.vars
        .iter()
        .filter(|v| !v.values.is_strings())
        .map(|v| reach.min(v.values.len().max(1)))
        .fold(1u64, u64::saturating_mul)
}

/// How many ranked points the sweep keeps: `top` without `distinct`, else `top`·N_d (see the
/// module header), twice that with `refine` (the starts that refill the list where refined
/// points merge or come within `distinct` of each other), at most the grid's size and at least
/// `top`; 0 without `[select]`.
pub fn candidate_capacity(scenario: &Scenario) -> usize {
    let Some(sel) = &scenario.select else {
        return 0;
    };
    let n = if sel.distinct <= 0.0 {
        1
    } else {
        neighbourhood(&scenario.grid, sel.distinct)
    };
    let n = n
        .saturating_mul(sel.top as u64)
        .saturating_mul(if sel.refine { 2 } else { 1 })
        .min(scenario.len());
    usize::try_from(n).unwrap_or(usize::MAX).max(sel.top)
}

/// The greedy rule of `distinct` over points in rank order, given by their positions: the
/// indices (into `positions`) of the points that enter, at most `top`.
pub fn greedy(grid: &Grid, d: f64, positions: &[Vec<f64>], top: usize) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::with_capacity(top.min(positions.len()));
    for (i, p) in positions.iter().enumerate() {
        if kept.len() >= top {
            break;
        }
        if kept.iter().all(|&k| distance(grid, &positions[k], p) > d) {
            kept.push(i);
        }
    }
    kept
}

/// The variables (indices) on whose smallest or largest value the point `vars` lies; only
/// numeric variables of more than one value count.
pub fn on_border(grid: &Grid, vars: &[f64]) -> Vec<usize> {
    grid.vars
        .iter()
        .zip(vars)
        .enumerate()
        .filter(|(_, (var, &v))| {
            if !is_numeric_and_varied(&var.values) {
                return false;
            }
            let (lo, hi) = match &var.values {
                SweepValues::Range { from, to, .. } => (from.min(*to), from.max(*to)),
                SweepValues::Numbers(list) => {
                    let s = sorted_distinct(list);
                    (s[0], s[s.len() - 1])
                }
                _ => return false,
            };
            v == lo || v == hi
        })
        .map(|(k, _)| k)
        .collect()
}

/// The `on_border` field: the names of [`on_border`]'s variables joined by `;`.
pub fn border_field(grid: &Grid, vars: &[f64]) -> String {
    on_border(grid, vars)
        .iter()
        .map(|&k| grid.vars[k].name.as_str())
        .collect::<Vec<_>>()
        .join(";")
}

/// One row of the final best list.
#[derive(Clone, Debug, PartialEq)]
pub struct BestEntry {
    /// The grid point (where refinement started from, with `refine`).
    pub index: u64,
    /// The variable values of the row (refined where refinement moved it).
    pub vars: Vec<f64>,
    /// The `[select]` objective there.
    pub score: f64,
    /// λ_min in SI units there.
    pub lambda_min: f64,
    /// With `refine`: whether refinement moved the point (`None` without `refine`).
    pub refined: Option<bool>,
    /// The distance of `distinct` to the nearest better row of the list (`None` on the first
    /// row, or where every better row differs in a string variable).
    pub steps_to_better: Option<f64>,
    /// The CSV row without `rank`: the sweep columns, `refined` with `refine`, `on_border`,
    /// `steps_to_better` with `distinct`, and its newline.
    pub row: Vec<u8>,
}

/// The best-list header: `rank`, the sweep columns, `refined` (with `refine`), `on_border`,
/// and `steps_to_better` (with `distinct` > 0).
pub fn best_header(scenario: &Scenario) -> Vec<u8> {
    let mut h = header_line(scenario, true);
    if h.last() == Some(&b'\n') {
        h.pop();
    }
    let sel = scenario.select.as_ref();
    if sel.is_some_and(|s| s.refine) {
        h.extend_from_slice(b",refined");
    }
    h.extend_from_slice(b",on_border");
    if sel.is_some_and(|s| s.distinct > 0.0) {
        h.extend_from_slice(b",steps_to_better");
    }
    h.push(b'\n');
    h
}

/// The whole best-list CSV (header and rows, ranked from 1).
pub fn best_csv(scenario: &Scenario, list: &[BestEntry]) -> Vec<u8> {
    let mut bytes = best_header(scenario);
    let mut itoa = itoa::Buffer::new();
    for (rank, r) in list.iter().enumerate() {
        bytes.extend_from_slice(itoa.format(rank + 1).as_bytes());
        bytes.push(b',');
        bytes.extend_from_slice(&r.row);
    }
    bytes
}

/// How the list is formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListKind {
    /// The best list of a run over the whole grid (or of one part run alone).
    Final,
    /// The list of one shard of several (`--shard K/N`, N > 1) with `distinct` and without
    /// `refine`: the shard's candidates (up to [`candidate_capacity`] rows), not yet thinned by
    /// `distinct`, so that `merge-best` applies the rule to the union of the shards' candidates
    /// and gets exactly the list of one run over the whole grid.
    ShardCandidates,
}

/// Whether a shard's list holds its candidates ([`ListKind::ShardCandidates`]).
pub fn shard_list_kind(scenario: &Scenario, shards: u64) -> ListKind {
    match &scenario.select {
        Some(s) if shards > 1 && s.distinct > 0.0 && !s.refine => ListKind::ShardCandidates,
        _ => ListKind::Final,
    }
}

/// The final best list from the sweep's ranked candidates (best first, as
/// [`crate::run::sweep::SweepSummary::best`] holds them): `distinct` applied, rows written for the
/// points that enter (a candidate kept without its row is evaluated again), refined and thinned
/// again with `refine`, and the `on_border` (and `steps_to_better`) fields appended.
pub fn best_list(scenario: &Scenario, candidates: &[Ranked], kind: ListKind) -> Vec<BestEntry> {
    best_list_until(scenario, candidates, kind, &|| false).unwrap_or_default()
}

/// [`best_list`], asking `stop` between the points refinement evaluates (and between their
/// robust perturbations): `None` once it says true.
pub fn best_list_until(
    scenario: &Scenario,
    candidates: &[Ranked],
    kind: ListKind,
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<Vec<BestEntry>> {
    let Some(sel) = &scenario.select else {
        return Some(Vec::new());
    };
    let grid = &scenario.grid;
    let n = grid.vars.len();
    let d = sel.distinct;
    // The grid points that enter (with `refine`: the order in which they are refined), ranked.
    let chosen: Vec<&Ranked> = if d > 0.0 && kind == ListKind::Final {
        let positions: Vec<Vec<f64>> = candidates
            .iter()
            .map(|r| {
                let mut p = vec![0.0; n];
                index_positions(grid, r.index, &mut p);
                p
            })
            .collect();
        let top = if sel.refine { usize::MAX } else { sel.top };
        greedy(grid, d, &positions, top)
            .into_iter()
            .map(|i| &candidates[i])
            .collect()
    } else {
        candidates.iter().collect()
    };
    let mut entries: Vec<BestEntry> = if sel.refine {
        refined_list(scenario, &chosen, d, sel.top, stop)?
            .into_iter()
            .map(|p| BestEntry {
                index: p.start,
                vars: p.vars,
                score: p.score,
                lambda_min: p.lambda_min,
                refined: Some(p.moved),
                steps_to_better: None,
                row: p.row,
            })
            .collect()
    } else {
        let mut ev: Option<PointEvaluator<'_>> = None;
        chosen
            .into_iter()
            .map(|r| {
                let mut row = r.row.clone();
                if row.is_empty() {
                    let ev = ev.get_or_insert_with(|| PointEvaluator::new(scenario));
                    ev.evaluate(r.index);
                    write_row(
                        &mut row,
                        scenario,
                        r.index,
                        ev.vars(),
                        ev.analysis(),
                        ev.detail(),
                    );
                }
                let mut vars = vec![0.0; n];
                grid.point(r.index, &mut vars);
                BestEntry {
                    index: r.index,
                    vars,
                    score: r.score,
                    lambda_min: r.lambda_min,
                    refined: None,
                    steps_to_better: None,
                    row,
                }
            })
            .collect()
    };
    let positions: Vec<Vec<f64>> = entries
        .iter()
        .map(|e| {
            let mut q = vec![0.0; n];
            value_positions(grid, &e.vars, &mut q);
            q
        })
        .collect();
    for (i, e) in entries.iter_mut().enumerate() {
        let nearest = positions[..i]
            .iter()
            .map(|p| distance(grid, p, &positions[i]))
            .fold(f64::INFINITY, f64::min);
        e.steps_to_better = nearest.is_finite().then_some(nearest);
        if e.row.last() == Some(&b'\n') {
            e.row.pop();
        }
        e.row.push(b',');
        e.row
            .extend_from_slice(border_field(grid, &e.vars).as_bytes());
        if d > 0.0 {
            e.row.push(b',');
            if let Some(s) = e.steps_to_better {
                e.row
                    .extend_from_slice(zmij::Buffer::new().format_finite(s).as_bytes());
            }
        }
        e.row.push(b'\n');
    }
    Some(entries)
}

/// The refined list: the starts (grid points in rank order; with `distinct`, those its greedy
/// rule accepts) refined best first, the first `top` of them and then, while the refined
/// ranking (thinned again by `distinct` when `d > 0`) holds fewer than `top` points because
/// refined points merged or came within `d` of each other, as many more as it lacks, until it
/// is full or the starts run out.
fn refined_list<'a>(
    scenario: &'a Scenario,
    starts: &[&Ranked],
    d: f64,
    top: usize,
    stop: &'a (dyn Fn() -> bool + Sync),
) -> Option<Vec<RefinedPoint>> {
    let grid = &scenario.grid;
    let mut refiner = Refiner::new(scenario).with_stop(stop);
    let mut list: Vec<RefinedPoint> = Vec::new();
    let mut next = 0;
    while list.len() < top && next < starts.len() {
        let upto = (next + (top - list.len())).min(starts.len());
        for r in &starts[next..upto] {
            refiner.add(r);
            if stop() {
                return None;
            }
        }
        next = upto;
        let ranked = refiner.ranked();
        list = if d > 0.0 {
            let positions: Vec<Vec<f64>> = ranked
                .iter()
                .map(|p| {
                    let mut q = vec![0.0; grid.vars.len()];
                    value_positions(grid, &p.vars, &mut q);
                    q
                })
                .collect();
            greedy(grid, d, &positions, top)
                .into_iter()
                .map(|i| ranked[i].clone())
                .collect()
        } else {
            ranked.into_iter().take(top).collect()
        };
    }
    Some(list)
}

/// The final best list of a run over the whole grid, as `sweep` writes it: evaluates every
/// grid point on `threads` workers (`None`: all cores) without writing a table, keeps the
/// candidates `distinct` needs ([`candidate_capacity`]) and applies [`best_list`]. The one
/// path behind `analyze --rank`, `--best` and Python's `Scenario.best`.
pub fn best_list_of_grid(
    scenario: &Scenario,
    threads: Option<std::num::NonZeroUsize>,
    progress: &dyn Progress,
) -> Result<Vec<BestEntry>, SweepError> {
    let opts = SweepOptions {
        threads,
        shard: Shard::ALL,
        skip: 0,
        csv: false,
        top: candidate_capacity(scenario),
        rows: scenario.select.as_ref().is_none_or(|s| s.distinct <= 0.0),
    };
    let summary = crate::run::sweep::run(scenario, &opts, &mut std::io::sink(), progress)?;
    let stop = || progress.stop_requested();
    best_list_until(scenario, &summary.best, ListKind::Final, &stop).ok_or(SweepError::Stopped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SweepVar;

    fn grid() -> Grid {
        Grid {
            vars: vec![
                SweepVar {
                    name: "a".into(),
                    values: SweepValues::Range {
                        from: 0.1,
                        to: 1.0,
                        steps: 10,
                    },
                },
                SweepVar {
                    name: "b".into(),
                    values: SweepValues::Numbers(vec![3.0, 1.0, 2.0, 10.0]),
                },
                SweepVar {
                    name: "m".into(),
                    values: SweepValues::Modes(vec![
                        crate::mechanics::contact::ContactMode::Rolling,
                        crate::mechanics::contact::ContactMode::Sliding,
                    ]),
                },
                SweepVar {
                    name: "one".into(),
                    values: SweepValues::Range {
                        from: 5.0,
                        to: 5.0,
                        steps: 1,
                    },
                },
            ],
        }
    }

    #[test]
    fn positions_are_grid_steps_and_list_places_in_ascending_order() {
        let g = grid();
        let a = &g.vars[0].values;
        // 0.1 + 0.9·3/9 rounds to 0.4000000000000001: still exactly 3 steps.
        assert_eq!(position(a, a.value(3)), 3.0);
        assert_eq!(position(a, 0.4), 3.0);
        assert!((position(a, 0.45) - 3.5).abs() < 1e-12);
        let b = &g.vars[1].values;
        assert_eq!(position(b, 3.0), 2.0);
        assert_eq!(position(b, 10.0), 3.0);
        assert_eq!(position(b, 1.0), 0.0);
        assert!((position(b, 6.5) - 2.5).abs() < 1e-12);
        assert_eq!(position(&g.vars[3].values, 5.0), 0.0);
        let mut p = vec![0.0; 4];
        // Index of (a = 0.3, b = 10, m = sliding): digits [2, 3, 1, 0]; b = 10 is place 3.
        index_positions(&g, ((2 * 4 + 3) * 2 + 1) as u64, &mut p);
        assert_eq!(p, vec![2.0, 3.0, 1.0, 0.0]);
    }

    #[test]
    fn distance_is_the_largest_step_count_and_strings_must_agree() {
        let g = grid();
        assert_eq!(
            distance(&g, &[1.0, 0.0, 0.0, 0.0], &[4.0, 2.0, 0.0, 0.0]),
            3.0
        );
        assert_eq!(
            distance(&g, &[1.0, 0.0, 0.0, 0.0], &[1.0, 0.0, 1.0, 0.0]),
            f64::INFINITY
        );
        // a: min(7, 10) values within 3 steps, b: min(7, 4); the mode must be equal.
        assert_eq!(neighbourhood(&g, 3.0), 28);
        assert_eq!(neighbourhood(&g, 0.5), 1);
        assert_eq!(neighbourhood(&g, 0.0), 1);
    }

    #[test]
    fn greedy_keeps_a_point_whose_better_neighbour_was_rejected() {
        let g = Grid {
            vars: vec![SweepVar {
                name: "a".into(),
                values: SweepValues::Range {
                    from: 0.0,
                    to: 9.0,
                    steps: 10,
                },
            }],
        };
        // Ranked: 5, 6 (near 5: out), 7 (near 6 only: in, 6 is not in the list), 4 (out).
        let p: Vec<Vec<f64>> = [5.0, 6.0, 7.0, 4.0, 0.0].iter().map(|&x| vec![x]).collect();
        assert_eq!(greedy(&g, 1.0, &p, 10), vec![0, 2, 4]);
        assert_eq!(greedy(&g, 1.0, &p, 2), vec![0, 2]);
        assert_eq!(greedy(&g, 0.0, &p, 10), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn border_is_the_smallest_or_largest_value_of_a_varied_numeric_variable() {
        let g = grid();
        assert_eq!(on_border(&g, &[0.1, 2.0, 1.0, 5.0]), vec![0]);
        assert_eq!(on_border(&g, &[0.5, 10.0, 0.0, 5.0]), vec![1]);
        assert_eq!(border_field(&g, &[1.0, 1.0, 0.0, 5.0]), "a;b");
        assert_eq!(border_field(&g, &[0.5, 2.0, 0.0, 5.0]), "");
    }
}
