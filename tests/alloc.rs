//! The per-point path allocates nothing (two-joint, planned, modal and n-joint grasps): after
//! a warm-up, evaluating grid points (and formatting their CSV rows into a buffer with room)
//! makes no heap allocation. Checked with a
//! counting global allocator, so this file is its own test binary. The allocator counts per
//! thread: the per-point path runs on the calling thread, and the test harness's own threads
//! (which may still be allocating when the test starts) are not counted.

// A global allocator is an `unsafe impl`: the one place the crate's `unsafe_code = "deny"` is lifted.
#![allow(unsafe_code)]

mod common;

use graspopt::run::point::PointEvaluator;
use graspopt::run::row::write_row;
use graspopt::scenario::Scenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations made by this thread (const-initialised, so counting never allocates).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: a thread being torn down has no counter left, and is not counted.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// Allocations made by the calling thread so far.
fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_per_sweep(path: &str, extra: &str) -> usize {
    let text = std::fs::read_to_string(path).unwrap() + extra;
    let scenario = Scenario::from_toml(&text).unwrap();
    let mut ev = PointEvaluator::new(&scenario);
    let mut buf = Vec::with_capacity(1 << 20);
    let n = scenario.len();
    assert!(n > 0, "{path}: an empty grid");
    // Warm-up, spread over the grid: every buffer reaches its working size and every solver
    // structure (contact modes) is built.
    for i in (0..n).step_by((n as usize / 64).max(1)) {
        ev.evaluate(i);
        write_row(
            &mut buf,
            &scenario,
            i,
            ev.vars(),
            ev.analysis(),
            ev.detail(),
        );
    }
    buf.clear();
    let before = allocations();
    for i in 0..n {
        ev.evaluate(i);
        if buf.len() > (1 << 20) - 4096 {
            buf.clear();
        }
        write_row(
            &mut buf,
            &scenario,
            i,
            ev.vars(),
            ev.analysis(),
            ev.detail(),
        );
    }
    allocations() - before
}

#[test]
fn evaluating_points_does_not_allocate() {
    // The counter sees an allocation, so the counts of zero below mean something.
    let before = allocations();
    drop(std::hint::black_box(Vec::<u64>::with_capacity(16)));
    assert!(allocations() > before, "allocations are counted");
    for path in [
        "scenarios/paper_fig14_17_force.toml",
        "scenarios/paper_fig19_20_curvature.toml",
        "scenarios/paper_fig22_23_joint_angle.toml",
        "scenarios/paper_ex2_mixed.toml",
    ] {
        assert_eq!(allocations_per_sweep(path, ""), 0, "{path}");
    }
    // Force assignment reuses its solvers, buffers and last active set: over a joint-angle
    // sweep (same force problem at every point) it allocates nothing either. (A point whose
    // active set changes runs Clarabel, whose own timers allocate.)
    let assign = "\n[forces]\nassign = \"min_norm\"\ngrip = 1\nlimit = 5\n";
    // Both contacts.
    let text = common::edit_n(
        &common::read("scenarios/paper_fig22_23_joint_angle.toml"),
        "mode = \"mode\"",
        "mode = \"mode\"\nfriction = 0.5",
        2,
    );
    let path = std::env::temp_dir().join("graspopt_alloc_assign.toml");
    std::fs::write(&path, text).unwrap();
    assert_eq!(
        allocations_per_sweep(path.to_str().unwrap(), assign),
        0,
        "force assignment"
    );
    // The derived analyses of [output] detail = true reuse their buffers too.
    assert_eq!(
        allocations_per_sweep(
            "scenarios/paper_fig19_20_curvature.toml",
            "\n[output]\ndetail = true\n"
        ),
        0
    );
}

#[test]
fn planned_points_do_not_allocate() {
    // Contacts placed `at` swept locations on an ellipse, joint values by inverse kinematics
    // for fixed bases, joint limits and the collision check (some points unreachable, some
    // at a joint limit).
    let planned = common::edit(
        &common::edit(
            &common::edit(
                &common::read("scenarios/paper_ex1_planned.toml"),
                "at = 0\n",
                "at = \"s1\"\n",
            ),
            "at = 0.5\n",
            "at = \"s2\"\n",
        ),
        "branch = \"high\"",
        "branch = \"high\"\nlimits = [[0, 1], [-3, 3]]",
    ) + "[sweep]\ns1 = { from = -0.2, to = 0.2, steps = 21 }\ns2 = { from = 0.3, to = 0.7, steps = 21 }\n";
    let path = std::env::temp_dir().join("graspopt_alloc_planned.toml");
    std::fs::write(&path, &planned).unwrap();
    assert_eq!(
        allocations_per_sweep(path.to_str().unwrap(), ""),
        0,
        "planned"
    );
    // On a filleted polygon (piecewise outline, corners, signed-distance collision queries).
    let polygon = common::edit(
        &planned,
        "type = \"ellipse\"\nsemi_axes = [0.02, \"0.01*sqrt(2)\"]",
        "type = \"polygon\"\nvertices = [[0.02, -0.02], [0.02, 0.02], [-0.02, 0.02], [-0.02, -0.02]]\ncorner_radius = 0.002",
    );
    std::fs::write(&path, &polygon).unwrap();
    assert_eq!(
        allocations_per_sweep(path.to_str().unwrap(), ""),
        0,
        "polygon"
    );
}

