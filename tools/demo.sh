#!/usr/bin/env bash
# The main job end to end on the embedded default (recording 1 and one world photograph):
# calibrate, solve, evaluate against VICON with plots, render camera frames from the photograph
# along the VICON motion, stitch the panorama with the solved trajectory, with VICON and with
# plain gyro integration; then frames with a rig (the camera turned against the body, its clock
# offset, motion blur), the vision-aided solve on them, and the panorama stitched with its camera
# trajectory. Prints each panorama's PSNR against the photograph, as stitched and aligned. Usage: tools/demo.sh BIN_DIR OUT_DIR
set -euo pipefail
bin=${1:?usage: demo.sh BIN_DIR OUT_DIR}
out=${2:?usage: demo.sh BIN_DIR OUT_DIR}
here=$(cd "$(dirname "$0")/.." && pwd)
data=$here/data
world=$data/indoor_kiara_2k.jpg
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

step "online: the same model as a fixed-lag smoother, causal (lag 0) and at a lag of 1 s"
for lag in 0 1; do
  "$bin/solve_trajectory" --online --lag_s=$lag --imu="$data/imuRaw1.p" --quiet \
    --out="$out/trajectory_online_lag$lag.csv" --summary="$out/summary_online_lag$lag.json"
  "$bin/evaluate_trajectory" --trajectory="$out/trajectory_online_lag$lag.csv" \
    --truth="$data/viconRot1.p" --json_out="$out/errors_online_lag$lag.json"
done

# The frames are rendered along the motion VICON's orientations describe: viconRot1's logger
# stamped many samples late (by up to 13 ms), --repair_late_stamps puts them back on its period.
step "render camera frames from the world photograph along the VICON motion (10 Hz)"
"$bin/render_camera_frames" --world="$world" --trajectory="$data/viconRot1.p" \
  --repair_late_stamps --out="$out/cam1.p" --rate_hz=10 --noise_std=1.5

step "stitch: solved trajectory, VICON, gyro integration"
for which in solved vicon gyro; do
  repair=--norepair_late_stamps
  case $which in
    solved) trajectory=$out/trajectory.csv ;;
    vicon) trajectory=$data/viconRot1.p repair=--repair_late_stamps ;;
    gyro) trajectory=$out/trajectory_gyro.csv ;;
  esac
  "$bin/stitch_panorama" --cam="$out/cam1.p" --trajectory="$trajectory" "$repair" \
    --out="$out/panorama_$which.png" --summary="$out/stitch_$which.json" --reference="$world"
done
rm -f "$out/cam1.p"  # 320 MB of frames; re-render with the command above to keep them

step "render frames with a rig: camera turned (2, -1.5, 1) deg, clock +35 ms, 8 ms exposure (5 Hz)"
"$bin/render_camera_frames" --world="$world" --trajectory="$data/viconRot1.p" \
  --repair_late_stamps --out="$out/cam1_rig.p" --rate_hz=5 --noise_std=1.5 \
  --camera_rotation_deg=2,-1.5,1 \
  --time_offset_s=0.035 --exposure_s=0.008

step "vision-aided solve: the frames join the IMU problem; the rig is estimated with it"
"$bin/solve_trajectory" --flagfile="$data/solve_trajectory.flags" --imu="$data/imuRaw1.p" \
  --cam="$out/cam1_rig.p" --camera_out="$out/camera_vision.csv" \
  --out="$out/trajectory_vision.csv" --summary="$out/summary_vision.json"
"$bin/evaluate_trajectory" --trajectory="$out/trajectory_vision.csv" --truth="$data/viconRot1.p" \
  --json_out="$out/errors_vision.json"

step "stitch the rig's frames: vision-aided camera trajectory (less the frames it dropped), and the IMU-only body trajectory"
"$bin/stitch_panorama" --cam="$out/cam1_rig.p" --trajectory="$out/camera_vision.csv" \
  --exclude_frames_from="$out/summary_vision.json" \
  --out="$out/panorama_vision.png" --summary="$out/stitch_vision.json" --reference="$world"
"$bin/stitch_panorama" --cam="$out/cam1_rig.p" --trajectory="$out/trajectory.csv" \
  --out="$out/panorama_solved_rig.png" --summary="$out/stitch_solved_rig.json" --reference="$world"
rm -f "$out/cam1_rig.p"

# One JSON number by key from an indented summary file.
json_number() { sed -n "s/^ *\"$1\": \([-0-9.eE+]*\),\{0,1\}$/\1/p" "$2" | head -n 1; }
step "PSNR against the photograph (covered pixels, W = 1920): as stitched, and after the one constant rotation that fits best"
printf '%-24s %-32s %8s %11s\n' panorama "frames / trajectory" PSNR_dB aligned_dB
for row in "vicon:10 Hz, no rig / VICON" "solved:10 Hz, no rig / IMU-only" \
  "gyro:10 Hz, no rig / gyro integration" "solved_rig:5 Hz, rig / IMU-only body" \
  "vision:5 Hz, rig / vision-aided camera"; do
  which=${row%%:*}
  printf '%-24s %-32s %8.2f %11.2f\n' "panorama_$which.png" "${row#*:}" \
    "$(json_number psnr_db "$out/stitch_$which.json")" \
    "$(json_number psnr_aligned_db "$out/stitch_$which.json")"
done
printf 'vision-aided rig: R_body_camera %s deg (rendered 2, -1.5, 1), time offset %s s (rendered 0.035)\n' \
  "$(tr -d ' \n' <"$out/summary_vision.json" | sed -n 's/.*"camera_body_rotation_deg":\[\([^]]*\)\].*/\1/p')" \
  "$(json_number camera_time_offset_s "$out/summary_vision.json")"

step "done: $out"
ls -1 "$out" "$out/plots"
