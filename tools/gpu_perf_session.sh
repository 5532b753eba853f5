#!/usr/bin/env bash
# One GPU-host performance measurement (after the staging steps: warp installed, ~/warp-env.sh sourced):
# the CUDA-parametrised tests, then the per-kernel profile (tools/profile_step.py) and the benchmark
# (warpdem bench), the pair-kernel ablation (tools/ablate_pair_forces.py) of this tree and of a base tree (BASE, default .gpuhost/base: `git archive` of the
# commit before the perf work), alternated in one session on one card. Everything lands in
# $OUT/perf.tar.gz (one file: the host returns at most eight).
#   CASES="mono binary dense" STEPS=2000 WARMUP=1000 bash tools/gpu_perf_session.sh
# LIMIT (seconds, default 540): every stage runs under what is left of it, so the archive is always written.
set -uo pipefail
ROOT=$PWD
DEADLINE=$(( SECONDS + ${LIMIT:-540} ))
left() { local l=$(( DEADLINE - SECONDS - 5 )); [ $l -gt 1 ] && echo $l || echo 1; }
OUT=${OUT:-/tmp/out}; R=$OUT/perf; mkdir -p "$R"
BASE=$(cd "${BASE:-.gpuhost/base}" 2>/dev/null && pwd || true)
ORIG_PYTHONPATH=${PYTHONPATH:-}
export PYTHONPATH=$ROOT${ORIG_PYTHONPATH:+:$ORIG_PYTHONPATH} PYTHONUNBUFFERED=1
CASES=${CASES:-mono binary dense mixed binary_mixed pattern_mixed}
BASE_CASES=${BASE_CASES:-mono binary dense}  # the cases the base tree has
STEPS=${STEPS:-2000}; WARMUP=${WARMUP:-1000}
if [ -d .gpuhost/py ]; then python3 -m pip install -q --no-index --no-deps .gpuhost/py/*.whl >/dev/null 2>&1; fi
{ nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv; git log -1 --format=%H 2>/dev/null;
  command -v ncu nsys || echo "no ncu/nsys on this host"; } > "$R/gpu.txt" 2>&1
cat "$R/gpu.txt"
if [ "${RUN_TESTS:-1}" = 1 ]; then
  timeout $(( $(left) < ${TEST_LIMIT:-200} ? $(left) : ${TEST_LIMIT:-200} )) python3 -m pytest -q -p no:cacheprovider --continue-on-collection-errors \
    ${TESTS:-$(tr "\n" " " < tools/device_tests.txt)} -k cuda 2>&1 | tail -25 \
    | tee "$R/pytest_cuda.txt"
fi
profile() {  # tree label cases (none: skipped)
  [ -z "$3" ] && return
  (cd "$1" && PYTHONPATH=$1${ORIG_PYTHONPATH:+:$ORIG_PYTHONPATH} timeout $(left) python3 "$ROOT/tools/profile_step.py" \
     --cases $3 ${PROFILE_ARGS:---steps 200} --json "$R/profile_$2.json" 2>&1 | grep -v "^Module" \
     | tee "$R/profile_$2.txt")
}
bench() {  # tree label cases variants (no cases: skipped)
  [ -z "$3" ] && return
  (cd "$1" && PYTHONPATH=$1${ORIG_PYTHONPATH:+:$ORIG_PYTHONPATH} timeout $(left) python3 -m warpdem.bench --device cuda:0 \
     --cases $3 --variants ${4:-graph} --settle ${SETTLE:-2e-3} --warmup $WARMUP --steps $STEPS --json "$R/bench_$2.json" 2>&1 \
     | grep -v "^Module" | tee "$R/bench_$2.txt")
}
ablate() {  # cases (none: skipped): the pair kernel against its stripped copies, scrambled and sorted
  [ -z "$1" ] && return
  timeout $(left) python3 tools/ablate_pair_forces.py --cases $1 --sorted --json "$R/ablate.json" 2>&1 \
    | grep -v "^Module" | tee "$R/ablate.txt"
}
ablate "${ABLATE_CASES-mixed}"
profile "$ROOT" new "${PROFILE_CASES-mono binary mixed}"
[ -n "$BASE" ] && profile "$BASE" base "${BASE_PROFILE_CASES-mono binary}"
bench "$ROOT" new "$CASES" graph
[ -n "$BASE" ] && bench "$BASE" base "$BASE_CASES" graph  # right after: the comparison survives a short LIMIT
# what the spatial sort gains (the mixed beds are scrambled; the default never sorts)
bench "$ROOT" new_sorted "${SORTED_CASES-mixed binary_mixed}" sorted
bench "$ROOT" new_reference "${REFERENCE_CASES-}" reference  # the straightforward engine (graph rows: bench_new)
bench "$ROOT" new_stats "${STATS_CASES-binary}" stats
bench "$ROOT" new_fp64 "${FP64_CASES-binary binary_mixed}" fp64  # float64 contact-history storage
bench "$ROOT" new_graph16 "${GRAPH16_CASES-mixed}" graph16  # 16 steps to a graph launch
tar czf "$OUT/perf.tar.gz" -C "$OUT" perf && rm -rf "$R"
