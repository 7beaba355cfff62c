//! The derived analyses of `graspopt::analysis::detail`: the curvature derivatives of
//! Eqs. (36)/(52) against finite differences of the analytic H, the closed forms of
//! Example 1 that the derived analyses produce (Eqs. 69, 74–76), the rolling-minus-sliding
//! difference of Eq. (54), the stiffness-by-design path (the joint stiffness of Eqs. 72 and 79)
//! and the output forms. Every comparison states its tolerance. The H of the paper's examples
//! (Tables 1–2, Eqs. 68, 71, 73, 78, 80) is checked in `tests/paper.rs`, not here.

mod common;

use common::random::{build, finger_draw, object_draw, well_posed};
use common::{edit, edit_n, example1, rel, scenario};
use graspopt::analysis::detail::{grasp_detail, grasp_detail_into, GraspDetail};
use graspopt::analysis::{analyze_into, Analysis};
use graspopt::math::geometry::{Mat2, Mat3, Pose, Vec3};
use graspopt::mechanics::chain::Kinematics;
use graspopt::mechanics::contact::ContactMode;
use graspopt::model::Finger;
use graspopt::model::Grasp;
use graspopt::present::report::{detail_json, detail_text};
use graspopt::run::point::PointEvaluator;
use graspopt::run::row::{
    detail_columns as csv_columns, write_detail_fields as write_csv_fields, RowWriter,
};
use graspopt::stiffness::{finger_stiffness, FingerInput, FingerState, FingerStiffness, Scratch};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const SQRT2: f64 = std::f64::consts::SQRT_2;
/// Analytic curvature derivative vs. finite differences (relative to the larger matrix).
const FD_TOL: f64 = 1e-6;
/// Closed forms and identities that hold to rounding.
const EXACT_TOL: f64 = 1e-9;

const PAPER: [&str; 3] = [
    "scenarios/paper_ex1_sliding.toml",
    "scenarios/paper_ex1_rolling.toml",
    "scenarios/paper_ex2_mixed.toml",
];

/// Grid point 0 of scenario text: the grasp (with the forces used) and its analysis.
fn evaluate(text: &str) -> (Grasp, Analysis) {
    let s = scenario(text);
    let mut ev = PointEvaluator::new(&s);
    ev.evaluate(0);
    (ev.grasp().clone(), ev.analysis().clone())
}

fn paper(file: &str) -> String {
    std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// `max|a − b| / max(max|a|, max|b|)`.
fn mat_rel(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1e-300)
}

/// One finger of an analysed grasp placed as the analysis placed it, with the joint stiffness
/// and force it used.
struct Placed {
    finger: Finger,
    kin: Kinematics,
    stiffness: DMatrix<f64>,
    st: FingerState,
}

/// The fingers of an analysed grasp.
fn states(grasp: &Grasp, a: &Analysis) -> Vec<Placed> {
    let object = grasp.object.pose;
    grasp
        .fingers
        .iter()
        .zip(a.fingers())
        .map(|(f, fo)| {
            let c = f.contact_frame(&object);
            let kin = f.place(&c).expect("finger placed");
            let s = &fo.joint_stiffness;
            let s2 = Mat2::new(s[(0, 0)], s[(0, 1)], s[(1, 0)], s[(1, 1)]);
            let mut finger = f.clone();
            finger.force = fo.force;
            Placed {
                st: FingerState::new(&finger, c, &kin, s2, fo.force).expect("two joints"),
                finger,
                kin,
                stiffness: s.clone(),
            }
        })
        .collect()
}

#[derive(Clone, Copy, Debug)]
enum Curvature {
    Object,
    Finger,
}

/// `H_i` of a finger through the one entry point, its kinematics kept.
fn h_of(finger: &Finger, p: &Placed, object: &Pose) -> Mat3 {
    let input = FingerInput::new(finger, &p.kin, &p.stiffness, *object).expect("valid");
    let mut out = FingerStiffness::default();
    finger_stiffness(&input, &mut Scratch::default(), &mut out);
    out.h.expect("H_i defined near the grasp")
}