/// `[select] robust`: the perturbed points of every grid point go through the same per-point
/// path (a second evaluator and buffers made once), for the worst and for a quantile.
#[test]
fn robust_points_do_not_allocate() {
    let planned = common::edit(
        &common::edit(
            &common::read("scenarios/paper_ex1_planned.toml"),
            "at = 0\n",
            "at = \"s1\"\n",
        ),
        "at = 0.5\n",
        "at = \"s2\"\n",
    ) + "[sweep]\ns1 = { from = -0.2, to = 0.2, steps = 21 }\ns2 = { from = 0.3, to = 0.7, steps = 21 }\n";
    let path = std::env::temp_dir().join("graspopt_alloc_robust.toml");
    for measure in ["\"worst\"", "0.25"] {
        let text = format!(
            "{planned}[select]\nrobust = {{ vary = {{ s1 = 0.03, s2 = 0.02 }}, samples = 12, measure = {measure} }}\n"
        );
        std::fs::write(&path, &text).unwrap();
        let scenario = Scenario::from_toml(&text).unwrap();
        let mut ev = PointEvaluator::new(&scenario);
        assert!(ev.evaluate(0).robust.is_some(), "robust outcome");
        assert_eq!(
            allocations_per_sweep(path.to_str().unwrap(), ""),
            0,
            "robust, measure {measure}"
        );
    }
}

/// The modal outputs (mass matrix, `modal_lambda_min`, `natural_freq_min`) allocate nothing.
#[test]
fn modal_outputs_do_not_allocate() {
    for path in [
        "scenarios/natural_freq_joint_angle.toml",
        "scenarios/modal_frame_a.toml",
        "scenarios/modal_frame_b.toml",
    ] {
        assert_eq!(allocations_per_sweep(path, ""), 0, "{path}");
    }
}

#[test]
fn the_sweeps_checked_have_modal_outputs() {
    let text = std::fs::read_to_string("scenarios/natural_freq_joint_angle.toml").unwrap();
    let scenario = Scenario::from_toml(&text).unwrap();
    let mut ev = PointEvaluator::new(&scenario);
    for i in 0..scenario.len() {
        let a = ev.evaluate(i);
        assert!(
            a.modal_lambda_min.is_some() && a.natural_freq_min.is_some(),
            "point {i}"
        );
    }
}

/// Fingers with n > 2 joints (the general route of `stiffness::general`) allocate nothing either.
#[test]
fn n_joint_points_do_not_allocate() {
    let before = allocations();
    drop(std::hint::black_box(Vec::<u64>::with_capacity(16)));
    assert!(allocations() > before, "allocations are counted");
    for path in [
        "scenarios/njoint_middle_joint_sweep.toml",
        "scenarios/njoint_3r_two_finger.toml",
        "scenarios/njoint_4r_redundant_pair.toml",
        "scenarios/njoint_hand_three_finger_disc.toml",
    ] {
        assert_eq!(allocations_per_sweep(path, ""), 0, "{path}");
    }
}

/// Fingers with n > 2 joints on an object outline (contacts `at` the outline, the n-link
/// collision test, joint limits), also at points where those checks fail.
#[test]
fn n_joint_points_on_an_outline_do_not_allocate() {
    let before = allocations();
    drop(std::hint::black_box(Vec::<u64>::with_capacity(16)));
    assert!(allocations() > before, "allocations are counted");
    assert_eq!(
        allocations_per_sweep("scenarios/njoint_hand_on_ellipse.toml", ""),
        0
    );
}

#[test]
fn n_joint_collision_points_do_not_allocate() {
    // The thumb's last link through the plate: every point is `collision` (tests/njoint_shape.rs).
    let text = std::fs::read_to_string("scenarios/njoint_hand_on_ellipse.toml")
        .unwrap()
        .replacen(
            "base_angle = \"-pi/2 + pi - 1.2\"",
            "base_angle = \"-pi/2 - 1.2\"",
            1,
        );
    let path = std::env::temp_dir().join("njoint_shape_alloc_collision.toml");
    std::fs::write(&path, text).unwrap();
    assert_eq!(allocations_per_sweep(path.to_str().unwrap(), ""), 0);
}

#[test]
fn n_joint_limit_points_do_not_allocate() {
    // The middle finger's third joint (0.5) outside its range [0.6, 1]: every point is
    // checked and is `joint_limit`.
    let text = std::fs::read_to_string("scenarios/njoint_hand_on_ellipse.toml")
        .unwrap()
        .replacen(
            "angles = [0.5, 0.6, 0.5]\nbase_angle = \"3*pi/4 + pi - 1.6\"",
            "angles = [0.5, 0.6, 0.5]\nlimits = [[0, 1], [0, 1], [0.6, 1]]\nbase_angle = \"3*pi/4 + pi - 1.6\"",
            1,
        );
    assert!(text.contains("[0.6, 1]]"));
    let path = std::env::temp_dir().join("njoint_shape_alloc_limits.toml");
    std::fs::write(&path, text).unwrap();
    assert_eq!(allocations_per_sweep(path.to_str().unwrap(), ""), 0);
}
