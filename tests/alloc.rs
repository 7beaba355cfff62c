//! The per-point path allocates nothing: after a warm-up, evaluating grid points (and
//! formatting their CSV rows into a buffer with room) makes no heap allocation. Checked with a
//! counting global allocator, so this file is its own test binary.

use graspopt::output::write_row;
use graspopt::point::PointEvaluator;
use graspopt::scenario::Scenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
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
    let before = ALLOCATIONS.load(Ordering::Relaxed);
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
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn evaluating_points_does_not_allocate() {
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
    let text = std::fs::read_to_string("scenarios/paper_fig22_23_joint_angle.toml")
        .unwrap()
        .replace("mode = \"mode\"", "mode = \"mode\"\nfriction = 0.5");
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
