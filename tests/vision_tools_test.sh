#!/usr/bin/env bash
# solve_trajectory --cam on bad camera input (issue 9, "Bad input"). Frames are rendered at 5 Hz
# over 10 s of recording 1 (its IMU-only solution from t0 + 8 s to t0 + 18 s, after the 7.8 s
# rest, as a CSV: the tools have no VICON-to-CSV converter and the frames only need a motion the
# IMU agrees with), from worlds made here:
#   - good frames with a rig (positive control): exit 0, vision used, rig offset found;
#   - frames of another recording (timestamps + 1000 s), a uniform world, a black world,
#     repetitive texture (a checkerboard): exit 0 where the IMU-only answer stands, one warning
#     line "vision not used: <reason>", the outputs written, the summary says so;
#   - a frame size other than the calibration file's (120 x 160 frames, a 752 x 480 sensor.yaml),
#     a calibration file missing a key, an unknown distortion model: exit 1, one line naming the
#     file and both sizes or the key, nothing written;
#   - bad flags (--camera_rotation_sigma_deg=0, --camera_out without --cam, --cam with
#     --out_dir): exit 2, one line naming the flag, nothing written.
#
#   bash tests/vision_tools_test.sh BIN_DIR
# Prints one line per case; exits 1 if any case fails.
set -uo pipefail
export LC_ALL=C  # the world images are built byte by byte

