//! A grid point seen in its force variables, for the tests that check `assign =
//! "max_stability"` against searches of their own: each contact's force as `λ n − γ t`
//! (`t = Rot(π/2) n`, Σb), the equilibrium rows over `[λ_1, γ_1, …]`, the bounds and cones,
//! and the analysis at any forces.

use graspopt::analysis::{analyze_into, Analysis};
use graspopt::math::geometry::{Vec2, Vec3};
use graspopt::mechanics::contact::ContactMode;
use graspopt::model::status::Status;
use graspopt::model::Grasp;
use graspopt::scenario::Scenario;
use nalgebra::{DMatrix, DVector};

/// One grid point of a scenario as a grasp, with the contacts' geometry in Σb and the force
/// bounds `grip ≤ λ_i ≤ limit`.
pub struct ForcePoint {
    pub grasp: Grasp,
    pub normals: Vec<Vec2>,
    pub points: Vec<Vec2>,
    /// μ of a rolling contact, `None` where it slides (γ = 0).
    pub friction: Vec<Option<f64>>,
    pub grip: f64,
    pub limit: f64,
    pub scale: Vec3,
}

impl ForcePoint {
    /// Grid point `index` of `s`, with the bounds `grip` and `limit` (N).
    pub fn new(s: &Scenario, index: u64, grip: f64, limit: f64) -> Self {
        let mut vars = vec![0.0; s.grid.vars.len()];
        s.grid.point(index, &mut vars);
        let mut grasp = s.empty_grasp();
        s.instantiate(Some(&vars), &mut grasp).unwrap();
        let pose = grasp.object.pose;
        let frames: Vec<_> = grasp
            .fingers
            .iter()
            .map(|f| f.contact_frame(&pose))
            .collect();
        ForcePoint {
            normals: frames.iter().map(|c| c.n).collect(),
            points: frames.iter().map(|c| c.p).collect(),
            friction: grasp
                .fingers
                .iter()
                .map(|f| match f.contact.mode {
                    ContactMode::Rolling => Some(f.contact.friction.unwrap()),
                    ContactMode::Sliding => None,
                })
                .collect(),
            grasp,
            grip,
            limit,
            scale: s.scale(),
        }
    }

    /// The number of force variables (two per contact).
    pub fn dim(&self) -> usize {
        2 * self.normals.len()
    }

    /// Finger forces from the variables `[λ_1, γ_1, …]`: `λ n − γ t`.
    pub fn forces(&self, f: &[f64]) -> Vec<Vec2> {
        self.normals
            .iter()
            .enumerate()
            .map(|(i, n)| n * f[2 * i] - Vec2::new(-n.y, n.x) * f[2 * i + 1])
            .collect()
    }

    /// The variables of finger forces.
    pub fn variables(&self, forces: &[Vec2]) -> Vec<f64> {
        let mut f = Vec::new();
        for (v, n) in forces.iter().zip(&self.normals) {
            f.push(v.dot(n));
            f.push(-v.dot(&Vec2::new(-n.y, n.x)));
        }
        f
    }

    /// The analysis of the grasp at the force variables `f`.
    pub fn analysis(&self, f: &[f64]) -> Analysis {
        let mut g = self.grasp.clone();
        for (finger, force) in g.fingers.iter_mut().zip(self.forces(f)) {
            finger.force = force;
        }
        let mut a = Analysis::with_capacity(g.fingers.len());
        analyze_into(&g, &self.scale, &mut a);
        a
    }

    /// The weighted λ_min at `f`, −∞ where the grasp is not `ok`.
    pub fn objective(&self, f: &[f64]) -> f64 {
        let a = self.analysis(f);
        match (a.status, a.weighted_lambda_min) {
            (Status::Ok, Some(v)) if v.is_finite() => v,
            _ => f64::NEG_INFINITY,
        }
    }

    /// Equilibrium rows `A f = b` (force x, force y, moment about Σo's origin), followed by
    /// `γ_i = 0` at each sliding contact where `sliding_rows`.
    pub fn equalities(&self, sliding_rows: bool) -> (DMatrix<f64>, DVector<f64>) {
        let sliding: Vec<usize> = (0..self.normals.len())
            .filter(|&i| sliding_rows && self.friction[i].is_none())
            .collect();
        let mut a = DMatrix::zeros(3 + sliding.len(), self.dim());
        let origin = self.grasp.object.pose.p;
        for (i, (nrm, p)) in self.normals.iter().zip(&self.points).enumerate() {
            let t = Vec2::new(-nrm.y, nrm.x);
            let r = p - origin;
            // Force on the object: −λ n + γ t.
            for (k, v) in [(2 * i, -nrm), (2 * i + 1, t)] {
                a[(0, k)] = v.x;
                a[(1, k)] = v.y;
                a[(2, k)] = r.x * v.y - r.y * v.x;
            }
        }
        for (row, &i) in sliding.iter().enumerate() {
            a[(3 + row, 2 * i + 1)] = 1.0;
        }
        let w = self.grasp.object.weight();
        let rg = self.grasp.object.com_b() - origin;
        let mut b = DVector::zeros(3 + sliding.len());
        b[0] = -w.x;
        b[1] = -w.y;
        b[2] = -(rg.x * w.y - rg.y * w.x);
        (a, b)
    }

    /// Grip, limit and the cones of rolling contacts hold exactly (a sliding contact's
    /// γ = 0 is a row of [`ForcePoint::equalities`]).
    pub fn inside(&self, f: &[f64]) -> bool {
        self.friction.iter().enumerate().all(|(i, mu)| {
            let (l, g) = (f[2 * i], f[2 * i + 1]);
            self.grip <= l && l <= self.limit && mu.is_none_or(|mu| g.abs() <= mu * l)
        })
    }
}
