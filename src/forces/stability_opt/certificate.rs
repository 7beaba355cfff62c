//! The optimality certificate of a barrier solution: a dual point of the LMI and the rows,
//! polished on the active set, whose dual value bounds the optimum from above (the gap).

use super::*;

/// Scaled slack below which a row counts as active for the polished certificate.
pub(super) const ACTIVE_SLACK: f64 = 1e-6;

/// The certified upper bound (SI units) from the centred phase-2 point z; the polishing steps
/// are skipped once the bound is at most `enough`.
pub(super) fn certificate(
    p: &ForcePolytope,
    b0: &Mat3,
    bk: &[Mat3],
    red: &Reduced,
    bar: &Barrier,
    z: &[f64],
    enough: f64,
) -> f64 {
    let n = red.n;
    let d = red.d;
    let Some(s) = bar.lmi_at(z) else {
        return f64::NAN;
    };
    let Some(ch) = s.cholesky() else {
        return f64::NAN;
    };
    // Z ∝ S⁻¹, made exactly symmetric, PSD and of unit trace.
    let sinv = ch.inverse();
    let sinv = (sinv + sinv.transpose()) * 0.5;
    let tr = sinv.trace();
    let e = crate::math::eigen::eigen_sym(&sinv);
    let mut zmat = Mat3::zeros();
    for k in 0..3 {
        let v = e.vector(k);
        zmat += v * v.transpose() * e.values[k].max(0.0);
    }
    let ztr = zmat.trace();
    if ztr.is_nan() || ztr <= 0.0 {
        return f64::NAN;
    }
    zmat /= ztr;
    // Row multipliers in SI units: z_i = β w_i / (ρ_i F), w_i = 1 / (slack_i tr S⁻¹) (the
    // centrality conditions divided by tr S⁻¹, which is τ at the exact centre).
    let mut zg = vec![0.0; p.h.len()];
    let mut zbox = vec![0.0; n];
    for (i, row) in red.rows.chunks(d).enumerate() {
        let slack = red.rhs[i] - dot(row, &z[..d]);
        let w = 1.0 / (slack * tr);
        let (srcs, rho) = red.src[i];
        let zi = (red.bscale * w / (rho * red.fscale)).max(0.0);
        match srcs {
            Source::G(r) => zg[r] = zi,
            Source::Hi(k) => zbox[k] += zi,
            Source::Lo(k) => zbox[k] -= zi,
        }
    }
    let c: Vec<f64> = bk.iter().map(|b| frob(&zmat, b)).collect();
    // q = c − Gᵀ z_G − z_box; p = its projection on the row space of A.
    let mut q = c.clone();
    for (row, &zi) in p.g.chunks(n).zip(&zg) {
        for k in 0..n {
            q[k] -= zi * row[k];
        }
    }
    let mut qb = q.clone();
    for k in 0..n {
        qb[k] -= zbox[k];
    }
    let mut proj = vec![0.0; n];
    for qa in red.arows.chunks(n) {
        let cpl = dot(qa, &qb);
        for k in 0..n {
            proj[k] += cpl * qa[k];
        }
    }
    let f0: Vec<f64> = red.x0.iter().map(|x| x * red.fscale).collect();
    let base = frob(&zmat, b0);
    let mut bound = base + dot(&proj, &f0) + dot(&zg, &p.h);
    for k in 0..n {
        let r = q[k] - proj[k];
        bound += (r * red.lo[k]).max(r * red.hi[k]);
    }
    if bound <= enough {
        return bound;
    }
    // Polished multipliers: the barrier's multipliers of nearly active rows carry the relative
    // error of their tiny slacks, which the box term then pays for. Solving for exact ones on the
    // active rows (least squares, signs clipped) gives a second valid bound; take the smaller.
    let mut cols: Vec<(Vec<f64>, f64, bool)> = Vec::new();
    for (row, &b) in p.a.chunks(n).zip(&p.b) {
        cols.push((row.to_vec(), b, false));
    }
    for (k, v) in red.fixed.iter().enumerate() {
        if let Some(v) = v {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            cols.push((e, *v, false));
        }
    }
    for (i, row) in red.rows.chunks(d).enumerate() {
        let slack = red.rhs[i] - dot(row, &z[..d]);
        if slack > ACTIVE_SLACK {
            continue;
        }
        let (a, h) = match red.src[i].0 {
            Source::G(r) => (p.g[r * n..(r + 1) * n].to_vec(), p.h[r]),
            Source::Hi(k) => {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                (e, red.hi[k])
            }
            Source::Lo(k) => {
                let mut e = vec![0.0; n];
                e[k] = -1.0;
                (e, -red.lo[k])
            }
        };
        cols.push((a, h, true));
    }
    if let Some(polished) = polish(red, &cols, &zmat, b0, bk) {
        bound = bound.min(polished);
    }
    if bound <= enough {
        return bound;
    }
    // Polished Z as well: at a maximum where λ_min is multiple, the optimal Z mixes the
    // eigenvectors of the nearly singular part of S, and S⁻¹ gets the mix only to the centring's
    // accuracy. Solve for the mix W (Z = V W Vᵀ, tr W = 1) together with the multipliers, make W
    // PSD, and polish the multipliers for that Z.
    let es = crate::math::eigen::eigen_sym(&s);
    let k = (1..3)
        .take_while(|&i| es.values[i] <= 1e3 * es.values[0].max(0.0))
        .count()
        + 1;
    if let Some(zw) = mixed_z(&es, k, &cols, bk, n) {
        if let Some(polished) = polish(red, &cols, &zw, b0, bk) {
            bound = bound.min(polished);
        }
    }
    bound
}