/// `H_i` of one finger with the contact curvature changed by `d` (everything else fixed, the
/// joint frames too).
fn h_at(p: &Placed, object: &Pose, which: Curvature, d: f64) -> Mat3 {
    let mut f = p.finger.clone();
    match which {
        Curvature::Object => f.contact.kappa_o += d,
        Curvature::Finger => f.tip_radius = 1.0 / (1.0 / f.tip_radius + d),
    }
    h_of(&f, p, object)
}

/// `df/dx` at 0 by Ridders' extrapolation of central differences (Numerical Recipes §5.7)
/// from the first step `h0` down by factors of 1.4, with its error estimate.
fn ridders(f: &impl Fn(f64) -> Mat3, h0: f64) -> (Mat3, f64) {
    const CON: f64 = 1.4;
    const N: usize = 12;
    let central = |h: f64| (f(h) - f(-h)) / (2.0 * h);
    let mut table = [[Mat3::zeros(); N]; N];
    let mut h = h0;
    table[0][0] = central(h);
    let (mut best, mut err) = (table[0][0], f64::INFINITY);
    for i in 1..N {
        h /= CON;
        table[0][i] = central(h);
        let mut fac = CON * CON;
        for j in 1..=i {
            table[j][i] = (table[j - 1][i] * fac - table[j - 1][i - 1]) / (fac - 1.0);
            fac *= CON * CON;
            let e = (table[j][i] - table[j - 1][i])
                .amax()
                .max((table[j][i] - table[j - 1][i - 1]).amax());
            if e <= err {
                err = e;
                best = table[j][i];
            }
        }
        if (table[i][i] - table[i - 1][i - 1]).amax() >= 2.0 * err {
            break;
        }
    }
    (best, err)
}

/// `df/dx` at 0 and its error estimate: the Ridders estimate with the smallest error
/// estimate over first steps `h0`, `h0/10` and `h0/100`, so that neither truncation (a pole
/// of H nearby, where U_αα vanishes) nor rounding (a derivative much smaller than H)
/// dominates.
fn derivative(f: impl Fn(f64) -> Mat3, h0: f64) -> (Mat3, f64) {
    [1.0, 0.1, 0.01]
        .map(|k| ridders(&f, k * h0))
        .into_iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Mat3::zeros(), f64::INFINITY))
}

/// The relative difference of an analytic derivative from its finite-difference reference,
/// or `None` when the reference's own error estimate exceeds a tenth of `FD_TOL` (it can
/// then neither confirm nor refute the analytic value: rounding in H swamps a derivative
/// much smaller than H).
fn fd_rel(analytic: &Mat3, (fd, err): (Mat3, f64)) -> Option<f64> {
    let scale = analytic.amax().max(fd.amax()).max(1e-300);
    (err <= 0.1 * FD_TOL * scale).then(|| mat_rel(analytic, &fd))
}

/// The first step: 5% of κo + κf, so that κo + κf stays positive.
fn step(p: &Placed) -> f64 {
    0.05 * (p.st.contact.kappa_o + p.st.contact.kappa_f)
}

/// Checks `dH_dkappa_o`, `dH_dkappa_f` of every finger against finite differences; returns
/// the worst relative difference (`None` if a reference is not accurate enough to judge).
fn worst_fd_error(grasp: &Grasp, a: &Analysis) -> Option<f64> {
    let detail = grasp_detail(grasp, a).expect("detail defined");
    let object = grasp.object.pose;
    let mut worst = 0.0f64;
    for (p, d) in states(grasp, a).iter().zip(&detail.fingers) {
        for (which, analytic) in [
            (Curvature::Object, d.dh_dkappa_o),
            (Curvature::Finger, d.dh_dkappa_f),
        ] {
            let e = fd_rel(
                &analytic,
                derivative(|h| h_at(p, &object, which, h), step(p)),
            )?;
            worst = worst.max(e);
        }
    }
    Some(worst)
}

