//! The per-point path of fingers with n > 2 joints on an object outline (contacts `at` the
//! outline, the n-link collision test) allocates nothing: after a warm-up, evaluating grid
//! points of the shipped n-joint hand on an ellipse (and formatting their CSV rows) makes no
//! heap allocation, also where the test finds collisions. Checked with a counting global allocator (as tests/alloc.rs), so this
//! file is its own test binary. The allocator counts per
//! thread: the per-point path runs on the calling thread, and the test harness's own threads
//! (which may still be allocating when the test starts) are not counted.

// A global allocator is an `unsafe impl`: the one place the crate's `unsafe_code = "deny"` is lifted.
#![allow(unsafe_code)]

mod common;

use graspopt::output::write_row;
use graspopt::point::PointEvaluator;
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
            &ev.vars,
            &ev.analysis,
            ev.has_detail.then_some(&ev.detail),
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
            &ev.vars,
            &ev.analysis,
            ev.has_detail.then_some(&ev.detail),
        );
    }
    allocations() - before
}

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
