#!/usr/bin/env bash
# The benchmarks on the real recordings in ../shared/data (minutes, not part of ctest).
#   bash bench/run_all.sh BIN_DIR
set -euo pipefail
bin=${1:?usage: run_all.sh BIN_DIR}
echo "== estimator: back-end x recording (accuracy vs ground truth, time per sample)"
"$bin/compare_backends" --repeats=3
echo
echo "== defaults by leave-one-recording-out (in-sample, leave-one-out, worst recording)"
"$bin/loo_defaults" --per_recording=false
echo
echo "== online estimator: lags 0 / 0.2 / 1 / 5 s against the batch and a Mahony filter, memory over an hour"
"$bin/online_bench"
echo
echo "== stitcher: PSNR against the world photograph and Mpx/s"
"$bin/stitch_bench"
echo
echo "== vision-aided orientation (issue 9): IMU-only vs camera + IMU, rig 2.7 deg, +35 ms, 8 ms blur"
"$bin/vision_bench" --recordings=1,2,3
echo
echo "== camera faults: mis-stamped, frozen and wrong-view frames found against the gyro"
"$bin/camera_fault_bench" --recordings=1,2,3
if [[ -f "$bin/../python/orientrack/__init__.py" ]]; then
  echo
  echo "== Python binding: overhead of orientrack.solve() over the library call and the CLI"
  PYTHONPATH="$bin/../python" /usr/bin/python3 "$(dirname "$0")/python_overhead.py" --bin="$bin"
fi