#[test]
fn curvature_derivatives_match_finite_differences_on_the_paper_examples() {
    for file in PAPER {
        let (grasp, a) = evaluate(&paper(file));
        let e = worst_fd_error(&grasp, &a).expect("accurate references");
        assert!(e < FD_TOL, "{file}: max relative difference {e:e}");
    }
    for fx in [1.0, 10.0, 30.0] {
        for mode in ["sliding", "rolling"] {
            let (grasp, a) = evaluate(&example1(mode, fx, 100.0, "[1, 1]"));
            let e = worst_fd_error(&grasp, &a).expect("accurate references");
            assert!(e < FD_TOL, "Example 1 {mode} fx = {fx}: {e:e}");
        }
    }
}

/// `C = Σ ∂H_i/∂κo_i` against differences of H of the whole grasp (through `analyze_into`)
/// when every object curvature changes by the same amount.
fn curvature_sensitivity_error(grasp: &Grasp, a: &Analysis) -> (Option<f64>, GraspDetail) {
    let detail = grasp_detail(grasp, a).expect("detail defined");
    let h = 0.05
        * grasp
            .fingers
            .iter()
            .map(|f| f.contact.kappa_o + 1.0 / f.tip_radius)
            .fold(f64::INFINITY, f64::min);
    let at = |d: f64| {
        let mut g = grasp.clone();
        for (f, fo) in g.fingers.iter_mut().zip(a.fingers()) {
            f.contact.kappa_o += d;
            f.force = fo.force;
        }
        let mut out = Analysis::default();
        analyze_into(&g, &Vec3::repeat(1.0), &mut out);
        out.h.expect("H defined near the grasp")
    };
    (
        fd_rel(&detail.curvature_sensitivity, derivative(at, h)),
        detail,
    )
}

