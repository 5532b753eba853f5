#!/usr/bin/env bash
# GPU-host session: tests on cuda:0 and the throughput benchmark; results under $OUT.
# RUN_TESTS=0 skips the tests, RUN_BENCH=0 the benchmark; TESTS, CASES, VARIANTS, WARMUP, STEPS,
# BENCH_ARGS override the defaults (for example CASES="mono mixed binary binary_mixed").
# Run after the staging steps of the developers' brief (warp installed, ~/warp-env.sh sourced).
set -uo pipefail
export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH} PYTHONUNBUFFERED=1
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
if [ -d .gpuhost/py ]; then python3 -m pip install -q --no-index --no-deps .gpuhost/py/*.whl >/dev/null 2>&1; fi
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv | tee "$OUT/gpu.txt"
# The device-parametrised suite (every test taking the `device` fixture of tests/conftest.py), on
# its own: python3 -m pytest -q -k cuda $DEVICE_TESTS
DEVICE_TESTS=$(tr "\n" " " < tools/device_tests.txt)  # the one list, shared with tools/gpu_perf_session.sh
if [ "${RUN_TESTS:-1}" = 1 ]; then
  # the device-parametrised tests; the host lacks hypothesis and pyvista, so other files may not collect.
  # Full log (-rA: the printed measurements of passed tests too) in pytest_cuda_log.txt
  python3 -m pytest -q -rA -p no:cacheprovider --continue-on-collection-errors \
    ${TESTS:-$DEVICE_TESTS} -k "cuda" 2>&1 | tee "$OUT/pytest_cuda_log.txt" | tail -25 | tee "$OUT/pytest_cuda.txt"
fi
[ "${RUN_BENCH:-1}" = 1 ] || exit 0
python3 -m warpdem.bench --device cuda:0 --cases ${CASES:-mono binary} --variants ${VARIANTS:-graph nograph stats} --warmup ${WARMUP:-3000} \
  --steps ${STEPS:-3000} ${BENCH_ARGS:-} --json "$OUT/bench.json" 2>&1 | grep -v "^Module" | tee "$OUT/bench.txt"
