#!/bin/bash
# The issue-11 figures of docs/performance.md (sessions 5 and 6): this checkout against an older
# revision, in alternating processes, on an otherwise idle machine. About 5 minutes.
#
#   bash bench/compare_versions.sh [OLD_REV (default 8610d10)] [OUTDIR (default /tmp/measure)]
#
# OLD_REV is checked out with `git worktree` beside the repository (removed at the end) and
# run with this checkout's virtual environment (PYTHONPATH first).
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
REV=${1:-8610d10}
OUT=${2:-/tmp/measure}; mkdir -p "$OUT"
OLDDIR=$(mktemp -d)/old
git -C "$ROOT" worktree add --detach "$OLDDIR" "$REV" >/dev/null
trap 'git -C "$ROOT" worktree remove --force "$OLDDIR"' EXIT
PY=$ROOT/.venv/bin/python
NEW="env -C $ROOT $PY -m simplugin"
OLD="env -C $OLDDIR PYTHONPATH=$OLDDIR $PY -m simplugin"
log() { echo "== $(date -u +%T) $*" | tee -a "$OUT/all.log"; }
B="bench --cameras tower_cab,overview --sizes 640x360,1280x720,1920x1080 --times 12:00 --weathers clear --frames 20"
for r in 1 2; do
  log "bench old $r"; $OLD $B > "$OUT/bench_old_$r.txt" 2>&1
  log "bench new $r"; $NEW $B > "$OUT/bench_new_$r.txt" 2>&1
done
log "ab 640"; $NEW bench --ab base "nocull=R:cull_faces=false" floor trivial --size 640x360 --rounds 8 --frames 5 > "$OUT/ab_640.txt" 2>&1
log "ab 1280"; $NEW bench --ab base "nocull=R:cull_faces=false" floor trivial --size 1280x720 --rounds 8 --frames 4 > "$OUT/ab_1280.txt" 2>&1
for t in 12:00 19:00 22:30; do
  log "sky ab $t"; $NEW bench --ab screen=R:sky_dome=false base --size 1280x720 --time $t --rounds 6 --frames 4 > "$OUT/sky_ab_$t.txt" 2>&1
done
log "python"; env -C $ROOT LP_NUM_THREADS=0 $PY bench/bench_python.py --frames 200 > "$OUT/python_new.txt" 2>&1
env -C $OLDDIR PYTHONPATH=$OLDDIR LP_NUM_THREADS=0 $PY bench/bench_python.py --frames 200 > "$OUT/python_old.txt" 2>&1
log "upscale"; env -C $ROOT $PY bench/bench_upscale.py --scales 0.5,0.25 > "$OUT/upscale.txt" 2>&1
for r in 1 2; do
  mkdir -p "$OUT/demo_old_$r" "$OUT/demo_new_$r"; log "demo old $r"; $OLD demo --offscreen --frames 600 --out "$OUT/demo_old_$r" > "$OUT/demo_old_$r.txt" 2>&1
  log "demo new $r"; $NEW demo --offscreen --frames 600 --out "$OUT/demo_new_$r" > "$OUT/demo_new_$r.txt" 2>&1
done
for s in 640x360 1280x720 1920x1080; do
  log "adapt $s"; $NEW run --source none --offscreen --size $s --budget-policy adapt --frames 2000 --report "$OUT/adapt_$s.json" > "$OUT/adapt_$s.txt" 2>&1
done
log "report 640 tower"; $NEW run --source none --offscreen --size 640x360 --frames 1000 --report "$OUT/report_640.json" > "$OUT/report_640.txt" 2>&1
log "adapt frame"; env -C $ROOT $PY bench/bench_adapt_frame.py --size 1280x720 --scale 0.25 --level 6 --out "$OUT/adapt_025" > "$OUT/adapt_frame.txt" 2>&1
log done
