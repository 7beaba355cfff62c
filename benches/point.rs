//! Per-point cost: one grid point of Example 1 (rolling and sliding), of Example 2, with and
//! without CSV formatting, one equilibrium force assignment, and `max_stability` on three
//! rolling contacts with gravity.
//!
//! Run with `cargo bench --bench point`.

use criterion::{criterion_group, criterion_main, Criterion};
use graspopt::run::point::PointEvaluator;
use graspopt::run::row::write_row;
use graspopt::scenario::Scenario;
use std::hint::black_box;

fn load(path: &str) -> Scenario {
    Scenario::from_toml(&std::fs::read_to_string(path).expect("scenario file"))
        .expect("valid scenario")
}

fn bench_points(c: &mut Criterion) {
    for (label, path) in [
        ("ex1_rolling", "scenarios/paper_ex1_rolling.toml"),
        ("ex1_sliding", "scenarios/paper_ex1_sliding.toml"),
        ("ex2_mixed", "scenarios/paper_ex2_mixed.toml"),
        ("force_sweep", "scenarios/paper_fig14_17_force.toml"),
        (
            "njoint_3r_rolling",
            "scenarios/njoint_middle_joint_sweep.toml",
        ),
    ] {
        let scenario = load(path);
        let n = scenario.len();
        let mut ev = PointEvaluator::new(&scenario);
        let mut i = 0u64;
        c.bench_function(&format!("evaluate/{label}"), |b| {
            b.iter(|| {
                i = (i + 1) % n;
                black_box(ev.evaluate(black_box(i)).status)
            })
        });
        let mut buf = Vec::with_capacity(1 << 16);
        c.bench_function(&format!("evaluate+csv/{label}"), |b| {
            b.iter(|| {
                i = (i + 1) % n;
                ev.evaluate(black_box(i));
                if buf.len() > 1 << 15 {
                    buf.clear();
                }
                write_row(&mut buf, &scenario, i, ev.vars(), ev.analysis(), None);
                black_box(buf.len())
            })
        });
    }
}

fn bench_assignment(c: &mut Criterion) {
    let text = std::fs::read_to_string("scenarios/paper_ex2_mixed.toml").expect("scenario file");
    let text = text
        .replace("mode = \"rolling\"", "mode = \"rolling\"\nfriction = 0.5")
        .replace("mode = \"sliding\"", "mode = \"rolling\"\nfriction = 0.5")
        + "\n[forces]\nassign = \"min_norm\"\ngrip = 1\nlimit = 20\n";
    let scenario = Scenario::from_toml(&text).expect("valid scenario");
    let mut ev = PointEvaluator::new(&scenario);
    c.bench_function("evaluate/ex2_four_contacts_min_norm", |b| {
        b.iter(|| black_box(ev.evaluate(0).status))
    });
}

fn bench_max_stability(c: &mut Criterion) {
    // Three rolling contacts under gravity, 10,000 points (the planning benchmark: ≤ 200 µs
    // per point per core).
    let scenario = load("benches/max_stability_three_rolling_sweep.toml");
    let n = scenario.len();
    let mut ev = PointEvaluator::new(&scenario);
    let mut i = 0u64;
    c.bench_function("evaluate/max_stability_three_rolling", |b| {
        b.iter(|| {
            i = (i + 1) % n;
            black_box(ev.evaluate(black_box(i)).status)
        })
    });
}

criterion_group!(benches, bench_points, bench_assignment, bench_max_stability);
criterion_main!(benches);