#[test]
fn curvature_sensitivity_is_the_derivative_for_a_common_curvature_change() {
    for file in PAPER {
        let (grasp, a) = evaluate(&paper(file));
        let (e, d) = curvature_sensitivity_error(&grasp, &a);
        let e = e.expect("accurate reference");
        assert!(e < FD_TOL, "{file}: {e:e}");
        let eig = nalgebra::SymmetricEigen::new(d.curvature_sensitivity).eigenvalues;
        assert!(rel(d.curvature_sensitivity_min_eig, eig.min()) < EXACT_TOL);
        // Every finger pushes, so C is negative semi-definite (Secs. 4.3, 5).
        assert!(
            eig.max() <= 1e-12 * eig.amax(),
            "{file}: eigenvalues {eig:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 20000, rng_seed: RngSeed::Fixed(0x6_7261_7370), ..ProptestConfig::default() })]

    #[test]
    fn curvature_derivatives_match_finite_differences_on_random_grasps(
        draws in prop::collection::vec(finger_draw(), 2..=5),
        (pose, mass, com) in object_draw(),
    ) {
        let grasp = build(&draws, pose, mass, com);
        prop_assume!(grasp.is_some());
        let grasp = grasp.unwrap();
        let mut a = Analysis::default();
        analyze_into(&grasp, &Vec3::repeat(1.0), &mut a);
        // The derivatives scale with the contact force (c1 of Eqs. 36, 52): a finger left
        // without force by the equilibrium correction has none to compare.
        prop_assume!(well_posed(&grasp, &a) && a.fingers().iter().all(|f| f.force.norm() >= 0.1));
        let (fingers, (grasp_level, _)) = (worst_fd_error(&grasp, &a), curvature_sensitivity_error(&grasp, &a));
        // Rarely (about 1 grasp in 10⁴) rounding in H swamps a derivative many orders smaller
        // than H, and the reference's own error estimate says it cannot judge.
        prop_assume!(fingers.is_some() && grasp_level.is_some());
        let (e, e_grasp) = (fingers.unwrap(), grasp_level.unwrap());
        prop_assert!(e < FD_TOL, "max relative difference {e:e} for {grasp:?}");
        prop_assert!(e_grasp < FD_TOL, "curvature sensitivity: {e_grasp:e} for {grasp:?}");
    }

    /// Eq. (54): `H^fd = H^fr − H^fs` (both modes' analytic H of the same finger) is
    /// `U_αα Q^fd Q^fdᵀ`, hence positive semi-definite when `U_αα > 0`. The difference is
    /// compared relative to the larger of `H^fr`, `H^fs`, the precision the subtraction has.
    #[test]
    fn rolling_minus_sliding_is_the_difference_and_psd_on_random_grasps(
        draws in prop::collection::vec(finger_draw(), 2..=5),
        (pose, mass, com) in object_draw(),
    ) {
        let grasp = build(&draws, pose, mass, com);
        prop_assume!(grasp.is_some());
        let grasp = grasp.unwrap();
        let mut a = Analysis::default();
        analyze_into(&grasp, &Vec3::repeat(1.0), &mut a);
        prop_assume!(well_posed(&grasp, &a));
        let detail = grasp_detail(&grasp, &a).expect("detail defined");
        let object = grasp.object.pose;
        for (p, d) in states(&grasp, &a).iter().zip(&detail.fingers) {
            let st = &p.st;
            let normal = st.force.dot(&st.contact.t()).abs() <= 1e-9 * st.force.norm();
            prop_assert_eq!(d.rolling_minus_sliding.is_some(), normal, "comparable exactly when the force is normal");
            let Some(fd) = d.rolling_minus_sliding else { continue };
            let in_mode = |mode| {
                let mut f = p.finger.clone();
                f.contact.mode = mode;
                h_of(&f, p, &object)
            };
            let (hr, hs) = (in_mode(ContactMode::Rolling), in_mode(ContactMode::Sliding));
            let diff = hr - hs;
            let scale = hr.amax().max(hs.amax());
            prop_assert!((diff - fd.h_fd).amax() <= EXACT_TOL * scale, "H^fd {:?} vs H^fr − H^fs {:?}", fd.h_fd, diff);
            if fd.u_alpha_alpha > 0.0 {
                let lowest = nalgebra::SymmetricEigen::new(diff).eigenvalues.min();
                prop_assert!(lowest >= -EXACT_TOL * scale, "H^fr − H^fs has eigenvalue {lowest:e}");
            }
        }
    }
}

/// Eq. (69) with the corrected sign: `S_p^fs = (50/9)[[100, ∓(100 + 3√2 fx)], [∓…, 500]]`.
#[test]
fn eq69_prismatic_equivalent_of_the_sliding_example() {
    for fx in [1.0, 3.0, 10.0] {
        let (grasp, a) = evaluate(&example1("sliding", fx, 100.0, "[1, 1]"));
        let d = grasp_detail(&grasp, &a).expect("detail");
        assert_eq!(d.fingers.len(), 2);
        for (f, sign) in d.fingers.iter().zip([-1.0, 1.0]) {
            let off = sign * (100.0 + 3.0 * SQRT2 * fx) * 50.0 / 9.0;
            let want = Mat2::new(5000.0 / 9.0, off, off, 25000.0 / 9.0);
            let got = f.prismatic_equivalent;
            assert!(
                (got - want).amax() <= EXACT_TOL * want.amax(),
                "fx = {fx}: S_p = {got:?}, Eq. 69 (corrected) {want:?}"
            );
        }
    }
}

/// Stiffness by design (Eq. 35 for sliding, Eq. 49 for rolling): the joint stiffness that the
/// `{ prismatic = [sx, sy] }` design gives is the paper's Eq. (72) (sliding) and Eq. (79)
/// (rolling), and `prismatic_equivalent` takes it back to `diag(sx, sy)`. (That these joint
/// stiffnesses give the H of Eqs. 71 and 80 is a paper value, checked in `tests/paper.rs`.)
#[test]
fn eq72_and_eq79_joint_stiffness_by_design() {
    let matrix = |m: [[f64; 2]; 2]| Mat2::new(m[0][0], m[0][1], m[1][0], m[1][1]);
    let eq72 = |sx, sy, fx| matrix(common::paper::eq72(sx, sy, fx));
    let eq79 = |sx, sy, fx| matrix(common::paper::eq79(sx, sy, fx));
    for (sx, sy) in [(1000.0, 2000.0), (500.0, 3000.0)] {
        for fx in [1.0, 3.0, 10.0] {
            let design = format!("{{ prismatic = [{sx:e}, {sy:e}] }}");
            for (mode, want) in [("sliding", eq72(sx, sy, fx)), ("rolling", eq79(sx, sy, fx))] {
                let (grasp, a) = evaluate(&example1(mode, fx, 100.0, &design));
                let d = grasp_detail(&grasp, &a).expect("detail");
                assert_eq!((a.fingers().len(), d.fingers.len()), (2, 2));
                for (fo, fd) in a.fingers().iter().zip(&d.fingers) {
                    // Eqs. (72) and (79) are printed for finger 1; finger 2 is its mirror
                    // image, which flips the sign of neither joint-space matrix.
                    let j = &fo.joint_stiffness;
                    let s = Mat2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
                    assert!(
                        (s - want).amax() <= EXACT_TOL * want.amax(),
                        "{mode} sx={sx} sy={sy} fx={fx}: S = {s:?}, paper {want:?}"
                    );
                    let sp = Mat2::new(sx, 0.0, 0.0, sy);
                    assert!(
                        (fd.prismatic_equivalent - sp).amax() <= EXACT_TOL * sp.amax(),
                        "{mode}: S_p = {:?}",
                        fd.prismatic_equivalent
                    );
                }
            }
        }
    }
}

/// Eq. (74) `Q^fd`, Eq. (75) the direction perpendicular to both, Eq. (76) `= 0`; the same in
/// either contact mode (both formulas are evaluated for each finger).
#[test]
fn eq74_to_76_rolling_minus_sliding_of_example1() {
    for fx in [1.0, 3.0, 10.0] {
        let den = 3550.0 * (125.0 - 3.0 * fx);
        let x = -25.0 * (200.0 * (11.0 + 5.0 * SQRT2) + (4.0 + 47.0 * SQRT2) * fx) / den;
        let y = 100.0 * (250.0 * (12.0 - SQRT2) - (1.0 - 6.0 * SQRT2) * fx) / den;
        let z = (500.0 * (12.0 - SQRT2) - (73.0 - 12.0 * SQRT2) * fx) / den;
        let eq75 = Vec3::new(
            500.0 * (12.0 - SQRT2) - (73.0 - 12.0 * SQRT2) * fx,
            0.0,
            25.0 * (200.0 * (11.0 + 5.0 * SQRT2) + (4.0 + 47.0 * SQRT2) * fx),
        )
        .normalize();
        for mode in ["sliding", "rolling"] {
            let (grasp, a) = evaluate(&example1(mode, fx, 100.0, "[1, 1]"));
            let d = grasp_detail(&grasp, &a).expect("detail");
            assert_eq!(d.fingers.len(), 2);
            for (f, sign) in d.fingers.iter().zip([1.0, -1.0]) {
                let want = Vec3::new(x, sign * y, z);
                let got = f.rolling_minus_sliding.expect("normal forces").q_fd;
                assert!(
                    (got - want).amax() <= EXACT_TOL * want.amax(),
                    "{mode} fx={fx}: Q_fd = {got:?}, Eq. 74 {want:?}"
                );
            }
            assert_eq!(
                d.fd_invariant_directions.len(),
                1,
                "one direction ⊥ Q1_fd, Q2_fd"
            );
            let e = d.fd_invariant_directions[0];
            assert!(
                e.direction.dot(&eq75).abs() >= 1.0 - 1e-12,
                "{mode} fx={fx}: ε_fd = {:?}, Eq. 75 {eq75:?}",
                e.direction
            );
            assert!(
                e.value.abs() <= 1e-12 * d.h_fd_sum.amax(),
                "Eq. 76: εᵀ ΣH_fd ε = {}",
                e.value
            );
        }
    }
}

/// Eq. (54) at the grasp level: Σ H^fd equals H(rolling) − H(sliding) of two runs of the
/// same scenario, for Example 1 and Example 2 (whose forces are all normal, Eq. 97).
#[test]
fn rolling_minus_sliding_equals_two_analyses() {
    // (text with every contact mode written `MODE`, number of fingers)
    let mut cases: Vec<(String, usize)> = [1.0, 3.0, 10.0]
        .iter()
        .map(|&fx| (example1("MODE", fx, 100.0, "[1, 1]"), 2))
        .collect();
    // Example 2: fingers 1 and 4 sliding, 2 and 3 rolling.
    let ex2 = paper("scenarios/paper_ex2_mixed.toml");
    let ex2 = edit_n(&ex2, "\"sliding\"", "\"MODE\"", 2);
    cases.push((edit_n(&ex2, "\"rolling\"", "\"MODE\"", 2), 4));
    for (text, fingers) in cases {
        let (grasp, hs) = evaluate(&edit_n(&text, "MODE", "sliding", fingers));
        let (_, hr) = evaluate(&edit_n(&text, "MODE", "rolling", fingers));
        let diff = hr.h.expect("rolling H") - hs.h.expect("sliding H");
        for run in [&hs, &hr] {
            let d = grasp_detail(&grasp, run).expect("detail");
            assert!(d.fingers.iter().all(|f| f.rolling_minus_sliding.is_some()));
            let e = mat_rel(&d.h_fd_sum, &diff);
            assert!(e <= EXACT_TOL, "Σ H_fd vs H_r − H_s: {e:e}");
        }
    }
}

/// The invariant directions are unit, orthogonal to their vectors, follow the sign rule, and
/// carry `εᵀHε`.
#[test]
fn invariant_directions_are_orthogonal_unit_vectors() {
    for file in PAPER {
        let (grasp, a) = evaluate(&paper(file));
        let h = a.h.expect("H");
        let d = grasp_detail(&grasp, &a).expect("detail");
        assert_eq!(d.fingers.len(), grasp.fingers.len(), "{file}");
        let families: [(&[_], Vec<Vec3>, Mat3); 3] = [
            (
                &d.curvature_invariant_directions,
                d.fingers.iter().map(|f| f.q).collect(),
                h,
            ),
            (
                &d.b_invariant_directions,
                d.fingers.iter().filter_map(|f| f.b).collect(),
                h,
            ),
            (
                &d.fd_invariant_directions,
                d.fingers
                    .iter()
                    .filter_map(|f| f.rolling_minus_sliding.map(|r| r.q_fd))
                    .collect(),
                d.h_fd_sum,
            ),
        ];
        for (dirs, vectors, form) in families {
            // The null space of k generic vectors in 3-D has dimension 3 − min(k, 3).
            let expected = if vectors.is_empty() {
                0
            } else {
                3 - vectors.len().min(3)
            };
            assert_eq!(dirs.len(), expected, "{file}: {} vectors", vectors.len());
            for e in dirs {
                let v = e.direction;
                assert!((v.norm() - 1.0).abs() < 1e-14);
                assert_eq!(graspopt::analysis::sign_rule(v), v);
                for q in &vectors {
                    assert!(q.dot(&v).abs() <= 1e-12 * q.norm(), "{file}: {q:?}·{v:?}");
                }
                assert!(rel(e.value, v.dot(&(form * v))) <= EXACT_TOL);
            }
        }
    }
    // Example 1 (sliding) is symmetric about the x axis: its curvature-invariant direction has
    // no y part.
    let (grasp, a) = evaluate(&paper(PAPER[0]));
    let d = grasp_detail(&grasp, &a).expect("detail");
    assert!(d.curvature_invariant_directions[0].direction.y.abs() <= 1e-15);
}

#[test]
fn detail_is_undefined_without_stiffness_and_buffers_are_reused() {
    // A sliding force with a tangential part: H is undefined, and so is the detail.
    let text = edit(
        &example1("sliding", 3.0, 100.0, "[1, 1]"),
        "force = [3e0, 0]",
        "force = [3e0, 0.5]",
    );
    let (grasp, a) = evaluate(&text);
    assert!(a.h.is_none());
    assert!(grasp_detail(&grasp, &a).is_none());
    // Filling the same buffers with Example 2, the undefined grasp (which empties them), then
    // Example 1, gives Example 1's detail.
    let mut reused = GraspDetail::default();
    let (g2, a2) = evaluate(&paper(PAPER[2]));
    assert!(grasp_detail_into(&g2, &a2, &mut reused));
    assert!(!grasp_detail_into(&grasp, &a, &mut reused));
    assert!(
        reused.fingers.is_empty()
            && reused.b_invariant_directions.is_empty()
            && reused.curvature_sensitivity_min_eig.is_nan()
    );
    let (g1, a1) = evaluate(&paper(PAPER[0]));
    assert!(grasp_detail_into(&g1, &a1, &mut reused));
    assert_eq!(Some(reused), grasp_detail(&g1, &a1));
}

#[test]
fn json_text_and_csv_forms() {
    let (grasp, a) = evaluate(&paper(PAPER[2]));
    let d = grasp_detail(&grasp, &a).expect("detail");
    let names = ["f1", "f2", "f3", "f4"];
    let json = detail_json(&d, &names);
    let fingers = json["fingers"].as_array().expect("fingers");
    assert_eq!(fingers.len(), 4);
    for (f, fd) in fingers.iter().zip(&d.fingers) {
        for key in [
            "name",
            "dH_dkappa_o",
            "dH_dkappa_f",
            "Q",
            "b",
            "prismatic_equivalent",
            "rolling_minus_sliding",
        ] {
            assert!(f.get(key).is_some(), "missing {key}");
        }
        assert_eq!(f["b"].is_null(), fd.mode == ContactMode::Rolling);
        assert_eq!(f["Q"][2].as_f64(), Some(fd.q.z));
        assert_eq!(
            f["dH_dkappa_o"][1][2].as_f64(),
            Some(fd.dh_dkappa_o[(1, 2)])
        );
        assert!(
            f["rolling_minus_sliding"]["H_fd"].is_array()
                && f["rolling_minus_sliding"]["Q_fd"].is_array()
        );
    }
    assert_eq!(json["fingers"][0]["name"], "f1");
    for key in [
        "curvature_invariant_directions",
        "b_invariant_directions",
        "fd_invariant_directions",
    ] {
        assert!(json[key].is_array(), "{key}");
    }
    assert_eq!(
        json["b_invariant_directions"][0]["direction"]
            .as_array()
            .map(Vec::len),
        Some(3)
    );
    assert_eq!(
        json["curvature_sensitivity_min_eig"].as_f64(),
        Some(d.curvature_sensitivity_min_eig)
    );

    let text = detail_text(&d, &names);
    for name in names {
        assert!(text.contains(&format!("finger {name} (")), "{text}");
    }
    assert!(text.contains("Curvature sensitivity"));

    let cols = csv_columns(&names);
    assert_eq!(cols.len(), 3 * 4 + 1);
    assert_eq!(&cols[..3], ["f1_Q_x", "f1_Q_y", "f1_Q_zeta"]);
    assert_eq!(
        cols.last().map(String::as_str),
        Some("curvature_sensitivity_min_eig")
    );
    for detail in [Some(&d), None] {
        let mut buf = Vec::new();
        let mut w = RowWriter::new(&mut buf);
        write_csv_fields(&mut w, detail, 4);
        w.end();
        let line = String::from_utf8(buf).expect("utf-8");
        let fields: Vec<&str> = line.trim_end().split(',').collect();
        assert_eq!(fields.len(), cols.len());
        match detail {
            Some(d) => {
                assert_eq!(fields[5].parse::<f64>().ok(), Some(d.fingers[1].q.z));
                assert_eq!(
                    fields[12].parse::<f64>().ok(),
                    Some(d.curvature_sensitivity_min_eig)
                );
            }
            None => assert!(fields.iter().all(|f| f.is_empty())),
        }
    }
}
