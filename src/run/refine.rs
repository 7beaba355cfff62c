//! Local refinement of the best list (`[select] refine = true`): each ranked grid point is
//! polished by a deterministic local maximisation of the `[select]` objective over the numeric
//! sweep variables, each kept within one grid step of its start and inside the sweep's range;
//! string (contact-mode) variables keep their values.
//!
//! Units are those of the sweep variables (whatever the fields that use them take: metres,
//! radians, newtons, …); the objective is in its own units (weighted λ_min of D·H·D, Eq. 62 with
//! the weighting D of `[select] scale`). Frames do not enter: a point is its variable values.
//!
//! Method: Brent's derivative-free one-dimensional maximisation (golden-section search with
//! parabolic interpolation, R. P. Brent, "Algorithms for Minimization without Derivatives",
//! 1973, ch. 5, the `fmin` procedure) on each variable's interval, and for several variables
//! cyclic coordinate line searches repeated until a whole cycle raises the objective by no more
//! than 1e-12 relative. Each line search also tries its interval's two ends, so a maximum on the
//! border of the box (often where λ_min is largest in a sweep) is found exactly. A trial point
//! whose status is not `ok` (or whose objective is not finite) counts as −∞, the worst value; a
//! move is accepted only when it raises the objective strictly, so the refined value is never
//! below the start's. On a smooth maximum the objective is then within 1e-9 relative of the
//! local maximum along every variable; where λ_min has a kink that no coordinate direction
//! climbs (two eigenvalues crossing along a diagonal), coordinate search stops at the kink.
//!
//! Written here rather than taken from a crate: argmin's Brent and golden-section solvers work
//! on one variable through its `Executor` with boxed state and no way to seed the start point
//! or reuse the caller's evaluator buffers, and its Nelder–Mead has no box constraints; the
//! method is forty lines, evaluated with one [`PointEvaluator`] so that nothing is allocated per
//! trial point. Everything is sequential and depends only on the start point, so the refined
//! list is the same for any `--threads`.
//!
//! With `[select] robust` the maximised score is `robust_objective` ([`crate::run::robust`]), the
//! ranking's score ([`Scenario::rank_score`]): a piecewise function of the variables (its
//! minimum moves from one perturbation to another), which the same derivative-free search
//! climbs without the 1e-9 guarantee of a smooth maximum.

use crate::analysis::Analysis;
use crate::model::status::Status;
use crate::run::point::PointEvaluator;
use crate::run::row::{header_line, write_row};
use crate::run::sweep::Ranked;
use crate::scenario::{Objective, Scenario, SweepValues};

/// Two refined points whose variables all differ by at most this fraction of the variable's
/// grid step ([`same_point_tolerance`]) count as one. Refinement ends where a cycle no longer
/// raises the objective by 1e-12 (relative), which at a smooth maximum leaves the point
/// ~1e-9–1e-7 of a step from where another start ends (3.3e-9 in `s` on a step of 0.02 in the
/// cam study of `tests/refine_studies.rs`): a tolerance in absolute value (1e-9, before) listed one optimum twice.
pub const SAME_POINT: f64 = 1e-6;

/// Relative rise of the objective over one cycle of line searches below which the cycle stops.
const CYCLE_TOL: f64 = 1e-12;

/// At most this many cycles of line searches per point.
const MAX_CYCLES: usize = 100;

/// At most this many iterations of one Brent line search.
const MAX_ITER: usize = 200;

/// The value of `objective` for an analysed point: `None` where the point does not count
/// (status not `ok`, or no finite value). Greater is better. A new objective plugs in here.
pub fn objective_value(objective: Objective, a: &Analysis) -> Option<f64> {
    if a.status != Status::Ok {
        return None;
    }
    objective.score(a).filter(|v| v.is_finite())
}

