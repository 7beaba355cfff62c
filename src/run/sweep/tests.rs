//! Unit tests of the sweep engine: shards, the bounded heap and the reorder buffer.

use super::*;

#[test]
fn shards_partition_the_grid() {
    for len in [0u64, 1, 7, 100, 1001] {
        for n in 1..6 {
            let mut next = 0;
            for k in 0..n {
                let r = Shard { k, n }.range(len);
                assert_eq!(r.start, next);
                next = r.end;
            }
            assert_eq!(next, len);
        }
    }
    assert_eq!("1/3".parse(), Ok(Shard { k: 1, n: 3 }));
    assert_eq!(" 2 / 5 ".parse(), Ok(Shard { k: 2, n: 5 }));
    assert_eq!(Shard { k: 2, n: 5 }.to_string(), "2/5");
    for bad in ["3/3", "0/0", "a/b", "1", "-1/3", "1/3/4"] {
        assert_eq!(
            bad.parse::<Shard>(),
            Err(ShardError {
                given: bad.to_owned()
            }),
            "{bad}"
        );
    }
}

#[test]
fn top_k_keeps_best_and_breaks_ties_by_index() {
    let t = TopK::new(2);
    assert_eq!(
        ranked(t, &[(0, 1.0), (1, 3.0), (2, 3.0), (3, 2.0), (4, 3.0)]),
        [1, 2]
    );
}

/// The indices `t` keeps of the (index, score) points pushed into it, best first.
fn ranked(mut t: TopK, points: &[(u64, f64)]) -> Vec<u64> {
    for &(index, score) in points {
        t.push(Ranked {
            index,
            score,
            lambda_min: score,
            row: Vec::new(),
        });
    }
    t.into_sorted().iter().map(|r| r.index).collect()
}

#[test]
fn a_list_longer_than_the_points_holds_them_all_in_their_own_room() {
    // `[select] top = 1000000000` once reserved 48 GB before the first point.
    let t = TopK::new(1_000_000_000);
    assert!(t.heap.capacity() <= TopK::PREALLOCATED + 1);
    assert_eq!(ranked(t, &[(0, 2.0), (1, 1.0), (2, 3.0)]), [2, 0, 1]);
}

#[test]
fn the_format_is_named_by_the_end_of_the_file_name() {
    let of = |p: &str| TableFormat::of_path(Path::new(p));
    for (p, f) in [
        ("t.parquet", Some(TableFormat::Parquet)),
        ("dir/T.PARQUET", Some(TableFormat::Parquet)),
        (".parquet", Some(TableFormat::Parquet)),
        ("out/.parquet", Some(TableFormat::Parquet)),
        ("a.b.csv", Some(TableFormat::Csv)),
        (".csv", Some(TableFormat::Csv)),
        ("parquet", None),
        ("tparquet", None),
        ("t.parquet/", Some(TableFormat::Parquet)),
        ("t.txt", None),
        ("", None),
        ("..", None),
    ] {
        assert_eq!(of(p), f, "{p:?}");
    }
}
