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
//! local maximum along every variable.
//!
//! Ridges: λ_min falls off linearly on both sides of a curve where the assigned forces change
//! branch (or two eigenvalues cross). Where such a ridge runs obliquely to the variables, every
//! coordinate line search from a point on it falls, and coordinate search stops wherever it
//! first met the ridge (6e-6 below the maximum, relative, on the ellipse of
//! `tests/refine.rs`). So once the cycles converge, every variable is tested for a kink
//! (`on_kink`: the drop a step away is twice the drop half a step away, not four times), each
//! pair of variables with a kinked one for a rise in their plane (`rises_obliquely`), and
//! where it rises the pair is maximised together (`pair_search`): Brent over one variable,
//! each trial scored by Brent's maximum over the other, which lands on the ridge, so the outer
//! search climbs along it; then the cycles start again. With two variables that is the box's
//! local maximum to the 1e-9 of a smooth one; with more, pairs are cycled (block ascent along
//! the ridge), which can stop where several ridges meet. A pair search costs a few thousand
//! evaluations and the tests a few dozen per converged point (the pair test takes its four
//! axis points from the kink tests): on the shipped fixtures and hands with `refine` (their
//! optima on the borders of their boxes or off any ridge, so no pair search runs and the lists
//! are those of line searches alone) the tests are 5.7–7.5 % of the refinement's evaluations
//! (368 of 6,274 for the 15 starts of `cam_hand`, 450 of 7,915 for the 30 of
//! `fixture_bracket`).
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
//! climbs without the 1e-9 guarantee of a smooth maximum (by the cycles of line searches alone:
//! each evaluation there is a set of perturbed points, too many for the pair searches).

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

/// At most this many rounds of pair searches along ridges per point (each after the line
/// searches have converged).
const MAX_RIDGE_CYCLES: usize = 20;

/// The step (a fraction of the variable's search interval) at which [`on_kink`] compares the
/// objective's drop with the drop at half the step.
const KINK_STEP: f64 = 1e-4;

/// A drop at the full step below this multiple of the drop at half the step is linear: a kink
/// (a smooth maximum gives 4, a kink 2).
const KINK_RATIO: f64 = 3.0;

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
    // The ranking's score: the objective, or `robust_objective` with `robust`.
    let mut score = |x: &[f64]| {
        scenario
            .rank_score(ev.evaluate_values(x))
            .unwrap_or(f64::NEG_INFINITY)
    };
    // Ridges are followed for the objectives that promise the local maximum (not for a robust
    // score, whose every evaluation is a set of perturbed points; the contract waives it).
    let ridges = intervals.len() >= 2 && scenario.robust().is_none();
    let mut best = f0;
    let mut ridge_rounds = 0;
    for _ in 0..MAX_CYCLES {
        let before = best;
        best = coordinate_cycle(&mut score, vars, &intervals, best);
        let tol = CYCLE_TOL * best.abs().max(f64::MIN_POSITIVE);
        if best - before > tol {
            continue;
        }
        // The line searches have converged: a ridge is all that can still rise.
        if !ridges || ridge_rounds == MAX_RIDGE_CYCLES {
            break;
        }
        ridge_rounds += 1;
        let before = best;
        let kinks: Vec<Kink> = intervals
            .iter()
            .map(|&(k, iv)| on_kink(&mut score, vars, k, iv, best))
            .collect();
        // The kink tests' one-sided rises are the pair tests' axis points while the point
        // has not moved (the evaluations are pure: reusing them changes nothing).
        let mut moved = false;
        for p in 0..intervals.len() {
            for q in p + 1..intervals.len() {
                if !(kinks[p].kinked || kinks[q].kinked) {
                    continue;
                }
                let axes = (!moved).then(|| {
                    let ([pi, mi], [pj, mj]) = (kinks[p].rises, kinks[q].rises);
                    [pi, pj, mi, mj]
                });
                if rises_obliquely(&mut score, vars, intervals[p], intervals[q], best, axes) {
                    let reached = pair_search(&mut score, vars, intervals[p], intervals[q], best);
                    moved |= reached > best;
                    best = reached;
                }
            }
        }
        if best - before <= tol {
            break;
        }
    }
    best
}

/// One cycle of line searches, one variable after the other; returns the objective reached.
fn coordinate_cycle(
    score: &mut dyn FnMut(&[f64]) -> f64,
    vars: &mut [f64],
    intervals: &[(usize, (f64, f64))],
    mut best: f64,
) -> f64 {
    let mut trial = vars.to_vec();
    for &(k, (a, b)) in intervals {
        trial.copy_from_slice(vars);
        let mut f = |t: f64| {
            trial[k] = t;
            score(&trial)
        };
        let (t, ft) = brent_max(&mut f, a, b, vars[k], best);
        if ft > best {
            vars[k] = t;
            best = ft;
        }
    }
    best
}

