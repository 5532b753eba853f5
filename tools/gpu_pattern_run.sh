#!/usr/bin/env bash
# Run or continue a pattern study on the GPU host inside one command's time limit, then bring back
# what is compact: the run's log, its analysis (warpdem analyze: landings.csv, summary.json) and its
# frames as height fields (tools/export_heightfields.py), packed in $OUT/<name>.tar.gz.
#   LIMIT=480 bash tools/gpu_pattern_run.sh configs/studies/mono_stripes_g3_f60.yaml /tmp/runs/stripes
# A second call with the same RUN_DIR resumes from the last checkpoint (warpdem run --resume).
# The run is stopped with SIGINT at LIMIT seconds (warpdem keeps the last checkpoint; the frames
# after it are redone on resume). RUN_ARGS go to `warpdem run`, e.g.
# RUN_ARGS="--set output.checkpoint_every_cycles=2" (a run cut short then loses at most 2 cycles).
# ANALYZE=0 skips the analysis and the height fields (a call that a resume will finish).
set -uo pipefail
export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH} PYTHONUNBUFFERED=1
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
cfg=$1; run=$2; name=$(basename "$run"); R=$OUT/$name; mkdir -p "$R"
if [ -f "$run/checkpoint.npz" ]; then
  timeout -s INT ${LIMIT:-480} python3 -m warpdem run --resume "$run" --device cuda:0 2>&1 | grep -v "^Module" > "$R/run_stdout.txt"
else
  timeout -s INT ${LIMIT:-480} python3 -m warpdem run "$cfg" --out "$run" --device cuda:0 ${RUN_ARGS:-} 2>&1 | grep -v "^Module" > "$R/run_stdout.txt"
fi
tail -5 "$R/run_stdout.txt"
cp "$run/log.txt" "$run/config.yaml" "$R/" 2>/dev/null
if [ "${ANALYZE:-1}" = 1 ]; then  # ANALYZE=0: run only (a first call that a resume will finish)
  python3 -m warpdem analyze "$run" 2>&1 | tail -3
  cp -r "$run/analysis" "$R/" 2>/dev/null
  python3 tools/export_heightfields.py "$run" "$R/heightfields.npz" 2>&1 | tail -1
fi
tar czf "$OUT/$name.tar.gz" -C "$OUT" "$name" && rm -rf "$R"
ls -la "$OUT"
