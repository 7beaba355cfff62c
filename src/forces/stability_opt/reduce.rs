//! Setting the problem up in internal-force coordinates: fixed variables and the rows
//! that bound a single variable folded into the bounds, the equilibrium rows eliminated by an
//! orthonormal null-space basis (`Reduced`), rows normalised. Forces in N, scaled by F.

use super::*;

/// Fixes the variables whose bounds meet (within `ROW_TOL` of the force scale `f`) and folds
/// every row of G that, with the fixed variables substituted by their values, bounds a single
/// free variable into that variable's bounds (the tighter bound is kept); repeated until a pass
/// fixes and folds nothing more. `None` where the bounds cross (infeasible).
///
/// The case this is for is a set normal push (`push`, a clamp: `grip = limit = F`, so λ_i is
/// fixed): its cone rows `±γ_i − μ_i λ_i ≤ 0` become `|γ_i| ≤ μ_i F`, which are γ_i's own box
/// rows `±γ_i ≤ μ_i·limit_i` again (limit_i = F). Left as rows of their own, each of these
/// bounds entered the barrier twice; where the optimum has the clamp at the edge of its cone
/// (that bound active with a small multiplier), the doubled barrier term kept the centres
/// further from it than [`ACTIVE_SLACK`], the certificate was polished without it and its gap
/// stayed above [`GAP_TOL`]: `maximize` said `SolverFailed` (24 of the 14,400 points of
/// `scenarios/fixture_bracket.toml`, 143 of 149 feasible points of the grip sweep in
/// `tests/max_stability_clamp.rs`), and the wiring answered with a local optimum without a
/// bound. Folded, each bound is one row. The set of admissible forces is the same, and the
/// certificate stays valid with the tightened box: every admissible f lies in it. Without a
/// fixed variable no row of [`ForcePolytope::with_bounds`] bounds a single variable, and
/// nothing changes.
pub(super) fn fold_bounds(p: &ForcePolytope, f: f64) -> Option<Folded> {
    let n = p.n;
    let mut out = Folded {
        fixed: vec![None; n],
        lo: p.lo.clone(),
        hi: p.hi.clone(),
        folded: vec![false; p.h.len()],
    };
    loop {
        let mut more = false;
        for k in 0..n {
            let (lo, hi) = (out.lo[k] / f, out.hi[k] / f);
            if lo > hi + INFEASIBILITY_TOL {
                return None;
            }
            if out.fixed[k].is_none() && hi - lo <= ROW_TOL {
                out.fixed[k] = Some(0.5 * (out.lo[k] + out.hi[k]));
                more = true;
            }
        }
        for (i, (row, &h)) in p.g.chunks(n).zip(&p.h).enumerate() {
            if out.folded[i] {
                continue;
            }
            // `a_k f_k ≤ h − Σ_fixed a_j v_j` where k is the only free variable of the row.
            let mut free = None;
            let mut rhs = h;
            let mut single = true;
            for (k, &a) in row.iter().enumerate() {
                if a == 0.0 {
                    continue;
                }
                match out.fixed[k] {
                    Some(v) => rhs -= a * v,
                    None if free.is_none() => free = Some((k, a)),
                    None => single = false,
                }
            }
            let Some((k, a)) = free.filter(|_| single) else {
                continue;
            };
            let bound = rhs / a;
            if !bound.is_finite() {
                continue;
            }
            if a > 0.0 {
                out.hi[k] = out.hi[k].min(bound);
            } else {
                out.lo[k] = out.lo[k].max(bound);
            }
            out.folded[i] = true;
            // The tightened bounds are checked (and may fix k) on the next pass.
            more = true;
        }
        if !more {
            return Some(out);
        }
    }
}

