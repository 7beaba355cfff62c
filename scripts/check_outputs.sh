#!/usr/bin/env bash
# Every output the shipped scenarios and the benchmarks produce, written by one binary into one
# folder, so that two builds can be compared file by file:
#
#   scripts/check_outputs.sh BINARY OUTDIR [--no-benches]
#   diff -r OUTDIR_A OUTDIR_B
#
# Per scenario in scenarios/: `analyze` (text, JSON, JSON --verify, JSON --detail, text
# --verify --detail) at grid points 0, the middle and the last, and `--best` where the
# scenario has [select]; `sweep` (CSV, best list, summary); `draw` (SVG, each of the three
# modes, and --best where there is a best list). Per benchmark in benches/: the sweep's CSV as
# its sha256 (the CSVs of 10^6–10^7 rows are deleted once hashed), its best list and summary.
# Every command's exit code is recorded next to its output. The summary's timing line (points/s)
# and the output paths it prints are the only things rewritten: they differ from run to run.
#
# Run it from anywhere; it works in the repository that holds it. Needs bash, sha256sum, awk.
set -u

if [ $# -lt 2 ]; then
    echo "usage: $0 BINARY OUTDIR [--no-benches]" >&2
    exit 2
fi
bin=$(realpath "$1")
out=$(realpath -m "$2")
benches=1
[ "${3:-}" = "--no-benches" ] && benches=0
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 2
mkdir -p "$out"/analyze "$out"/sweep "$out"/draw "$out"/bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Runs a command with stdout and stderr into FILE, then appends its exit code; the output
# folder's path, where a message names a written file, is replaced by <out>.
run() {
    local file=$1
    shift
    "$@" >"$file" 2>&1
    echo "exit $?" >>"$file"
    sed -i "s#$out/#<out>/#g; s#$tmp/#<tmp>/#g" "$file"
}

# The sweep summary without what changes from run to run (timing, the paths of the outputs).
summary() {
    sed -E -e 's/ in [0-9.]+ s, [0-9.]+ points\/s/ in <time>/' \
        -e 's#^(  (csv|best|summary): ).*/#\1#' "$1"
}

for s in scenarios/*.toml; do
    name=$(basename "$s" .toml)
    echo "scenario $name" >&2
    # The sweep first: its CSV gives the grid size.
    csv="$out/sweep/$name.csv"
    run "$tmp/summary" "$bin" sweep "$s" -o "$csv" --quiet --threads 2
    summary "$tmp/summary" >"$out/sweep/$name.summary"
    rows=$(($(wc -l <"$csv") - 1))
    [ "$rows" -lt 1 ] && rows=1
    for index in $(printf '%s\n' 0 $((rows / 2)) $((rows - 1)) | sort -un); do
        base="$out/analyze/$name.$index"
        run "$base.txt" "$bin" analyze "$s" --index "$index"
        run "$base.json" "$bin" analyze "$s" --index "$index" --format json
        run "$base.verify.json" "$bin" analyze "$s" --index "$index" --format json --verify
        run "$base.detail.json" "$bin" analyze "$s" --index "$index" --format json --detail
        run "$base.verify_detail.txt" "$bin" analyze "$s" --index "$index" --verify --detail
    done
    if [ -f "$out/sweep/$name.best.csv" ]; then
        run "$out/analyze/$name.best.json" "$bin" analyze "$s" --best --format json --verify
        run "$out/draw/$name.best.log" "$bin" draw "$s" --best -o "$out/draw/$name.best.svg"
    fi
    for mode in 1 2 3; do
        run "$out/draw/$name.mode$mode.log" "$bin" draw "$s" --mode "$mode" \
            -o "$out/draw/$name.mode$mode.svg"
    done
done

if [ "$benches" = 1 ]; then
    for s in benches/*.toml; do
        name=$(basename "$s" .toml)
        echo "bench $name" >&2
        csv="$tmp/$name.csv"
        run "$tmp/summary" "$bin" sweep "$s" -o "$csv" --quiet
        summary "$tmp/summary" >"$out/bench/$name.summary"
        if [ -f "$csv" ]; then
            (cd "$tmp" && sha256sum "$name.csv") >"$out/bench/$name.csv.sha256"
            wc -l <"$csv" >"$out/bench/$name.csv.rows"
        fi
        [ -f "$tmp/$name.best.csv" ] && mv "$tmp/$name.best.csv" "$out/bench/$name.best.csv"
        rm -f "$csv"
    done
fi
echo "done: $out" >&2