/// Whether the objective has a kink across variable `k` at `vars` (where it is `f`): it falls
/// off linearly rather than quadratically on both sides inside the interval: on the side that
/// falls least, the drop at a step of [`KINK_STEP`] of the interval is less than
/// [`KINK_RATIO`] times the drop at half that step (and that drop is above rounding). A line search cannot leave such a point along `k`, but
/// the objective may still rise along a ridge that runs obliquely to the coordinates.
fn on_kink(
    score: &mut dyn FnMut(&[f64]) -> f64,
    vars: &[f64],
    k: usize,
    (a, b): (f64, f64),
    f: f64,
) -> Kink {
    let h = KINK_STEP * (b - a);
    let mut trial = vars.to_vec();
    let mut drop = |t: f64| -> Option<f64> {
        (a..=b).contains(&t).then(|| {
            trial[k] = t;
            f - score(&trial)
        })
    };
    let x = vars[k];
    // The side that falls least (a side outside the interval does not count).
    let least = |d: [Option<f64>; 2]| d.into_iter().flatten().reduce(f64::min);
    let full = [drop(x + h), drop(x - h)];
    let rises = full.map(|d| d.map(|d| -d));
    let (Some(full), Some(half)) = (least(full), least([drop(x + 0.5 * h), drop(x - 0.5 * h)]))
    else {
        return Kink {
            kinked: false,
            rises,
        };
    };
    // Linear: full = 2·half; quadratic: full = 4·half. Drops at rounding level say nothing.
    let noise = 1e-13 * f.abs().max(f64::MIN_POSITIVE);
    Kink {
        kinked: half > noise && full.is_finite() && full < KINK_RATIO * half,
        rises,
    }
}

/// What [`on_kink`] found across one variable.
struct Kink {
    /// Whether the objective has a kink across the variable.
    kinked: bool,
    /// The rises (negative: drops) of the objective a step of [`KINK_STEP`] of the interval
    /// up and down the variable, `None` outside the interval.
    rises: [Option<f64>; 2],
}