/// The mix Z = V W Vᵀ (tr W = 1, W made PSD) of the first `k` eigenvectors V of `es` that,
/// together with multipliers on `cols`, solves the stationarity condition `⟨Z, B_k⟩ = Σ μ_j
/// a_jk` in the least-squares sense: the optimal Z at a maximum where λ_min is multiple lives
/// on those eigenvectors. `None` where the numbers are not finite or W has no positive part.
fn mixed_z(
    es: &crate::math::eigen::Eigen,
    k: usize,
    cols: &[(Vec<f64>, f64, bool)],
    bk: &[Mat3],
    n: usize,
) -> Option<Mat3> {
    let mut params: Vec<(usize, usize)> = Vec::new();
    for a in 0..k {
        for b in a..k {
            params.push((a, b));
        }
    }
    let basis_mat = |a: usize, b: usize| -> Mat3 {
        let (va, vb) = (es.vector(a), es.vector(b));
        if a == b {
            va * va.transpose()
        } else {
            va * vb.transpose() + vb * va.transpose()
        }
    };
    let ncols = params.len() + cols.len();
    let mut sys = nalgebra::DMatrix::zeros(n + 1, ncols);
    for (j, &(a, b)) in params.iter().enumerate() {
        let e = basis_mat(a, b);
        for kk in 0..n {
            sys[(kk, j)] = frob(&e, &bk[kk]);
        }
        sys[(n, j)] = if a == b { 1.0 } else { 0.0 };
    }
    for (j, (a, _, _)) in cols.iter().enumerate() {
        for kk in 0..n {
            sys[(kk, params.len() + j)] = -a[kk];
        }
    }
    let mut rhs = nalgebra::DVector::zeros(n + 1);
    rhs[n] = 1.0;
    if !sys.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = nalgebra::linalg::SVD::try_new(sys, true, true, f64::EPSILON, 200)?;
    let sol = svd.solve(&rhs, 1e-12).ok()?;
    let mut w = Mat3::zeros();
    for (j, &(a, b)) in params.iter().enumerate() {
        w += basis_mat(a, b) * sol[j];
    }
    let ew = crate::math::eigen::eigen_sym(&((w + w.transpose()) * 0.5));
    let mut zw = Mat3::zeros();
    for i in 0..3 {
        let v = ew.vector(i);
        zw += v * v.transpose() * ew.values[i].max(0.0);
    }
    let tr = zw.trace();
    (tr > 0.0 && tr.is_finite()).then(|| zw / tr)
}

