#!/usr/bin/env bash
# GPU-host session: tests on cuda:0 and the throughput benchmark; results under $OUT.
# Run after the staging steps of the developers' brief (warp installed, ~/warp-env.sh sourced).
set -uo pipefail
export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH} PYTHONUNBUFFERED=1
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
if [ -d .gpuhost/py ]; then python3 -m pip install -q --no-index --no-deps .gpuhost/py/*.whl >/dev/null 2>&1; fi
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv | tee "$OUT/gpu.txt"
if [ "${RUN_TESTS:-1}" = 1 ]; then
  # the device-parametrised tests; the host lacks hypothesis and pyvista, so other files may not collect
  python3 -m pytest -q -p no:cacheprovider --continue-on-collection-errors \
    ${TESTS:-tests/test_restitution.py tests/test_container.py tests/test_neighbors.py} -k "cuda" 2>&1 | tail -25 | tee "$OUT/pytest_cuda.txt"
fi
python3 -m warpdem.bench --device cuda:0 --cases ${CASES:-mono binary} --variants ${VARIANTS:-graph nograph stats} --warmup ${WARMUP:-3000} \
  --steps ${STEPS:-3000} ${BENCH_ARGS:-} --json "$OUT/bench.json" 2>&1 | grep -v "^Module" | tee "$OUT/bench.txt"