/// Whether the objective rises from `vars` (where it is `f`) along some direction in the plane
/// of the variables of `p` and `q`, which their line searches cannot see: it is evaluated a
/// step of [`KINK_STEP`] of the intervals away in 16 directions, then along the steepest ascent
/// of the ridge model `f + min(g1·d, g2·d)` whose two gradients are read off the four one-sided
/// slopes along the variables (paired by the slope along their diagonal), at that step and at
/// a sixteenth of it. (The 16 directions miss an ascent in a cone narrower than π/8, as on a
/// sharp ridge that rises slowly; the model's direction finds it.) `axes`, when given, holds
/// the rises already evaluated along +i, +j, −i and −j at that step (by [`on_kink`]).
fn rises_obliquely(
    score: &mut dyn FnMut(&[f64]) -> f64,
    vars: &[f64],
    (i, (ai, bi)): (usize, (f64, f64)),
    (j, (aj, bj)): (usize, (f64, f64)),
    f: f64,
    axes: Option<[Option<f64>; 4]>,
) -> bool {
    let noise = 1e-13 * f.abs().max(f64::MIN_POSITIVE);
    let mut trial = vars.to_vec();
    // The rise at `step` (a fraction of the intervals) along the unit direction (c, s), in
    // units of the intervals; `None` outside the box.
    let mut rise = |c: f64, s: f64, step: f64| -> Option<f64> {
        // A zero component leaves its variable as it is (−0 stays −0).
        let off = |v: f64, u: f64, w: f64| if u == 0.0 { v } else { v + step * u * w };
        let (x, y) = (off(vars[i], c, bi - ai), off(vars[j], s, bj - aj));
        ((ai..=bi).contains(&x) && (aj..=bj).contains(&y)).then(|| {
            trial[i] = x;
            trial[j] = y;
            score(&trial) - f
        })
    };
    let mut around = [None; 16];
    for (k, r) in around.iter_mut().enumerate() {
        // The axis directions exactly (cos(π/2) is 6e-17, not 0): they are on_kink's points.
        *r = match (k, axes) {
            (0 | 4 | 8 | 12, Some(axes)) => axes[k / 4],
            (0 | 4 | 8 | 12, None) => {
                let (c, s) = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][k / 4];
                rise(c, s, KINK_STEP)
            }
            _ => {
                let t = k as f64 * std::f64::consts::PI / 8.0;
                rise(t.cos(), t.sin(), KINK_STEP)
            }
        };
        if r.is_some_and(|r| r > noise) {
            return true;
        }
    }
    // One-sided slopes along +i, +j, −i, −j (directions 0, 4, 8, 12) and the diagonal (2).
    let [Some(pi), Some(pj), Some(mi), Some(mj), Some(diag)] = [0, 4, 8, 12, 2].map(|k| around[k])
    else {
        return false;
    };
    // The pieces' slopes along i are {pi, −mi} (the smaller one seen going up, the larger
    // going down), along j {pj, −mj}; along the diagonal the pairing (lo, lo)/(hi, hi) gives
    // (pi + pj)/√2, the other min(pi − mj, pj − mi)/√2.
    let same = (pi + pj) * std::f64::consts::FRAC_1_SQRT_2;
    let crossed = (pi - mj).min(pj - mi) * std::f64::consts::FRAC_1_SQRT_2;
    let (g1, g2) = if (diag - same).abs() <= (diag - crossed).abs() {
        ([pi, pj], [-mi, -mj])
    } else {
        ([pi, -mj], [-mi, pj])
    };
    // The steepest ascent of min(g1·d, g2·d): the shortest vector of the segment g1–g2.
    let e = [g2[0] - g1[0], g2[1] - g1[1]];
    let ee = e[0] * e[0] + e[1] * e[1];
    let t = if ee > 0.0 {
        (-(g1[0] * e[0] + g1[1] * e[1]) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let m = [g1[0] + t * e[0], g1[1] + t * e[1]];
    let n = m[0].hypot(m[1]);
    n > 0.0
        && [KINK_STEP, KINK_STEP / 16.0]
            .into_iter()
            .any(|step| rise(m[0] / n, m[1] / n, step).is_some_and(|r| r > noise))
}

/// Maximises over the two variables of `p` and `q` together, the others fixed: Brent's search
/// over q's interval, each trial value of q scored by the maximum over p's interval (a second
/// Brent search from p's current value). Where the objective has a ridge (a kink, such as a
/// change of the forces' active constraints, along a curve oblique to both variables), the
/// inner search lands on the ridge and the outer one climbs along it, which coordinate search
/// cannot. Returns the objective reached and leaves the point in `vars` when it is better.
fn pair_search(
    score: &mut dyn FnMut(&[f64]) -> f64,
    vars: &mut [f64],
    (i, (ai, bi)): (usize, (f64, f64)),
    (j, (aj, bj)): (usize, (f64, f64)),
    best: f64,
) -> f64 {
    let mut trial = vars.to_vec();
    let xi0 = vars[i];
    let mut found = (vars[i], vars[j], best);
    let mut along = |xj: f64| -> f64 {
        trial[j] = xj;
        trial[i] = xi0;
        let start = score(&trial);
        let (xi, fi) = brent_max(
            &mut |xi| {
                trial[i] = xi;
                score(&trial)
            },
            ai,
            bi,
            xi0,
            start,
        );
        if fi > found.2 {
            found = (xi, xj, fi);
        }
        fi
    };
    let f0 = along(vars[j]);
    brent_max(&mut along, aj, bj, vars[j], f0);
    if found.2 > best {
        vars[i] = found.0;
        vars[j] = found.1;
    }
    found.2.max(best)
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

    #[test]
    fn the_pair_test_reuses_the_kink_tests_axis_points() {
        // A peak of kinks at (0.5, 0.5): every direction falls, so the pair test evaluates all
        // of its points.
        let ridge = |v: &[f64]| -(v[0] - v[1]).abs() - 0.1 * (v[0] + v[1] - 1.0).abs();
        let iv = (0.0, 1.0);
        let at = [0.5, 0.5];
        let f = ridge(&at);
        let seen = std::cell::RefCell::new(Vec::new());
        let mut score = |v: &[f64]| {
            seen.borrow_mut().push([v[0], v[1]]);
            ridge(v)
        };
        let kinks = [0, 1].map(|k| on_kink(&mut score, &at, k, iv, f));
        assert!(kinks.iter().all(|k| k.kinked));
        let axis_points = seen.take();
        let axes = [
            kinks[0].rises[0],
            kinks[1].rises[0],
            kinks[0].rises[1],
            kinks[1].rises[1],
        ];
        let with = rises_obliquely(&mut score, &at, (0, iv), (1, iv), f, Some(axes));
        let reused = seen.take();
        let without = rises_obliquely(&mut score, &at, (0, iv), (1, iv), f, None);
        let seen = seen.take();
        assert!(!with && !without);
        // Without the kink tests' rises the pair test evaluates their full-step points itself,
        // the same points bit for bit; with them it evaluates none of them.
        let full_steps: Vec<_> = axis_points.iter().filter(|p| seen.contains(p)).collect();
        assert_eq!(full_steps.len(), 4, "{axis_points:?} against {seen:?}");
        assert!(
            reused.iter().all(|p| !axis_points.contains(p)),
            "{reused:?}"
        );
        assert_eq!(seen.len(), reused.len() + 4);
    }
}