pub(super) fn reduce(p: &ForcePolytope, b0: &Mat3, bk: &[Mat3]) -> Setup {
    let n = p.n;
    let valid = p.a.len().is_multiple_of(n.max(1))
        && p.a.len() / n.max(1) == p.b.len()
        && p.g.len() == p.h.len() * n
        && p.lo.len() == n
        && p.hi.len() == n
        && bk.len() == n
        && n > 0;
    if !valid {
        return Setup::Failed;
    }
    let all_finite =
        p.a.iter()
            .chain(&p.b)
            .chain(&p.g)
            .chain(&p.h)
            .chain(&p.lo)
            .chain(&p.hi)
            .all(|v| v.is_finite())
            && b0
                .iter()
                .chain(bk.iter().flat_map(|m| m.iter()))
                .all(|v| v.is_finite());
    if !all_finite {
        return Setup::Failed;
    }
    let fscale =
        p.lo.iter()
            .chain(&p.hi)
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
    let f = fscale;
    // Fixed variables, the box check, and the rows of G folded into the bounds.
    let Some(Folded {
        fixed,
        lo: box_lo,
        hi: box_hi,
        folded,
    }) = fold_bounds(p, f)
    else {
        return Setup::Infeasible;
    };
    // Equality rows (normalised): A's rows, then one per fixed variable.
    let mut eq: Vec<(Vec<f64>, f64)> = Vec::new();
    for (row, &b) in p.a.chunks(n).zip(&p.b) {
        let len = dot(row, row).sqrt();
        if len == 0.0 {
            if (b / f).abs() > INFEASIBILITY_TOL {
                return Setup::Infeasible;
            }
            continue;
        }
        eq.push((row.iter().map(|v| v / len).collect(), b / f / len));
    }
    let a_rows = eq.len();
    for (k, v) in fixed.iter().enumerate() {
        if let Some(v) = v {
            let mut row = vec![0.0; n];
            row[k] = 1.0;
            eq.push((row, v / f));
        }
    }
    // Gram–Schmidt (twice) over the rows: orthonormal q_j and x0 = Σ c_j q_j solving them all.
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut arank = 0;
    let mut x0 = vec![0.0; n];
    for (idx, (row, rhs)) in eq.iter().enumerate() {
        let mut v = row.clone();
        for _ in 0..2 {
            for qj in &q {
                let c = dot(&v, qj);
                for (vi, qi) in v.iter_mut().zip(qj) {
                    *vi -= c * qi;
                }
            }
        }
        let len = dot(&v, &v).sqrt();
        if len > 1e-9 {
            v.iter_mut().for_each(|x| *x /= len);
            // Fix x0 along the new direction so that this row holds.
            let c = (rhs - dot(row, &x0)) / dot(row, &v);
            for (xi, vi) in x0.iter_mut().zip(&v) {
                *xi += c * vi;
            }
            q.push(v);
            if idx < a_rows {
                arank += 1;
            }
        }
    }
    // Dependent rows must hold at x0.
    for (row, rhs) in &eq {
        if (dot(row, &x0) - rhs).abs() > INFEASIBILITY_TOL {
            return Setup::Infeasible;
        }
    }
    let arows: Vec<f64> = q[..arank].iter().flatten().copied().collect();
    // Null-space basis: complete q with unit vectors, largest residual first.
    let d = n - q.len();
    let mut basis_cols: Vec<Vec<f64>> = Vec::with_capacity(d);
    let mut used = vec![false; n];
    for _ in 0..d {
        let mut best: Option<(f64, usize, Vec<f64>)> = None;
        for k in (0..n).filter(|&k| !used[k]) {
            let mut v = vec![0.0; n];
            v[k] = 1.0;
            for _ in 0..2 {
                for qj in q.iter().chain(&basis_cols) {
                    let c = dot(&v, qj);
                    for (vi, qi) in v.iter_mut().zip(qj) {
                        *vi -= c * qi;
                    }
                }
            }
            let len = dot(&v, &v).sqrt();
            if best.as_ref().is_none_or(|b| len > b.0) {
                best = Some((len, k, v));
            }
        }
        let Some((len, k, mut v)) = best else {
            return Setup::Failed;
        };
        if len < 1e-6 {
            return Setup::Failed;
        }
        used[k] = true;
        v.iter_mut().for_each(|x| *x /= len);
        basis_cols.push(v);
    }
    let mut basis = vec![0.0; n * d];
    for (j, col) in basis_cols.iter().enumerate() {
        for k in 0..n {
            basis[k * d + j] = col[k];
        }
    }
    // Inequality rows in y.
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    let mut src = Vec::new();
    let mut push = |a: &[f64], h: f64, s: Source| -> bool {
        let alen = dot(a, a).sqrt();
        let mut g = vec![0.0; d];
        for (j, gj) in g.iter_mut().enumerate() {
            *gj = (0..n).map(|k| a[k] * basis[k * d + j]).sum();
        }
        let r = h / f - dot(a, &x0);
        let rho = dot(&g, &g).sqrt();
        if rho <= ROW_TOL * alen.max(1.0) {
            return r >= -INFEASIBILITY_TOL * alen.max(1.0);
        }
        rows.extend(g.iter().map(|v| v / rho));
        rhs.push(r / rho);
        src.push((s, rho));
        true
    };
    for (i, (row, &h)) in p.g.chunks(n).zip(&p.h).enumerate() {
        if !folded[i] && !push(row, h, Source::G(i)) {
            return Setup::Infeasible;
        }
    }
    for k in (0..n).filter(|&k| fixed[k].is_none()) {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        if !push(&e, box_hi[k], Source::Hi(k)) {
            return Setup::Infeasible;
        }
        e[k] = -1.0;
        if !push(&e, -box_lo[k], Source::Lo(k)) {
            return Setup::Infeasible;
        }
    }
    // LMI in y, scaled by β.
    let mut c0 = *b0;
    for k in 0..n {
        c0 += bk[k] * (f * x0[k]);
    }
    let mut cj = vec![Mat3::zeros(); d];
    for (j, c) in cj.iter_mut().enumerate() {
        for k in 0..n {
            *c += bk[k] * (f * basis[k * d + j]);
        }
    }
    let bscale = (c0.amax() + bk.iter().map(|b| f * b.amax()).sum::<f64>()).max(f64::MIN_POSITIVE);
    c0 /= bscale;
    cj.iter_mut().for_each(|c| *c /= bscale);
    Setup::Ok(Box::new(Reduced {
        n,
        d,
        fscale,
        bscale,
        x0,
        basis,
        arows,
        fixed,
        lo: box_lo,
        hi: box_hi,
        rows,
        rhs,
        src,
        c0,
        cj,
    }))
}

impl Reduced {
    /// The forces (N) at y, with fixed variables exactly at their values.
    pub(super) fn forces(&self, y: &[f64]) -> Vec<f64> {
        let d = self.d;
        (0..self.n)
            .map(|k| match self.fixed[k] {
                Some(v) => v,
                None => {
                    self.fscale
                        * (self.x0[k] + (0..d).map(|j| self.basis[k * d + j] * y[j]).sum::<f64>())
                }
            })
            .collect()
    }

    pub(super) fn lmi(&self, y: &[f64]) -> Mat3 {
        let mut c = self.c0;
        for (cj, &v) in self.cj.iter().zip(y) {
            c += cj * v;
        }
        c
    }
}