/// The bound `⟨Z, B0⟩ + max_f ⟨Z, Σ f_k B_k⟩` over the polytope, bounded through multipliers
/// solved by least squares on the given rows (`(a, rhs, inequality)`; inequality multipliers
/// clipped to ≥ 0) and the box (`red.lo`, `red.hi`) for the residual. Valid for any PSD Z of
/// unit trace.
pub(super) fn polish(
    red: &Reduced,
    cols: &[(Vec<f64>, f64, bool)],
    zmat: &Mat3,
    b0: &Mat3,
    bk: &[Mat3],
) -> Option<f64> {
    let n = red.n;
    let c: Vec<f64> = bk.iter().map(|b| frob(zmat, b)).collect();
    if cols.is_empty() || !c.iter().all(|v| v.is_finite()) {
        return None;
    }
    // At a degenerate vertex (more active rows than free directions) the least-squares
    // multipliers may take wrong signs although valid ones exist: drop the most negative
    // inequality row and solve again; every attempt gives a valid bound, the smallest is kept.
    let mut keep: Vec<usize> = (0..cols.len()).collect();
    let mut best: Option<f64> = None;
    for _ in 0..=cols.len() {
        if keep.is_empty() {
            break;
        }
        let mat = nalgebra::DMatrix::from_fn(n, keep.len(), |r, j| cols[keep[j]].0[r]);
        let svd = nalgebra::linalg::SVD::try_new(mat, true, true, f64::EPSILON, 200)?;
        let mult = svd
            .solve(&nalgebra::DVector::from_column_slice(&c), 1e-12)
            .ok()?;
        let mut resid = c.clone();
        let mut bound = frob(zmat, b0);
        let mut worst: Option<(f64, usize)> = None;
        for (j, &col) in keep.iter().enumerate() {
            let (a, h, sign) = &cols[col];
            let raw = mult[j];
            if !raw.is_finite() {
                return best;
            }
            if *sign && raw < 0.0 && worst.is_none_or(|w| raw < w.0) {
                worst = Some((raw, j));
            }
            let mu = if *sign { raw.max(0.0) } else { raw };
            bound += mu * h;
            for k in 0..n {
                resid[k] -= mu * a[k];
            }
        }
        for k in 0..n {
            bound += (resid[k] * red.lo[k]).max(resid[k] * red.hi[k]);
        }
        if bound.is_finite() {
            best = Some(best.map_or(bound, |b: f64| b.min(bound)));
        }
        match worst {
            Some((_, j)) => {
                keep.remove(j);
            }
            None => break,
        }
    }
    best
}

/// A certified upper bound on `max λ_min(B(f))` over the polytope from an admissible point
/// `f` alone, without a barrier path: where the polytope has no interior (the weight needing
/// exactly the friction that `limit` allows, so that the admissible forces are one point or a
/// set of lower dimension that the equalities do not express), the local path's answer is all
/// there is. For the unit eigenvector v of λ_min(B(f)), `λ_min(B(f')) ≤ vᵀ B(f') v` at every
/// f', a linear function of f' whose maximum over the polytope is bounded by multipliers on
/// the rows active at f (least squares, signs clipped: valid whatever they are). Where
/// λ_min(B(f)) is nearly multiple, a mix of its eigenvectors (solved with the multipliers) is
/// tried too (a maximum there needs Z of higher rank). Where f is the only admissible point,
/// or a maximum at which λ_min is simple, the bound meets λ_min(B(f)) to rounding. `None` where nothing bounds (no active row, numbers
/// that are not finite).
pub fn bound_at(p: &ForcePolytope, b0: &Mat3, bk: &[Mat3], f: &[f64]) -> Option<f64> {
    let n = p.n;
    if f.len() != n || bk.len() != n || !f.iter().all(|v| v.is_finite()) {
        return None;
    }
    let Setup::Ok(red) = reduce(p, b0, bk) else {
        return None;
    };
    let tol = ACTIVE_SLACK * red.fscale;
    let mut cols: Vec<(Vec<f64>, f64, bool)> = Vec::new();
    for (row, &b) in p.a.chunks(n).zip(&p.b) {
        cols.push((row.to_vec(), b, false));
    }
    for (row, &h) in p.g.chunks(n).zip(&p.h) {
        if h - dot(row, f) <= tol {
            cols.push((row.to_vec(), h, true));
        }
    }
    for k in 0..n {
        let mut e = vec![0.0; n];
        if red.hi[k] - f[k] <= tol {
            e[k] = 1.0;
            cols.push((e.clone(), red.hi[k], true));
        }
        if f[k] - red.lo[k] <= tol {
            e[k] = -1.0;
            cols.push((e, -red.lo[k], true));
        }
    }
    let b = b0 + bk.iter().zip(f).map(|(m, &fk)| m * fk).sum::<Mat3>();
    let e = crate::math::eigen::eigen_sym(&((b + b.transpose()) * 0.5));
    // The eigenvectors whose eigenvalues are within 1e-4 of the scale of λ_min: where there
    // are several, the optimal Z mixes them ([`mixed_z`]).
    let scale = e.values.amax().max(f64::MIN_POSITIVE);
    let k = (1..3)
        .take_while(|&i| e.values[i] - e.values[0] <= 1e-4 * scale)
        .count()
        + 1;
    let mut candidates = vec![e.vector(0) * e.vector(0).transpose()];
    if k > 1 {
        candidates.extend(mixed_z(&e, k, &cols, bk, n));
    }
    candidates
        .iter()
        .filter_map(|z| polish(&red, &cols, z, b0, bk))
        .reduce(f64::min)
}
