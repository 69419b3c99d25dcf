#!/usr/bin/env bash
# What a user expects of the tools, beyond bad inputs (tools_bad_input_test.sh):
#   --version / --helpshort / --help exit 0; help texts match the README and the code;
#   solve_trajectory --format=...; evaluate_trajectory refuses non-quaternion CSV and reads CSV
#   truth; outputs that cannot be written fail at once (exit 2, naming the flag, before any input
#   is read); stitch_panorama refuses a non-PNG --out; the batch form of solve_trajectory.
#
#   bash tests/tools_behaviour_test.sh BIN_DIR
# Prints one line per case; exits 1 if any case fails.
set -uo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: $0 BIN_DIR" >&2
  exit 2
fi
bin=$1
tests_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=$(dirname "$tests_dir")
work=$(mktemp -d "${TMPDIR:-/tmp}/tools_behaviour_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
imu_ok=$source_dir/data/imuRaw1.p
truth_ok=$source_dir/data/viconRot1.p
traj_ok=$tests_dir/bad_inputs/traj_identity.csv
missing_input=$work/no_such_input.p  # shows that a check came before any input was read

passed=0
failed=0
check() {  # check LABEL CONDITION_STATUS DETAIL
  if [[ $2 == 0 ]]; then
    passed=$((passed + 1))
    printf 'OK   %s\n' "$1"
  else
    failed=$((failed + 1))
    printf 'FAIL %s: %s\n' "$1" "$3"
  fi
}

# run TOOL ARGS...: sets status, out (stdout), err (stderr).
run() {
  local tool=$1
  shift
  timeout -k 2 120 "$bin/$tool" "$@" >"$work/stdout" 2>"$work/stderr"
  status=$?
  out=$(<"$work/stdout")
  err=$(<"$work/stderr")
}

tools=(calibrate_imu solve_trajectory evaluate_trajectory render_camera_frames stitch_panorama simulate_imu)

# --version, --helpshort, --help.
for tool in "${tools[@]}"; do
  run "$tool" --version
  [[ $status == 0 && $out == "$tool 0.1.0" ]]
  check "$tool --version" $? "exit $status, stdout '$out'"
  for flag in --helpshort --help -help; do
    run "$tool" "$flag"
    [[ $status == 0 && $out == *"$tool"* && $out == *"-"* ]]
    check "$tool $flag" $? "exit $status, stdout '${out:0:120}'"
  done
done

# The camera flags are shared: both tools list them with one default.
for tool in render_camera_frames stitch_panorama; do
  run "$tool" --help
  [[ $out == *"-hfov_deg"*"default: 60"* && $out == *"-camera_model"* && $out == *"-focal_length_px"* ]]
  check "$tool --help lists the camera flags" $? "${out:0:200}"
done

# Help texts against README and code.
run calibrate_imu --help
[[ $out == *broad* ]]
check "calibrate_imu --help names --sensor=broad" $? "${out:0:200}"
run evaluate_trajectory --help
[[ $out == *"-truth"*"CSV"* ]]
check "evaluate_trajectory --help says --truth takes a CSV" $? "${out:0:200}"
run render_camera_frames --help
noise_default=$(grep -A1 -- '-noise_std' <<<"$out" | grep -o 'default: [0-9.]*' | head -1)
noise_default=${noise_default#default: }
readme_noise=$(grep -o 'render_camera_frames.*--noise_std=[0-9.]*' "$source_dir/README.md" |
  grep -o 'noise_std=[0-9.]*' | head -1)
[[ -n $noise_default && ${readme_noise#noise_std=} == "$noise_default" ]]
check "README's render_camera_frames --noise_std is the default ($noise_default)" $? \
  "README '$readme_noise', --help '$noise_default'"
run solve_trajectory --help
[[ $out == *"-format"* && $out == *"-out_dir"* && $out == *"-jobs"* ]]
check "solve_trajectory --help lists --format, --out_dir, --jobs" $? "${out:0:200}"

# CSV truth.
run evaluate_trajectory --trajectory="$traj_ok" --truth="$traj_ok"
[[ $status == 0 && $out == *'"total_deg":0'* ]]
check "evaluate_trajectory --truth=CSV" $? "exit $status: $out $err"

# --format: headers, and evaluate_trajectory refuses the non-quaternion layouts.
declare -A headers=([quaternion]="t,qw,qx,qy,qz" [euler_zyx_deg]="t,roll_deg,pitch_deg,yaw_deg"
  [rotation_matrix]="t,r00,r01,r02,r10,r11,r12,r20,r21,r22")
for format in quaternion euler_zyx_deg rotation_matrix; do
  run solve_trajectory --imu="$imu_ok" --out="$work/$format.csv" --format="$format" --quiet
  header=$(head -1 "$work/$format.csv" 2>/dev/null)
  rows=$(($(wc -l <"$work/$format.csv" 2>/dev/null || echo 1) - 1))
  [[ $status == 0 && $header == "${headers[$format]}" && $rows -gt 1000 ]]
  check "solve_trajectory --format=$format" $? "exit $status, header '$header', $rows rows: $err"
done
if [[ -f $work/quaternion.csv ]]; then
  run evaluate_trajectory --trajectory="$work/quaternion.csv" --truth="$truth_ok"
  [[ $status == 0 && $out == *total_deg* ]]
  check "evaluate_trajectory reads --format=quaternion" $? "exit $status: $err"
fi
for format in euler_zyx_deg rotation_matrix; do
  run evaluate_trajectory --trajectory="$work/$format.csv" --truth="$truth_ok"
  mapfile -t lines <<<"$err"
  [[ $status == 1 && ${#lines[@]} == 1 && $err == *"$format layout"* && $err == *quaternion* ]]
  check "evaluate_trajectory refuses --format=$format" $? "exit $status: $err"
done
# --uncertainty: two sigma columns, the summary's keys, and the readers take the file.
run solve_trajectory --imu="$imu_ok" --out="$work/sigmas.csv" --summary="$work/sigmas.json" \
  --uncertainty --quiet
header=$(head -1 "$work/sigmas.csv" 2>/dev/null)
[[ $status == 0 && $header == "t,qw,qx,qy,qz,tilt_sigma_deg,heading_sigma_deg" ]] &&
  grep -q '"final_heading_sigma_deg"' "$work/sigmas.json" &&
  grep -q '"gyro_error_model"' "$work/sigmas.json"
check "solve_trajectory --uncertainty writes the sigma columns and summary keys" $? \
  "exit $status, header '$header': $err"
run evaluate_trajectory --trajectory="$work/sigmas.csv" --truth="$truth_ok"
[[ $status == 0 && $out == *total_deg* ]]
check "evaluate_trajectory reads a trajectory with sigma columns" $? "exit $status: $err"
run solve_trajectory --imu="$missing_input" --out="$work/x.csv" --backend=gyro --uncertainty --quiet
[[ $status == 2 && $err == *"needs a Ceres back-end"* && ! -e $work/x.csv ]]
check "solve_trajectory --uncertainty --backend=gyro is a bad flag, before any input is read" $? \
  "exit $status: $err"
run solve_trajectory --imu="$imu_ok" --out="$work/x.csv" --cam="$missing_input" --uncertainty
[[ $status == 2 && $err == *"--uncertainty"* && $err == *"--cam"* && ! -e $work/x.csv ]]
check "solve_trajectory --uncertainty --cam is a bad flag, before any input is read" $? \
  "exit $status: $err"
# calibrate_imu --out records file names and their SHA-256, no folders.
run calibrate_imu --imu="$imu_ok,$imu_ok" --out="$work/device.json"
sha=$(sha256sum "$imu_ok" | cut -d' ' -f1)
[[ $status == 0 ]] && grep -Eq '"recordings": *\[ *"imuRaw1.p", *"imuRaw1.p" *\]' "$work/device.json" &&
  grep -Eq "\"recording_sha256\": *\[ *\"$sha\"" "$work/device.json" &&
  ! grep -q "$source_dir" "$work/device.json"
check "calibrate_imu --out records file names and SHA-256, not paths" $? "exit $status: $err"
run solve_trajectory --imu="$imu_ok" --out="$work/x.csv" --format=euler
[[ $status == 2 && $err == *"--format=euler"* ]]
check "solve_trajectory --format=euler is a bad flag" $? "exit $status: $err"

# Outputs checked before the work: exit 2 naming the flag, the (missing) input never read.
mkdir -p "$work/a_folder"
: >"$work/a_file"
# expect_bad_output LABEL FLAG TOOL ARGS...
expect_bad_output() {
  local label=$1 flag=$2
  shift 2
  run "$@"
  mapfile -t lines <<<"$err"
  [[ $status == 2 && ${#lines[@]} == 1 && $err == *"--$flag="* && $err != *no_such_input* ]]
  check "$label" $? "exit $status: $err"
}
expect_bad_output "solve_trajectory --out=FOLDER" out solve_trajectory --imu="$missing_input" \
  --out="$work/a_folder"
expect_bad_output "solve_trajectory --out in a missing folder" out solve_trajectory \
  --imu="$missing_input" --out="$work/missing/traj.csv"
expect_bad_output "solve_trajectory --out under a file" out solve_trajectory \
  --imu="$missing_input" --out="$work/a_file/traj.csv"
expect_bad_output "solve_trajectory --summary in a missing folder" summary solve_trajectory \
  --imu="$missing_input" --out="$work/t.csv" --summary="$work/missing/s.json"
expect_bad_output "solve_trajectory --out_dir under a file" out_dir solve_trajectory \
  --imu="$missing_input" --out_dir="$work/a_file/batch"
expect_bad_output "evaluate_trajectory --plots_dir under a file" plots_dir evaluate_trajectory \
  --trajectory="$missing_input" --truth="$missing_input" --plots_dir="$work/a_file/plots"
expect_bad_output "evaluate_trajectory --json_out=FOLDER" json_out evaluate_trajectory \
  --trajectory="$missing_input" --truth="$missing_input" --json_out="$work/a_folder"
expect_bad_output "stitch_panorama --out in a missing folder" out stitch_panorama \
  --cam="$missing_input" --trajectory="$missing_input" --out="$work/missing/p.png"
expect_bad_output "stitch_panorama --out=x.jpg" out stitch_panorama --cam="$missing_input" \
  --trajectory="$missing_input" --out="$work/p.jpg"
expect_bad_output "stitch_panorama --summary=FOLDER" summary stitch_panorama \
  --cam="$missing_input" --trajectory="$missing_input" --out="$work/p.png" \
  --summary="$work/a_folder"
expect_bad_output "render_camera_frames --out in a missing folder" out render_camera_frames \
  --world="$missing_input" --trajectory="$missing_input" --out="$work/missing/cam.p"
[[ -z $(ls -A "$work/a_folder") ]]
check "nothing written by the refused runs" $? "$(ls -A "$work/a_folder")"

# Batch: a folder with two good recordings, one bad one and a VICON file (not an IMU file).
batch_in=$work/batch_in
mkdir -p "$batch_in"
cp "$imu_ok" "$batch_in/a.p"
cp "$imu_ok" "$batch_in/b.p"
echo "not a pickle" >"$batch_in/c_bad.p"
cp "$truth_ok" "$batch_in/viconRot1.p"
run solve_trajectory --imu="$batch_in" --out_dir="$work/batch_out" --jobs=2
mapfile -t lines <<<"$err"
progress=0 errors=0
for line in "${lines[@]}"; do
  [[ $line == "solve_trajectory: ["*"/3] "* ]] && progress=$((progress + 1))
  [[ $line == "solve_trajectory: error: "* ]] && errors=$((errors + 1))
done
[[ $status == 1 && $progress == 2 && $errors == 1 && $err == *"error: "*c_bad.p* &&
  -s $work/batch_out/a.csv && -s $work/batch_out/a.json && -s $work/batch_out/b.csv &&
  -s $work/batch_out/b.json && ! -e $work/batch_out/c_bad.csv && ! -e $work/batch_out/viconRot1.csv ]]
check "solve_trajectory --imu=FOLDER --out_dir --jobs=2 (one bad file)" $? \
  "exit $status, $progress progress and $errors error lines: $err; out: $(ls "$work/batch_out" 2>&1 | tr '\n' ' ')"
if [[ -f $work/batch_out/a.csv && -f $work/quaternion.csv ]]; then
  cmp -s "$work/batch_out/a.csv" "$work/quaternion.csv"
  check "batch output equals the single-recording output" $? "a.csv differs from --out's file"
fi
run solve_trajectory --imu="$batch_in/a.p,$batch_in/b.p" --out_dir="$work/list_out/new" \
  --format=euler_zyx_deg --quiet
[[ $status == 0 && -z $err && $(head -1 "$work/list_out/new/b.csv" 2>/dev/null) == t,roll_deg* ]]
check "solve_trajectory --imu=a.p,b.p --out_dir (created) --quiet --format" $? "exit $status: $err"
run solve_trajectory --imu="$batch_in/a.p,$batch_in/b.p" --out="$work/t.csv"
[[ $status == 2 && $err == *"--imu="*"--out_dir"* ]]
check "solve_trajectory --imu=LIST without --out_dir" $? "exit $status: $err"
run solve_trajectory --imu="$batch_in/a.p,$work/other/a.p" --out_dir="$work/dup"
[[ $status == 2 && $err == *"'a'"* ]]
check "solve_trajectory batch refuses two recordings with one stem" $? "exit $status: $err"

# --online: the file form, streaming from standard input to standard output, errors mid-stream.
run solve_trajectory --online --lag_s=1 --imu="$imu_ok" --out="$work/online.csv" \
  --summary="$work/online.json" --quiet
[[ $status == 0 && $(wc -l <"$work/online.csv") == 5646 && \
  $(grep -c '"online_update_p99_ms"' "$work/online.json") == 1 ]]
check "solve_trajectory --online --lag_s=1 writes every sample and the online summary keys" $? \
  "exit $status: $err"
# --repair_late_stamps: viconRot1's logger stamped thousands of samples late; a regular
# trajectory has none, and its simulated IMU is the same file either way.
run simulate_imu --trajectory="$truth_ok" --out="$work/repaired.csv" --repair_late_stamps
repaired_line=$err
[[ $status == 0 && $err =~ ([0-9]+)\ late\ stamp && ${BASH_REMATCH[1]} -gt 1000 ]]
check "simulate_imu --repair_late_stamps on viconRot1 repairs its late stamps" $? \
  "exit $status: $repaired_line"
{
  echo "t,qw,qx,qy,qz"
  for ((k = 0; k < 500; ++k)); do printf '%d.%02d,1,0,0,0\n' $((k / 100)) $((k % 100)); done
} >"$work/regular_traj.csv"
run simulate_imu --trajectory="$work/regular_traj.csv" --out="$work/regular_repaired.csv" \
  --repair_late_stamps
[[ $status == 0 && $err == *": 0 late stamp(s) of"* ]]
check "simulate_imu --repair_late_stamps leaves a regular trajectory's stamps" $? \
  "exit $status: $err"
run simulate_imu --trajectory="$work/regular_traj.csv" --out="$work/regular.csv"
cmp -s "$work/regular.csv" "$work/regular_repaired.csv"
check "simulate_imu --repair_late_stamps: the same IMU from a regular trajectory" $? "files differ"
run simulate_imu --trajectory="$truth_ok" --out="$work/stream.csv" --rate_hz=400 \
  --gyro_noise_rad_s_sqrt_hz=0.001
# 20,000 samples, then the writer pauses: the rows of most of them must be out already.
head -20001 "$work/stream.csv" >"$work/stream_head.csv"
( cat "$work/stream_head.csv"; sleep 3; tail -n +20002 "$work/stream.csv" ) |
  timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out=- --quiet >"$work/stream_out.csv" &
stream_pid=$!
sleep 2
rows_while_paused=$(($(wc -l <"$work/stream_out.csv") - 1))
wait $stream_pid
stream_status=$?
[[ $stream_status == 0 && $rows_while_paused -ge 10000 &&
  $(wc -l <"$work/stream_out.csv") == $(wc -l <"$work/stream.csv") ]]
check "solve_trajectory --online --imu=- --out=- streams ($rows_while_paused rows out while paused)" \
  $? "exit $stream_status, $(wc -l <"$work/stream_out.csv") lines"
{ head -1001 "$work/stream.csv"; echo "1.5,abc,0,0,0,0,9.8"; tail -n +1002 "$work/stream.csv"; } |
  timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out=- --quiet \
  >"$work/bad_stream.csv" 2>"$work/bad_stream.err"
stream_status=$?
[[ $stream_status == 1 && $(grep -c . "$work/bad_stream.err") == 1 &&
  $(<"$work/bad_stream.err") == *"standard input:1002:"* &&
  $(wc -l <"$work/bad_stream.csv") -ge 900 ]]
check "solve_trajectory --online: a bad line mid-stream is one error naming it; rows stay" $? \
  "exit $stream_status: $(<"$work/bad_stream.err"); $(wc -l <"$work/bad_stream.csv") lines"
{ head -501 "$work/stream.csv"; echo "0.5,0,0,0,0,0,9.8"; tail -n +502 "$work/stream.csv"; } \
  >"$work/backwards.csv"
run solve_trajectory --online --imu="$work/backwards.csv" --out="$work/backwards_out.csv"
[[ $status == 1 && $err == *"backwards.csv"* && $err == *"backwards"* && ! -e $work/backwards_out.csv ]]
check "solve_trajectory --online --imu=FILE with time going backwards: exit 1, nothing written" $? \
  "exit $status: $err"
# Standard input gets the unit checks a file gets, sample by sample: a rate beyond any gyro's
# range (a huge value aborted the solver), timestamps in ms, accel in g, a single sample.
{ head -1001 "$work/stream.csv"; echo "2.6,1e300,0,0,0,0,9.8"; } |
  timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out="$work/huge_out.csv" --quiet \
  2>"$work/huge.err"
stream_status=$?
[[ $stream_status == 1 &&
  $(<"$work/huge.err") == *"standard input:1002:"*"gx 1e+300 rad/s is beyond any gyro's range"* ]]
check "solve_trajectory --online --imu=-: a rate beyond any gyro's is one error naming line and column" \
  $? "exit $stream_status: $(<"$work/huge.err")"
awk -F, 'NR == 1 { print; next } { $1 = sprintf("%.6f", $1 * 1000); print }' OFS=, \
  "$work/stream_head.csv" |
  timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out="$work/ms_out.csv" --quiet \
  2>"$work/ms.err"
stream_status=$?
[[ $stream_status == 1 && $(<"$work/ms.err") == *"first 64 samples"*"median interval"*"milliseconds?"* ]]
check "solve_trajectory --online --imu=-: timestamps in ms are refused" $? \
  "exit $stream_status: $(<"$work/ms.err")"
head -2 "$work/stream.csv" |
  timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out="$work/one_out.csv" --quiet \
  2>"$work/one.err"
stream_status=$?
[[ $stream_status == 1 && $(<"$work/one.err") == *"only one distinct timestamp"* ]]
check "solve_trajectory --online --imu=-: one sample is refused" $? \
  "exit $stream_status: $(<"$work/one.err")"
# Timestamps in microseconds: every sample a gap; refused at the 64-sample check at once (the
# estimator once made a bias knot per 10 s of the gaps and hung before it).
awk -F, 'NR == 1 { print; next } { $1 = sprintf("%.3f", $1 * 1e6); print }' OFS=, \
  "$work/stream_head.csv" | head -80 |
  timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out="$work/us_out.csv" --quiet \
  2>"$work/us.err"
stream_status=$?
[[ $stream_status == 1 && $(<"$work/us.err") == *"median interval"*"microseconds?"* ]]
check "solve_trajectory --online --imu=-: timestamps in us are refused" $? \
  "exit $stream_status: $(<"$work/us.err")"
# A clock jump of over a day is refused, by file and by stream, naming the sample; a jump of
# 10^4 s is a gap (one bias knot across it, not a thousand).
awk -F, -v jump=1e5 'NR == 1 { print; next } NR > 1001 { $1 = sprintf("%.6f", $1 + jump) } { print }' \
  OFS=, "$work/stream_head.csv" >"$work/jump_day.csv"
awk -F, -v jump=1e4 'NR == 1 { print; next } NR > 1001 { $1 = sprintf("%.6f", $1 + jump) } { print }' \
  OFS=, "$work/stream_head.csv" >"$work/jump_gap.csv"
run solve_trajectory --imu="$work/jump_day.csv" --out="$work/jump_day_out.csv"
[[ $status == 1 && $err == *"jump_day.csv"*"sample 1000 is 100000"*"more than a day"* &&
  ! -e $work/jump_day_out.csv ]]
check "solve_trajectory: a clock jump of over a day is refused, naming the sample" $? \
  "exit $status: $err"
timeout -k 2 60 "$bin/solve_trajectory" --online --imu=- --out="$work/jump_day_out.csv" --quiet \
  <"$work/jump_day.csv" 2>"$work/jump_day.err"
stream_status=$?
[[ $stream_status == 1 && $(<"$work/jump_day.err") == *"standard input:1002:"*"more than a day"* ]]
check "solve_trajectory --online --imu=-: a clock jump of over a day is refused at its line" $? \
  "exit $stream_status: $(<"$work/jump_day.err")"
timeout -k 2 60 "$bin/solve_trajectory" --online --imu="$work/jump_gap.csv" \
  --out="$work/jump_gap_out.csv" --quiet 2>"$work/jump_gap.err"
stream_status=$?
[[ $stream_status == 0 && $(wc -l <"$work/jump_gap_out.csv") == 20001 ]]
check "solve_trajectory --online: a 10^4 s gap is solved across (every row out)" $? \
  "exit $stream_status: $(<"$work/jump_gap.err")"
# A CSV read as the broad preset is the broad sensor (its latency, its calibration file).
run solve_trajectory --imu="$work/stream_head.csv" --sensor=broad --out="$work/broad_csv.csv" \
  --summary="$work/broad_csv.json" --calibration="$source_dir/data/broad_device_calibration.json"
[[ $status == 0 && $(<"$work/broad_csv.json") == *'"sensor": "broad"'* ]]
check "solve_trajectory --sensor=broad on a CSV: read as broad, its calibration accepted" $? \
  "exit $status: $err"
# A summary that cannot be written takes the trajectory written before it away.
run solve_trajectory --imu="$work/stream_head.csv" --out="$work/full_out.csv" --summary=/dev/full
[[ $status == 1 && $err == *"/dev/full"* && ! -e $work/full_out.csv ]]
check "solve_trajectory: a summary that cannot be written leaves no trajectory behind" $? \
  "exit $status: $err"
run solve_trajectory --lag_s=1 --imu="$missing_input" --out="$work/x.csv"
[[ $status == 2 && $err == *"--lag_s=1: needs --online"* ]]
check "solve_trajectory --lag_s without --online is a bad flag" $? "exit $status: $err"
run solve_trajectory --online --lag_s=-1 --imu="$missing_input" --out="$work/x.csv"
[[ $status == 2 && $err == *"--lag_s=-1"* ]]
check "solve_trajectory --online --lag_s=-1 is a bad flag" $? "exit $status: $err"
run solve_trajectory --online --backend=pgd --imu="$missing_input" --out="$work/x.csv"
[[ $status == 2 && $err == *"--online=true: needs a Ceres back-end"* ]]
check "solve_trajectory --online --backend=pgd is a bad flag, before any input is read" $? \
  "exit $status: $err"
run solve_trajectory --online --imu=- --sensor=ece276a --out=- </dev/null
[[ $status == 2 && $err == *"--sensor=ece276a"* ]]
check "solve_trajectory --online --imu=- takes SI sensors only" $? "exit $status: $err"

echo "tools_behaviour_test: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