/// The interval a variable may move in when it starts at its value number `digit`: one grid
/// step either side, inside the sweep's range (`None`: the variable keeps its value, being a
/// contact mode or a branch, or having a single value). A `Range` moves by `|to − from|/(steps − 1)`; a list
/// of numbers between the neighbours of its value in ascending order.
pub fn search_interval(values: &SweepValues, digit: u64) -> Option<(f64, f64)> {
    let (lo, hi) = match values {
        SweepValues::Modes(_) | SweepValues::Branches(_) => return None,
        SweepValues::Range { from, to, steps } => {
            if *steps < 2 {
                return None;
            }
            let h = (to - from).abs() / (*steps - 1) as f64;
            let x0 = values.value(digit);
            ((x0 - h).max(from.min(*to)), (x0 + h).min(from.max(*to)))
        }
        SweepValues::Numbers(list) => {
            let x0 = values.value(digit);
            let below = list
                .iter()
                .copied()
                .filter(|&v| v < x0)
                .fold(f64::NAN, f64::max);
            let above = list
                .iter()
                .copied()
                .filter(|&v| v > x0)
                .fold(f64::NAN, f64::min);
            (
                if below.is_nan() { x0 } else { below },
                if above.is_nan() { x0 } else { above },
            )
        }
    };
    (lo < hi).then_some((lo, hi))
}

/// How far apart (in the variable's units) two refined values may be and count as one:
/// [`SAME_POINT`] of the grid step, `|to − from|/(steps − 1)` for a range and the smallest gap
/// between distinct values for a list of numbers; 0 (equal values only) for a variable that
/// refinement does not move (a mode, a branch, a single value).
pub fn same_point_tolerance(values: &SweepValues) -> f64 {
    match values {
        SweepValues::Modes(_) | SweepValues::Branches(_) => 0.0,
        SweepValues::Range { from, to, steps } => {
            if *steps < 2 {
                0.0
            } else {
                SAME_POINT * (to - from).abs() / (*steps - 1) as f64
            }
        }
        SweepValues::Numbers(list) => {
            let mut sorted = list.clone();
            sorted.sort_by(f64::total_cmp);
            let gap = sorted
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&g| g > 0.0)
                .fold(f64::INFINITY, f64::min);
            if gap.is_finite() {
                SAME_POINT * gap
            } else {
                0.0
            }
        }
    }
}

