#!/usr/bin/env bash
# The timing-sensitive test files, run RUNS times in a row beside three busy loops
# (issue 17: "the suite passes 20 times in a row under three busy-loop processes").
#
#   bash bench/stress_suite.sh [RUNS] [OUT]   (defaults: 20, ${TMPDIR:-/tmp}/simplugin-stress.txt)
#
# Uses the checkout's .venv (made by .ci/run). Prints one line a run and the count of
# failing runs; each run's full output is kept as OUT.runN.log.
set -u
cd "$(dirname "$0")/.."
runs=${1:-20}
out=${2:-${TMPDIR:-/tmp}/simplugin-stress.txt}
files=(tests/test_ambient.py tests/test_bus_sources.py tests/test_budget.py
       tests/test_app.py tests/test_frame.py tests/test_sky.py)
hogs=()
for _ in 1 2 3; do ( while :; do :; done ) & hogs+=($!); done
trap 'kill "${hogs[@]}" 2>/dev/null' EXIT
: > "$out"
fails=0
for r in $(seq 1 "$runs"); do
    .venv/bin/python -m pytest -q -p no:cacheprovider "${files[@]}" > "$out.run$r.log" 2>&1
    rc=$?
    echo "run $r rc=$rc $(tail -1 "$out.run$r.log")" | tee -a "$out"
    [ "$rc" -ne 0 ] && fails=$((fails + 1))
done
echo "failing runs: $fails of $runs" | tee -a "$out"
