#!/usr/bin/env bash
# The main job end to end on the embedded default (recording 1 and one world photograph):
# calibrate, solve, evaluate against VICON with plots, render camera frames from the photograph
# along the VICON motion, stitch the panorama with the solved trajectory, with VICON and with
# plain gyro integration. Usage: tools/demo.sh BIN_DIR OUT_DIR
set -euo pipefail
bin=${1:?usage: demo.sh BIN_DIR OUT_DIR}
out=${2:?usage: demo.sh BIN_DIR OUT_DIR}
here=$(cd "$(dirname "$0")/.." && pwd)
data=$here/data
mkdir -p "$out/plots"
step() { printf '\n== %s\n' "$*"; }

step "calibration (static period, biases in raw counts)"
"$bin/calibrate_imu" --imu="$data/imuRaw1.p" | tee "$out/calibration.txt"

step "solve: Levenberg-Marquardt on Ceres (flagfile data/solve_trajectory.flags), and gyro integration"
"$bin/solve_trajectory" --flagfile="$data/solve_trajectory.flags" --imu="$data/imuRaw1.p" \
  --out="$out/trajectory.csv" --summary="$out/summary.json"
"$bin/solve_trajectory" --imu="$data/imuRaw1.p" --backend=gyro --quiet \
  --out="$out/trajectory_gyro.csv" --summary="$out/summary_gyro.json"
"$bin/solve_trajectory" --imu="$data/imuRaw1.p" --backend=pgd --quiet \
  --out="$out/trajectory_pgd.csv" --summary="$out/summary_pgd.json"

step "evaluate against VICON (degrees RMSE; plots in $out/plots)"
"$bin/evaluate_trajectory" --trajectory="$out/trajectory.csv" --truth="$data/viconRot1.p" \
  --plots_dir="$out/plots" --summary="$out/summary.json,$out/summary_pgd.json" \
  --json_out="$out/errors.json"
"$bin/evaluate_trajectory" --trajectory="$out/trajectory_gyro.csv" --truth="$data/viconRot1.p" \
  --json_out="$out/errors_gyro.json"

step "render camera frames from the world photograph along the VICON motion (10 Hz)"
"$bin/render_camera_frames" --world="$data/indoor_kiara_2k.jpg" --trajectory="$data/viconRot1.p" \
  --out="$out/cam1.p" --rate_hz=10 --noise_std=1.5

step "stitch: solved trajectory, VICON, gyro integration"
for which in solved vicon gyro; do
  case $which in
    solved) trajectory=$out/trajectory.csv ;;
    vicon) trajectory=$data/viconRot1.p ;;
    gyro) trajectory=$out/trajectory_gyro.csv ;;
  esac
  "$bin/stitch_panorama" --cam="$out/cam1.p" --trajectory="$trajectory" \
    --out="$out/panorama_$which.png" --summary="$out/stitch_$which.json"
done
rm -f "$out/cam1.p"  # 320 MB of frames; re-render with the command above to keep them

step "done: $out"
ls -1 "$out" "$out/plots"