/// Brent's maximisation of `f` on `[a, b]` from `x0` (inside, with `f(x0) = f0`), also trying
/// both ends. Returns the best point seen and its value; the start when nothing is strictly
/// better. `f` may return −∞ (a point that does not count).
pub fn brent_max(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64, x0: f64, f0: f64) -> (f64, f64) {
    // Brent's `fmin` on g = −f.
    const GOLD: f64 = 0.381_966_011_250_105_1; // (3 − √5)/2
    let (mut lo, mut hi) = (a, b);
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let (mut gx, mut gw, mut gv) = (-f0, -f0, -f0);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..MAX_ITER {
        let m = 0.5 * (lo + hi);
        let tol = 1e-11 * x.abs() + 1e-13 * (b - a);
        let tol2 = 2.0 * tol;
        if (x - m).abs() <= tol2 - 0.5 * (hi - lo) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol && gx.is_finite() && gw.is_finite() && gv.is_finite() {
            let r = (x - w) * (gx - gv);
            let mut q = (x - v) * (gx - gw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (lo - x) && p < q * (hi - x) {
                d = p / q;
                let u = x + d;
                if u - lo < tol2 || hi - u < tol2 {
                    d = if m >= x { tol } else { -tol };
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= m { lo - x } else { hi - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol {
            x + d
        } else {
            x + if d > 0.0 { tol } else { -tol }
        };
        let u = u.clamp(a, b);
        let gu = -f(u);
        if gu <= gx {
            if u >= x {
                lo = x;
            } else {
                hi = x;
            }
            (v, gv) = (w, gw);
            (w, gw) = (x, gx);
            (x, gx) = (u, gu);
        } else {
            if u < x {
                lo = u;
            } else {
                hi = u;
            }
            if gu <= gw || w == x {
                (v, gv) = (w, gw);
                (w, gw) = (u, gu);
            } else if gu <= gv || v == x || v == w {
                (v, gv) = (u, gu);
            }
        }
    }
    // The best of Brent's point, the ends and the start, the start winning ties.
    let mut best = (x0, f0);
    for (p, fp) in [(x, -gx), (a, f(a)), (b, f(b))] {
        if fp > best.1 {
            best = (p, fp);
        }
    }
    best
}

/// One refined point of the best list.
#[derive(Clone, Debug, PartialEq)]
pub struct RefinedPoint {
    /// The grid point it started from.
    pub start: u64,
    /// The refined variable values (one per sweep variable; a mode variable keeps its index).
    pub vars: Vec<f64>,
    /// The objective at [`RefinedPoint::vars`].
    pub score: f64,
    /// λ_min in SI units there.
    pub lambda_min: f64,
    /// Whether refinement moved any variable.
    pub moved: bool,
    /// Its best-list row without `rank`: the sweep columns, `index` = [`RefinedPoint::start`],
    /// then `refined`, with its newline.
    pub row: Vec<u8>,
}

/// The best-list header of a refined scenario: `rank`, the sweep columns, `refined`.
pub fn best_header(scenario: &Scenario) -> Vec<u8> {
    let mut h = header_line(scenario, true);
    if h.last() == Some(&b'\n') {
        h.pop();
    }
    h.extend_from_slice(b",refined\n");
    h
}

/// Maximises the objective from the variable values `vars` (those of grid point `start`) and
/// leaves the result in `vars`; returns the objective reached (`f0` when nothing is better).
fn refine_point(ev: &mut PointEvaluator<'_>, start: u64, vars: &mut [f64], f0: f64) -> f64 {
    let scenario = ev.scenario();
    let mut rest = start;
    let mut intervals: Vec<(usize, (f64, f64))> = Vec::new();
    let mut digits = vec![0u64; scenario.grid.vars.len()];
    for (k, var) in scenario.grid.vars.iter().enumerate().rev() {
        let n = var.values.len().max(1);
        digits[k] = rest % n;
        rest /= n;
    }
    for (k, var) in scenario.grid.vars.iter().enumerate() {
        if let Some(iv) = search_interval(&var.values, digits[k]) {
            intervals.push((k, iv));
        }
    }
    let mut trial = vars.to_vec();
    let mut best = f0;
    for _ in 0..MAX_CYCLES {
        let before = best;
        for &(k, (a, b)) in &intervals {
            trial.copy_from_slice(vars);
            let mut f = |t: f64| {
                trial[k] = t;
                // The ranking's score: the objective, or `robust_objective` with `robust`.
                scenario
                    .rank_score(ev.evaluate_values(&trial))
                    .unwrap_or(f64::NEG_INFINITY)
            };
            let (t, ft) = brent_max(&mut f, a, b, vars[k], best);
            if ft > best {
                vars[k] = t;
                best = ft;
            }
        }
        if best - before <= CYCLE_TOL * best.abs().max(f64::MIN_POSITIVE) {
            break;
        }
    }
    best
}

/// Refines the points of a best list one start at a time (best first, as the sweep ranks them)
/// and keeps the refined points: of refined points within [`same_point_tolerance`] of each
/// other in every variable only the better-ranked start (the one added first) is kept. Unmoved
/// points keep their row (with `refined` false); a start without its row is evaluated again.
/// [`crate::run::select::best_list`] adds starts until its list is full.
pub struct Refiner<'a> {
    scenario: &'a Scenario,
    ev: PointEvaluator<'a>,
    tolerance: Vec<f64>,
    kept: Vec<RefinedPoint>,
    vars: Vec<f64>,
}

impl<'a> Refiner<'a> {
    /// A refiner with no points yet.
    pub fn new(scenario: &'a Scenario) -> Self {
        let tolerance = scenario
            .grid
            .vars
            .iter()
            .map(|v| same_point_tolerance(&v.values))
            .collect();
        Refiner {
            scenario,
            ev: PointEvaluator::new(scenario),
            tolerance,
            kept: Vec::new(),
            vars: vec![0.0; scenario.grid.vars.len()],
        }
    }

    /// The refiner, its evaluations asking `stop` (see [`PointEvaluator::with_stop`]).
    #[must_use]
    pub fn with_stop(mut self, stop: &'a (dyn Fn() -> bool + Sync)) -> Self {
        self.ev = self.ev.with_stop(stop);
        self
    }

    /// Refines the start `r` (ranked after every start added before it); returns whether its
    /// refined point is kept (false: it reached a point already kept).
    pub fn add(&mut self, r: &Ranked) -> bool {
        self.scenario.grid.point(r.index, &mut self.vars);
        let start_vars = self.vars.clone();
        let score = refine_point(&mut self.ev, r.index, &mut self.vars, r.score);
        let vars = &self.vars;
        let moved = *vars != start_vars;
        if self.kept.iter().any(|p| {
            p.vars
                .iter()
                .zip(vars)
                .zip(&self.tolerance)
                .all(|((a, b), tol)| (a - b).abs() <= *tol)
        }) {
            return false;
        }
        let lambda_min = if moved {
            self.ev
                .evaluate_values(vars)
                .lambda_min()
                .unwrap_or(f64::NAN)
        } else {
            if r.row.is_empty() {
                self.ev.evaluate(r.index);
            }
            r.lambda_min
        };
        let mut row = if moved || r.row.is_empty() {
            let mut row = Vec::new();
            write_row(
                &mut row,
                self.scenario,
                r.index,
                self.ev.vars(),
                self.ev.analysis(),
                self.ev.detail(),
            );
            row
        } else {
            r.row.clone()
        };
        if row.last() == Some(&b'\n') {
            row.pop();
        }
        row.extend_from_slice(if moved { b",true\n" } else { b",false\n" });
        self.kept.push(RefinedPoint {
            start: r.index,
            vars: vars.clone(),
            score,
            lambda_min,
            moved,
            row,
        });
        true
    }

    /// The refined points kept so far, ranked again: by objective, best first, ties by start
    /// index.
    pub fn ranked(&self) -> Vec<RefinedPoint> {
        let mut kept = self.kept.clone();
        kept.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.start.cmp(&b.start)));
        kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_an_interior_and_a_border_maximum() {
        let mut f = |x: f64| -(x - 0.3).powi(2) + 2.0;
        let f0 = f(0.9);
        let (x, fx) = brent_max(&mut f, 0.0, 1.0, 0.9, f0);
        assert!((x - 0.3).abs() < 1e-7, "{x}");
        assert!((fx - 2.0).abs() <= 1e-12);
        let mut g = |x: f64| x;
        let (x, _) = brent_max(&mut g, 0.0, 1.0, 0.5, 0.5);
        assert_eq!(x, 1.0);
    }

    #[test]
    fn points_that_do_not_count_are_avoided() {
        let mut f = |x: f64| {
            if x > 0.5 {
                f64::NEG_INFINITY
            } else {
                x
            }
        };
        let (x, fx) = brent_max(&mut f, 0.0, 1.0, 0.1, 0.1);
        assert!(x <= 0.5 && x > 0.5 - 1e-9, "{x}");
        assert_eq!(fx, x);
    }

    #[test]
    fn points_count_as_one_within_a_millionth_of_the_step() {
        let r = SweepValues::Range {
            from: 0.9,
            to: 1.1,
            steps: 11,
        };
        assert!((same_point_tolerance(&r) - 2e-8).abs() < 1e-20);
        let n = SweepValues::Numbers(vec![3.0, 1.0, 1.5, 10.0, 1.5]);
        assert!((same_point_tolerance(&n) - 5e-7).abs() < 1e-20);
        let one = SweepValues::Range {
            from: 1.0,
            to: 1.0,
            steps: 1,
        };
        assert_eq!(same_point_tolerance(&one), 0.0);
        let modes = SweepValues::Modes(vec![crate::mechanics::contact::ContactMode::Rolling]);
        assert_eq!(same_point_tolerance(&modes), 0.0);
    }

    #[test]
    fn intervals_are_one_step_inside_the_range() {
        let r = SweepValues::Range {
            from: 1.0,
            to: 0.0,
            steps: 11,
        };
        let (a, b) = search_interval(&r, 0).unwrap();
        assert_eq!(b, 1.0);
        assert!((a - 0.9).abs() < 1e-15);
        let (a, b) = search_interval(&r, 5).unwrap();
        assert!((a - 0.4).abs() < 1e-15 && (b - 0.6).abs() < 1e-15);
        let n = SweepValues::Numbers(vec![3.0, 1.0, 2.0, 10.0]);
        assert_eq!(search_interval(&n, 0), Some((2.0, 10.0)));
        assert_eq!(search_interval(&n, 1), Some((1.0, 2.0)));
        let one = SweepValues::Range {
            from: 1.0,
            to: 1.0,
            steps: 1,
        };
        assert_eq!(search_interval(&one, 0), None);
        assert_eq!(
            search_interval(
                &SweepValues::Modes(vec![crate::mechanics::contact::ContactMode::Rolling]),
                0
            ),
            None
        );
    }
}
