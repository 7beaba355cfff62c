#!/usr/bin/env bash
# Regenerates every committed file in results/ from the shipped scenarios.
#
#   scripts/regenerate_results.sh [GRASPOPT]
#
# GRASPOPT is the binary to run (default: target/release/graspopt, built first with
# `cargo build --release` when it is the default and missing). For each file in results/:
#   - results/NAME.csv (with or without NAME.best.csv beside it):
#       graspopt sweep scenarios/NAME.toml --quiet -o results/NAME.csv
#     which writes the CSV and, for a scenario with [select], its best list;
#   - results/NAME.best.csv alone (no full CSV is committed):
#       graspopt sweep scenarios/NAME.toml --quiet --no-csv -o results/NAME.csv
#     which writes the best list only;
#   - results/NAME.svg:
#       graspopt draw scenarios/NAME.toml [--best] -o results/NAME.svg
#     with --best where the scenario has [select] (its best point), grid point 0 otherwise;
#   - results/robust_fixture_bracket.nominal.svg (the study of README, "Robust planning"):
#       graspopt draw scenarios/robust_fixture_bracket.toml --index 204 --robust-worst
#     the nominal optimum (grid point 204, the largest weighted λ_min of the ok points) beside
#     its worst perturbation.
# These are the commands tests/scenarios.rs, tests/draw.rs and tests/plan_draw.rs compare the
# committed files with. Only files that already exist in results/ are written; a file whose
# scenario is missing is an error (exit 2). Run from anywhere: paths are the repository's.
set -euo pipefail

die() { echo "regenerate_results.sh: $*" >&2; exit 2; }

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if [[ $# -gt 1 ]]; then
    die "usage: scripts/regenerate_results.sh [GRASPOPT]"
fi
if [[ $# -eq 1 ]]; then
    bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
else
    bin="$root/target/release/graspopt"
    if [[ ! -x "$bin" ]]; then
        cargo build --release
    fi
fi
[[ -x "$bin" ]] || die "$bin is not an executable"

shopt -s nullglob
n=0
for file in results/*.csv results/*.svg; do
    base="$(basename "$file")"
    case "$base" in
    *.best.csv)
        name="${base%.best.csv}"
        # Written together with the full CSV where that is committed too.
        [[ -e "results/$name.csv" ]] && continue
        kind=best
        ;;
    *.csv)
        name="${base%.csv}"
        kind=csv
        ;;
    robust_fixture_bracket.nominal.svg)
        name=robust_fixture_bracket
        kind=nominal_worst
        ;;
    *.svg)
        name="${base%.svg}"
        kind=svg
        ;;
    esac
    scenario="scenarios/$name.toml"
    [[ -e "$scenario" ]] || die "results/$base has no scenario $scenario"
    case "$kind" in
    csv)
        had_best=false
        [[ -e "results/$name.best.csv" ]] && had_best=true
        "$bin" sweep "$scenario" --quiet -o "results/$name.csv" >/dev/null
        # A best list that is not committed is not written.
        $had_best || rm -f "results/$name.best.csv"
        ;;
    best) "$bin" sweep "$scenario" --quiet --no-csv -o "results/$name.csv" >/dev/null ;;
    nominal_worst)
        "$bin" draw "$scenario" --index 204 --robust-worst -o "results/$base" >/dev/null
        ;;
    svg)
        if grep -q '^\[select\]' "$scenario"; then
            "$bin" draw "$scenario" --best -o "results/$name.svg" >/dev/null
        else
            "$bin" draw "$scenario" -o "results/$name.svg" >/dev/null
        fi
        ;;
    esac
    echo "regenerated results/$base"
    n=$((n + 1))
done
echo "$n files regenerated with $bin"