if [[ $# -ne 1 ]]; then
  echo "usage: $0 BIN_DIR" >&2
  exit 2
fi
bin=$1
tests_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=$(dirname "$tests_dir")
imu=$source_dir/data/imuRaw1.p
photo=$source_dir/data/indoor_kiara_2k.jpg
work=$(mktemp -d "${TMPDIR:-/tmp}/vision_tools_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=$work/out  # solve_trajectory writes here
mkdir -p "$out"
passed=0
failed=0
started=$SECONDS

report() {  # report OK|FAIL LABEL DETAIL
  if [[ $1 == OK ]]; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
  printf '%-4s %-48s %s\n' "$1" "$2" "$3"
}

die() {
  echo "FAIL setup: $*"
  exit 1
}

# ---------------------------------------------------------------------------------------------
# Inputs.
"$bin/solve_trajectory" --imu="$imu" --out="$work/traj_full.csv" --quiet 2>"$work/setup.log" ||
  die "solve_trajectory: $(head -c 300 "$work/setup.log")"
# 10 s of it, and the same 10 s 1000 s later (another recording's clock).
awk -F, -v OFS=, 'NR == 1 { print; next } NR == 2 { t0 = $1 }
  $1 >= t0 + 8 && $1 <= t0 + 18 { print }' "$work/traj_full.csv" >"$work/traj_10s.csv"
awk -F, -v OFS=, 'NR == 1 { print; next } { $1 = sprintf("%.6f", $1 + 1000); print }' \
  "$work/traj_10s.csv" >"$work/traj_10s_later.csv"

# Worlds, 1024 x 512 netpbm: uniform grey, black, and a checkerboard of 16 px squares (5.6 deg, ~30 px in a frame).
world_uniform() {  # world_uniform OCTAL_BYTE FILE
  { printf 'P6\n1024 512\n255\n'; head -c $((1024 * 512 * 3)) /dev/zero | tr '\0' "\\$1"; } >"$2"
}
world_uniform 200 "$work/world_grey.ppm"
world_uniform 000 "$work/world_black.ppm"
{
  # Bash strings hold no NUL: dark squares are level 40, light ones 215.
  light=$(printf '\327%.0s' {1..16})
  dark=$(printf '\050%.0s' {1..16})
  row_a="" row_b=""
  for ((i = 0; i < 32; ++i)); do row_a+="$light$dark" row_b+="$dark$light"; done
  printf 'P5\n1024 512\n255\n'
  for ((band = 0; band < 32; ++band)); do
    for ((r = 0; r < 16; ++r)); do
      if ((band % 2 == 0)); then printf '%s' "$row_a"; else printf '%s' "$row_b"; fi
    done
  done
} >"$work/world_checker.pgm"

render() {  # render WORLD TRAJECTORY OUT [FLAGS...]
  local world=$1 trajectory=$2 cam=$3
  shift 3
  "$bin/render_camera_frames" --world="$world" --trajectory="$trajectory" --out="$cam" \
    --rate_hz=5 --noise_std=1.5 "$@" >/dev/null 2>"$work/render.log" ||
    die "render_camera_frames $cam: $(tail -c 300 "$work/render.log")"
}
rig=(--camera_rotation_deg=2,-1.5,1 --time_offset_s=0.035)
render "$photo" "$work/traj_10s.csv" "$work/cam_good.p" "${rig[@]}"
render "$photo" "$work/traj_10s_later.csv" "$work/cam_later.p"
render "$work/world_grey.ppm" "$work/traj_10s.csv" "$work/cam_grey.p"
render "$work/world_black.ppm" "$work/traj_10s.csv" "$work/cam_black.p"
render "$work/world_checker.pgm" "$work/traj_10s.csv" "$work/cam_checker.p"
render "$photo" "$work/traj_10s.csv" "$work/cam_small.p" --rows=120 --cols=160
frames=50  # 10 s at 5 Hz

# ---------------------------------------------------------------------------------------------
# solve CAM ARGS...: solve_trajectory --cam=CAM --out, --summary and --camera_out in $out. Sets
# status, stderr_lines (array) and summary (the summary's text, "" if none).
solve() {
  local cam=$1
  shift
  rm -rf "${out:?}"/*
  "$bin/solve_trajectory" --imu="$imu" --cam="$cam" --out="$out/traj.csv" \
    --summary="$out/summary.json" --camera_out="$out/camera.csv" --quiet "$@" \
    >/dev/null 2>"$work/stderr"
  status=$?
  mapfile -t stderr_lines <"$work/stderr"
  summary=""
  [[ -f $out/summary.json ]] && summary=$(<"$out/summary.json")
}

# A JSON scalar of the summary by key (the summary is indented, one key per line).
json_value() {
  local line
  line=$(grep -m1 "\"$1\": " <<<"$summary") || return 1
  line=${line#*: }
  line=${line%,}
  printf '%s' "${line//\"/}"
}

# check_fallback LABEL CAM REASON_PATTERN: exit 0, exactly one warning line with "vision not
# used: " and the reason, every output written, vision_used false with the reason in the summary.
check_fallback() {
  local label=$1 cam=$2 pattern=$3
  solve "$cam"
  local problems=()
  ((status == 0)) || problems+=("exit $status")
  ((${#stderr_lines[@]} == 1)) || problems+=("${#stderr_lines[@]} stderr lines")
  [[ ${stderr_lines[0]:-} == *"warning: "*"vision not used: "* ]] || problems+=("no warning")
  [[ ${stderr_lines[0]:-} == *$pattern* ]] || problems+=("warning without '$pattern'")
  [[ -s $out/traj.csv && -f $out/camera.csv ]] || problems+=("outputs missing")
  [[ $(json_value vision_used) == false ]] || problems+=("vision_used not false")
  [[ $(json_value vision_skipped_reason) == *$pattern* ]] ||
    problems+=("vision_skipped_reason without '$pattern'")
  if ((${#problems[@]} == 0)); then
    report OK "$label" "${stderr_lines[0]#*vision not used: }"
  else
    report FAIL "$label" "${problems[*]}; stderr: ${stderr_lines[*]:0:2}"
  fi
}

# check_fails LABEL STATUS PATTERN SOLVE_ARGS...: that exit status, one stderr line containing
# PATTERN, nothing in $out.
check_fails() {
  local label=$1 want=$2 pattern=$3
  shift 3
  rm -rf "${out:?}"/*
  "$bin/solve_trajectory" "$@" >/dev/null 2>"$work/stderr"
  status=$?
  mapfile -t stderr_lines <"$work/stderr"
  local left
  left=$(ls -A "$out")
  local problems=()
  ((status == want)) || problems+=("exit $status, want $want")
  ((${#stderr_lines[@]} == 1)) || problems+=("${#stderr_lines[@]} stderr lines")
  [[ ${stderr_lines[0]:-} == *$pattern* ]] || problems+=("message without '$pattern'")
  [[ -z $left ]] || problems+=("left: $left")
  if ((${#problems[@]} == 0)); then
    report OK "$label" "${stderr_lines[0]}"
  else
    report FAIL "$label" "${problems[*]}; stderr: ${stderr_lines[*]:0:2}"
  fi
}

# ---------------------------------------------------------------------------------------------
# Positive control: the photograph with a rig; vision is used and finds the clock offset.
solve "$work/cam_good.p"
offset=$(json_value camera_time_offset_s)
rows=$(($(wc -l <"$out/camera.csv" 2>/dev/null || echo 0) - 1))
if ((status == 0)) && [[ $(json_value vision_used) == true && -z $(json_value vision_skipped_reason) ]] &&
  ((${#stderr_lines[@]} == 0)) && ((rows >= frames - 2)) &&
  awk -v o="$offset" 'BEGIN { exit !(o > 0.030 && o < 0.040) }'; then
  report OK "good frames with a rig: vision used" "time offset $offset s (rendered 0.035), $rows camera rows"
else
  report FAIL "good frames with a rig: vision used" \
    "exit $status, vision_used $(json_value vision_used), offset $offset, $rows rows, stderr: ${stderr_lines[*]:0:2}"
fi

# The ASL layout's ground truth (integer ns, position, q_RS w first) is a trajectory for
# evaluate_trajectory: the solve's own body trajectory written that way scores ~0 against itself.
awk -F, 'NR == 1 { print "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []"; next }
  { printf "%.0f,0,0,0,%s,%s,%s,%s\n", $1 * 1e9, $2, $3, $4, $5 }' "$out/traj.csv" >"$work/asl_truth.csv"
if "$bin/evaluate_trajectory" --trajectory="$out/traj.csv" --truth="$work/asl_truth.csv" \
    --json_out="$work/asl_errors.json" >/dev/null 2>"$work/stderr" &&
  awk -F'"total_deg":' '{ split($2, v, ","); exit !(v[1] + 0 < 0.01) }' "$work/asl_errors.json"; then
  report OK "ASL ground truth for evaluate_trajectory" "$(tr -d '\n' <"$work/asl_errors.json" | cut -c1-80)"
else
  report FAIL "ASL ground truth for evaluate_trajectory" "$(head -c 300 "$work/stderr") $(head -c 200 "$work/asl_errors.json" 2>/dev/null)"
fi

# The same from the IMU-only start: no search (its offset 0), the same offset at the end.
search=$(json_value camera_time_offset_search_s)
solve "$work/cam_good.p" --vision_start_from_pairs=false
offset_imu_start=$(json_value camera_time_offset_s)
if ((status == 0)) && [[ $(json_value vision_used) == true ]] &&
  awk -v s="$search" -v z="$(json_value camera_time_offset_search_s)" -v o="$offset_imu_start" \
    'BEGIN { exit !(s > 0.025 && s < 0.045 && z == 0 && o > 0.030 && o < 0.040) }'; then
  report OK "--vision_start_from_pairs=false" "searched $search s with the default start; offset $offset_imu_start s without"
else
  report FAIL "--vision_start_from_pairs=false" \
    "exit $status, searched $search, then $(json_value camera_time_offset_search_s), offset $offset_imu_start"
fi

# The consistency check: on by default (clean frames: none flagged), off by the flag.
check_time=$(json_value consistency_check_s)
solve "$work/cam_good.p" --vision_check_consistency=false
if ((status == 0)) && [[ $(json_value vision_used) == true && $summary != *"repeats frame"* &&
  $summary != *"inconsistent with the gyro"* ]] &&
  awk -v c="$check_time" -v z="$(json_value consistency_check_s)" 'BEGIN { exit !(c > 0 && z == 0) }'; then
  report OK "--vision_check_consistency=false" "check took $check_time s by default, 0 with the flag"
else
  report FAIL "--vision_check_consistency=false" \
    "exit $status, check $check_time s, then $(json_value consistency_check_s)"
fi

# A video of the same frames (Motion JPEG, its timestamps as frame,t beside it): the same solve
# within the codec's loss, and stitch_panorama reads it too.
render "$photo" "$work/traj_10s.csv" "$work/clip.avi" "${rig[@]}"
solve "$work/clip.avi" --cam_timestamps="$work/clip.csv"
offset_video=$(json_value camera_time_offset_s)
if ((status == 0)) && [[ $(json_value vision_used) == true ]] && ((${#stderr_lines[@]} == 0)) &&
  awk -v o="$offset" -v v="$offset_video" 'BEGIN { d = o - v; exit !(d < 0.002 && d > -0.002) }'; then
  report OK "video frames (--cam=clip.avi --cam_timestamps)" "time offset $offset_video s (frames in memory $offset s)"
else
  report FAIL "video frames (--cam=clip.avi --cam_timestamps)" \
    "exit $status, vision_used $(json_value vision_used), offset $offset_video vs $offset, stderr: ${stderr_lines[*]:0:2}"
fi
if "$bin/stitch_panorama" --cam="$work/clip.avi" --cam_timestamps="$work/clip.csv" \
    --trajectory="$out/camera.csv" --out="$work/clip.png" >"$work/stitch.json" 2>"$work/stderr" &&
  [[ -s $work/clip.png ]] && grep -q '"frames_used":' "$work/stitch.json"; then
  report OK "stitch_panorama from a video" "$(grep -o '"frames_used":[0-9]*' "$work/stitch.json")"
else
  report FAIL "stitch_panorama from a video" "$(head -c 300 "$work/stderr")"
fi
# --exclude_frames_from: the frames a solve summary lists in frames_dropped are left out; a
# summary without the key, or with a bad frame, is one line naming the file and key, exit 1.
printf '{"frames": %d, "frames_dropped": [{"frame": 3, "reason": "no verified pair"}, {"frame": 7, "reason": "repeats frame 6"}]}\n' \
  "$frames" >"$work/dropped.json"
if "$bin/stitch_panorama" --cam="$work/clip.avi" --cam_timestamps="$work/clip.csv" \
    --trajectory="$out/camera.csv" --out="$work/clip_excluded.png" \
    --exclude_frames_from="$work/dropped.json" >"$work/stitch_excluded.json" 2>"$work/stderr" &&
  grep -q '"frames_excluded":2' "$work/stitch_excluded.json" &&
  grep -q '"frames_used":'"$((frames - 2))"',' "$work/stitch_excluded.json" &&
  grep -q "2 of $frames frames excluded" "$work/stderr"; then
  report OK "stitch_panorama --exclude_frames_from" "$(grep -o '"frames_\(used\|excluded\)":[0-9]*' "$work/stitch_excluded.json" | tr '\n' ' ')"
else
  report FAIL "stitch_panorama --exclude_frames_from" "$(head -c 300 "$work/stderr") $(head -c 300 "$work/stitch_excluded.json")"
fi
printf '{"frames": %d, "frames_used": 3}\n' "$frames" >"$work/no_dropped.json"
printf '{"frames": %d, "frames_dropped": [{"frame": -1}]}\n' "$frames" >"$work/bad_dropped.json"
printf '{"frames": 1000, "frames_dropped": []}\n' >"$work/other_dropped.json"
for case in "no_dropped.json:key 'frames_dropped': missing" \
  "bad_dropped.json:key 'frames_dropped' element 0: key 'frame' = -1: must be in [0, $frames)" \
  "other_dropped.json:key 'frames' = 1000: the summary is of a camera recording of another length"; do
  file=${case%%:*} expected=${case#*:}
  rm -f "$work/clip_bad.png"
  "$bin/stitch_panorama" --cam="$work/clip.avi" --cam_timestamps="$work/clip.csv" \
    --trajectory="$out/camera.csv" --out="$work/clip_bad.png" \
    --exclude_frames_from="$work/$file" >/dev/null 2>"$work/stderr"
  status=$?
  if ((status == 1)) && [[ ! -e $work/clip_bad.png && $(wc -l <"$work/stderr") -eq 1 ]] &&
    grep -qF "$work/$file: $expected" "$work/stderr"; then
    report OK "--exclude_frames_from=$file" "$(head -c 120 "$work/stderr")"
  else
    report FAIL "--exclude_frames_from=$file" "exit $status: $(head -c 300 "$work/stderr")"
  fi
done
check_fails "a video without --cam_timestamps" 1 "clip.avi: a video needs its frames' timestamps" \
  --imu="$imu" --cam="$work/clip.avi" --out="$out/traj.csv"
head -n 20 "$work/clip.csv" >"$work/clip_short.csv"
check_fails "a short timestamp file" 1 "clip.avi: $frames frames but $work/clip_short.csv lists 19" \
  --imu="$imu" --cam="$work/clip.avi" --cam_timestamps="$work/clip_short.csv" --out="$out/traj.csv"
# Cut short: its header still counts 50 frames; decoding finds the end (after the IMU's solve).
head -c 50000 "$work/clip.avi" >"$work/clip_cut.mp4"
check_fails "a video cut short" 1 "clip_cut.mp4: the video ends after" \
  --imu="$imu" --cam="$work/clip_cut.mp4" --cam_timestamps="$work/clip.csv" --out="$out/traj.csv" \
  --quiet
printf 'not a video\n' >"$work/text.mp4"
check_fails "not a video" 1 "text.mp4: cannot open video" \
  --imu="$imu" --cam="$work/text.mp4" --cam_timestamps="$work/clip.csv" --out="$out/traj.csv"
check_fails "--cam_timestamps without --cam" 2 "--cam_timestamps" \
  --imu="$imu" --out="$out/traj.csv" --cam_timestamps="$work/clip.csv"

check_fallback "another recording's frames (+1000 s)" "$work/cam_later.p" "do not overlap"
check_fallback "uniform grey world" "$work/cam_grey.p" "no features in any frame"
check_fallback "black world" "$work/cam_black.p" "no features in any frame"

# Repetitive texture: vision may be used only when its solution is consistent; otherwise the
# documented fallback. Either way exit 0 and the outputs.
solve "$work/cam_checker.p"
used=$(json_value vision_used)
if ((status == 0)) && [[ -s $out/traj.csv && -f $out/camera.csv ]] &&
  { [[ $used == true ]] && ((${#stderr_lines[@]} == 0)) ||
    [[ $used == false && ${#stderr_lines[@]} == 1 && ${stderr_lines[0]} == *"vision not used: "* ]]; }; then
  report OK "checkerboard world" "vision_used $used ${stderr_lines[0]:-}"
else
  report FAIL "checkerboard world" "exit $status, vision_used $used, stderr: ${stderr_lines[*]:0:2}"
fi

# Calibration files (ASL sensor.yaml layout).
yaml_good="$work/sensor.yaml"
cat >"$yaml_good" <<'YAML'
sensor_type: camera
T_BS:
  cols: 4
  rows: 4
  data: [0, 0, 1, 0,  -1, 0, 0, 0,  0, -1, 0, 0,  0, 0, 0, 1]
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375]
distortion_model: radial-tangential
distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
YAML
grep -v '^intrinsics' "$yaml_good" >"$work/no_intrinsics.yaml"
sed 's/radial-tangential/fov/' "$yaml_good" >"$work/fov.yaml"
check_fails "frames of another size than the calibration's" 1 \
  "cam_small.p: frames are 120 x 160 (rows x cols) but $yaml_good's resolution is 480 x 752" \
  --imu="$imu" --cam="$work/cam_small.p" --out="$out/traj.csv" --camera_out="$out/camera.csv" \
  --camera_calibration="$yaml_good"
check_fails "calibration missing a key" 1 "no_intrinsics.yaml: key 'intrinsics': missing" \
  --imu="$imu" --cam="$work/cam_small.p" --out="$out/traj.csv" \
  --camera_calibration="$work/no_intrinsics.yaml"
check_fails "unknown distortion model" 1 "fov.yaml: key 'distortion_model': unknown model 'fov'" \
  --imu="$imu" --cam="$work/cam_small.p" --out="$out/traj.csv" \
  --camera_calibration="$work/fov.yaml"
check_fails "--camera_rotation_sigma_deg=0" 2 "--camera_rotation_sigma_deg" \
  --imu="$imu" --cam="$work/cam_good.p" --out="$out/traj.csv" --camera_rotation_sigma_deg=0
check_fails "--cam_exposure_s=1.5" 2 "--cam_exposure_s=1.5: must be in [0, 1)" \
  --imu="$imu" --cam="$work/cam_good.p" --out="$out/traj.csv" --cam_exposure_s=1.5
check_fails "--camera_out without --cam" 2 "--camera_out" \
  --imu="$imu" --out="$out/traj.csv" --camera_out="$out/camera.csv"
check_fails "--cam with --out_dir" 2 "--cam" \
  --imu="$imu" --cam="$work/cam_good.p" --out_dir="$out/batch"

echo "$passed passed, $failed failed ($((SECONDS - started)) s)"
((failed == 0))
