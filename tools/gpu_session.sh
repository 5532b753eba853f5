#!/usr/bin/env bash
# One GPU-host measurement after the staging steps (warp installed, ~/warp-env.sh sourced):
# the CUDA tests and the benchmark of this tree (tools/gpu_check.sh), the same benchmark of a
# base tree (BASE, default .gpuhost/base: a copy of the previous commit with warpdem/kernels
# filled in) in the same session, and the sweep benchmark (tools/sweep_bench.py; needs dask from
# .gpuhost/py). Results under $OUT.
set -uo pipefail
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
BASE=${BASE:-.gpuhost/base}
export PYTHONUNBUFFERED=1
TESTS=${TESTS:-"tests/test_restitution.py tests/test_container.py tests/test_neighbors.py"} \
  VARIANTS=${VARIANTS:-"graph stats"} bash tools/gpu_check.sh
if [ -d "$BASE" ]; then
  (cd "$BASE" && PYTHONPATH=$PWD python3 -m warpdem.bench --device cuda:0 --cases ${CASES:-mono binary} \
      --variants ${VARIANTS:-graph stats} --warmup ${WARMUP:-3000} --steps ${STEPS:-3000} \
      --json "$OUT/bench_base.json" 2>&1 | grep -v "^Module" | tee "$OUT/bench_base.txt")
fi
if [ "${SWEEP:-1}" = 1 ]; then
  PYTHONPATH=$PWD timeout ${SWEEP_LIMIT:-240} python3 tools/sweep_bench.py --gpus 1 --points 4 --out "$OUT/sweep" \
    2>&1 | tail -30 | tee "$OUT/sweep_bench.txt"
  cp "$OUT"/sweep/*.json "$OUT"/ 2>/dev/null; rm -rf "$OUT/sweep"
fi
