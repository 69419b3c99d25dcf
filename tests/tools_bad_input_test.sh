#!/usr/bin/env bash
# Every tool on every relevant bad input (tests/bad_inputs/ plus what tests/make_bad_inputs.sh
# generates; tests/bad_inputs/README.md lists the cases). A failing run must
#   - exit 1 for a bad file, 2 for a bad flag (never crash, never hang: `timeout 10`),
#   - print exactly one line on stderr, naming the file (or the flag),
#   - leave nothing in the output folder (no --out file, no *.tmp.* file, no plots folder).
# Accepted oddities (duplicate timestamps, invalid VICON samples) must exit 0 and report them.
# Ctrl-C (SIGINT) during a long run must exit non-zero and leave nothing behind.
#
#   bash tests/tools_bad_input_test.sh BIN_DIR SHARED_DATA_DIR [PART/PARTS]
# Prints one line per case; exits 1 if any case fails. PART/PARTS (e.g. 1/2): only every PARTS-th
# case from the PART-th on, so that ctest runs the parts side by side.
set -uo pipefail

if [[ $# -lt 2 || $# -gt 3 || ($# -eq 3 && ! $3 =~ ^[1-9][0-9]*/[1-9][0-9]*$) ]]; then
  echo "usage: $0 BIN_DIR SHARED_DATA_DIR [PART/PARTS]" >&2
  exit 2
fi
bin=$1
shared=$2
part=1 parts=1
if [[ $# -eq 3 ]]; then
  part=${3%/*} parts=${3#*/}
  if ((part > parts)); then
    echo "$0: part $3: PART must be at most PARTS" >&2
    exit 2
  fi
fi
case_index=0
# in_part: whether the next case is this part's. Cases are dealt two at a time: most bad inputs
# go to a quick tool and then to solve_trajectory, and one at a time would give one part all the
# solves.
in_part() {
  local index=$case_index
  case_index=$((case_index + 1))
  (((index / 2) % parts == part - 1))
}
tests_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=$(dirname "$tests_dir")
corpus=$tests_dir/bad_inputs
work=$(mktemp -d "${TMPDIR:-/tmp}/tools_bad_input_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
gen=$work/generated  # cases made at test time
out=$work/out        # every tool writes here; must be empty after a failure
started=$SECONDS

if ! bash "$tests_dir/make_bad_inputs.sh" "$gen" "$source_dir" "$shared" >"$work/make.log" 2>&1; then
  echo "FAIL make_bad_inputs.sh: $(head -c 300 "$work/make.log")"
  exit 1
fi

# Good inputs to pair with each bad one.
imu_ok=$source_dir/data/imuRaw1.p
truth_ok=$source_dir/data/viconRot1.p
world_ok=$source_dir/data/indoor_kiara_2k.jpg
traj_ok=$corpus/traj_identity.csv     # identity over [0.5, 13.5] s
cam_ok=$gen/cam_valid_1_frame.p       # one 240 x 320 frame at t = 1 s

passed=0
failed=0
elapsed_ms=0
shopt -s nullglob dotglob
mkdir -p "$out"
# The helpers below use bash built-ins only: ~250 cases, and a fork costs ~10 ms on a busy CI box.

# report OK|FAIL LABEL DETAIL
report() {
  if [[ $1 == OK ]]; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
  printf '%-4s %-64s %5d ms  %s\n' "$1" "$2" "$elapsed_ms" "$3"
}

# empty_out: removes what a previous case left in the output folder (a failure was reported).
empty_out() {
  local entries=("$out"/*)
  if ((${#entries[@]} > 0)); then rm -rf "${entries[@]}"; fi
}

# find_leftovers: sets `left` to what the run left in the output folder (files, *.tmp.* files,
# folders), one line.
find_leftovers() {
  local entries=("$out"/*)
  entries=("${entries[@]#"$out"/}")
  left="${entries[*]}"
}

# run_tool [--interrupt=DELAY_S] TOOL ARGS...: runs in `timeout` (10 s; with --interrupt SIGINT
# after DELAY_S, then 10 s more before SIGKILL). Sets status, elapsed_ms, stderr_lines (array),
# stdout_text and left.
run_tool() {
  local delay=""
  if [[ $1 == --interrupt=* ]]; then
    delay=${1#*=}
    shift
  fi
  local tool=$1
  shift
  empty_out
  local start=$EPOCHREALTIME
  if [[ -n $delay ]]; then
    timeout -k 10 --preserve-status -s INT "$delay" "$bin/$tool" "$@" >"$work/stdout" 2>"$work/stderr"
  else
    timeout -k 2 10 "$bin/$tool" "$@" >"$work/stdout" 2>"$work/stderr"
  fi
  status=$?
  elapsed_ms=$(((${EPOCHREALTIME/./} - ${start/./}) / 1000))
  mapfile -t stderr_lines <"$work/stderr"
  stdout_text=$(<"$work/stdout")
  find_leftovers
}

# describe_status: sets status_text to what the exit status means.
describe_status() {
  case $status in
    124 | 137) status_text="timed out (> 10 s)" ;;
    12[5-9] | 1[3-9][0-9] | 2[0-9][0-9]) status_text="killed by signal $((status - 128))" ;;
    *) status_text="exit $status" ;;
  esac
}

# summarize_stderr: sets `summary` to the first lines of stderr, joined with '|', cut to 160
# characters.
summarize_stderr() {
  printf -v summary '%s|' "${stderr_lines[@]:0:3}"
  summary=${summary:0:160}
}

# make_label TOOL HINT ARGS...: sets `label` to "TOOL --flag=file" for the argument holding HINT.
make_label() {
  local tool=$1 hint=$2 arg
  shift 2
  label="$tool $hint"
  for arg in "$@"; do
    if [[ $arg == *"$hint"* ]]; then
      label="$tool $arg"
      if [[ $arg == --*=* ]]; then
        local value=${arg#*=}
        label="$tool ${arg%%=*}=${value##*/}"
      fi
      return
    fi
  done
}

# check_fails TOOL EXPECTED_EXIT FILE_HINT -- ARGS...
# FILE_HINT: text the single stderr line must contain (the input's file name, or a flag's name).
check_fails() {
  in_part || return 0
  local tool=$1 expected=$2 hint=$3
  shift 4
  run_tool "$tool" "$@"
  local problems=() label summary status_text
  make_label "$tool" "$hint" "$@"
  summarize_stderr
  describe_status
  ((status == expected)) || problems+=("$status_text, expected $expected")
  if [[ -n ${progress_ok:-} ]]; then # progress lines "TOOL: ..." may come before the error
    local line
    for line in "${stderr_lines[@]:0:${#stderr_lines[@]}-1}"; do
      [[ $line == "$tool: "* && $line != *error* ]] || problems+=("stray stderr line '$line'")
    done
    ((${#stderr_lines[@]} >= 1)) || problems+=("no stderr line")
  else
    ((${#stderr_lines[@]} == 1)) || problems+=("${#stderr_lines[@]} stderr lines")
  fi
  [[ ${stderr_lines[-1]:-} == *"$hint"* ]] || problems+=("stderr does not name '$hint'")
  [[ -z $left ]] || problems+=("left behind: $left")
  if ((${#problems[@]} == 0)); then
    report OK "$label" "exit $status: $summary"
  else
    local joined
    printf -v joined '%s; ' "${problems[@]}"
    report FAIL "$label" "${joined%; } -- $summary"
  fi
}

# check_fails_after_run TOOL EXPECTED_EXIT FILE_HINT -- ARGS...: the same for failures that come
# after the work (an output that cannot be written): the tool's progress lines may come first.
check_fails_after_run() {
  local progress_ok=1
  check_fails "$@"
}

# check_accepts TOOL PATTERN FILE_HINT -- ARGS...: exit 0, and stdout or a file the tool wrote in
# the output folder matches the extended regex PATTERN (bash =~).
check_accepts() {
  in_part || return 0
  local tool=$1 pattern=$2 hint=$3
  shift 4
  run_tool "$tool" "$@"
  local label summary status_text text=$stdout_text file
  make_label "$tool" "$hint" "$@"
  label+=" (accepted)"
  for file in "$out"/*; do [[ -f $file ]] && text+=$'\n'$(<"$file"); done
  if ((status == 0)) && [[ $text =~ $pattern ]]; then
    report OK "$label" "exit 0: ${BASH_REMATCH[0]}"
  else
    summarize_stderr
    describe_status
    report FAIL "$label" "$status_text, output does not match /$pattern/ -- $summary"
  fi
}

# check_interrupted DELAY_S TOOL ARGS...: SIGINT after DELAY_S; must exit 130 within 10 s
# of the signal and leave nothing behind.
check_interrupted() {
  in_part || return 0
  local delay=$1 tool=$2
  shift 2
  run_tool --interrupt="$delay" "$tool" "$@"
  local label="$tool SIGINT after $delay s"
  if ((status == 0)); then
    report FAIL "$label" "finished before the signal: make the run longer"
  elif ((status == 137)); then
    report FAIL "$label" "still running 10 s after SIGINT"
  elif ((status != 130)); then
    report FAIL "$label" "exit $status: an interrupted run exits 130"
  elif [[ -n $left ]]; then
    report FAIL "$label" "exit $status, left behind: $left"
  else
    # A signal that arrives before the tool installs its handler ends it silently: fine too.
    local last="(no message: the signal came before the handler was installed)"
    ((${#stderr_lines[@]} > 0)) && last=${stderr_lines[-1]:0:120}
    report OK "$label" "exit $status: $last"
  fi
}

# ---------------------------------------------------------------------------------------------
# Cases. Each bad IMU recording goes to calibrate_imu and solve_trajectory.
imu_cases=(
  # truncated real pickle at each structural boundary, and other broken pickles
  "$gen/trunc_header.p" "$gen/trunc_global.p" "$gen/trunc_shape.p" "$gen/trunc_data.p"
  "$gen/trunc_half.p" "$gen/trunc_before_stop.p"
  "$corpus/empty.p" "$corpus/not_a_pickle.p" "$gen/protocol9.p"
  # globals that would execute code
  "$corpus/global_os_system.p" "$corpus/global_os_system_bare.p" "$corpus/global_builtins_eval.p"
  "$corpus/global_subprocess_popen.p" "$corpus/inst_os_system.p" "$gen/p2_posix_system.p"
  "$gen/p2_builtins_eval.p" "$gen/p4_subprocess_popen.p"
  # allowlisted callables with the wrong arguments, malformed opcodes
  "$corpus/reduce_reconstruct_wrong_args.p" "$corpus/reduce_dtype_wrong_args.p"
  "$corpus/reduce_args_not_tuple.p" "$corpus/memo_get_unset.p" "$corpus/bad_string_escape.p"
  "$corpus/stack_underflow.p" "$gen/deep_marks.p" "$gen/deep_tuples.p"
  # well-formed pickles with the wrong content
  "$gen/imu_huge_shape.p" "$gen/imu_data_too_short.p" "$gen/imu_dtype_c16.p"
  "$gen/imu_dtype_object.p" "$gen/imu_vals_5_rows.p" "$gen/imu_ts_length_mismatch.p"
  "$gen/imu_missing_ts.p" "$gen/imu_ts_nan.p" "$gen/vicon_invalid_samples.p"
  # MATLAB files
  "$gen/mat_header_only.mat" "$gen/mat_header_then_garbage.mat" "$gen/mat_element_past_end.mat"
  "$gen/mat_v73_header.mat" "$gen/mat_no_imu_variables.mat" "$gen/mat_vals_5_rows.mat"
  "$gen/mat_huge_dims.mat"
  # CSV
  "$corpus/empty.csv" "$corpus/imu_text.csv" "$corpus/imu_nan.csv" "$corpus/imu_inf.csv"
  "$corpus/imu_few_columns.csv" "$corpus/imu_too_many_columns.csv" "$corpus/imu_short.csv"
  "$corpus/imu_header_only.csv" "$corpus/imu_bad_header.csv" "$gen/imu_backwards.csv"
  "$gen/imu_nan_last_row.csv" "$corpus/traj_identity.csv"
  # not a file
  "$work/no_such_file.p" "$corpus"
)
for f in "$gen"/mat_real_trunc_*.mat; do [[ -f $f ]] && imu_cases+=("$f"); done

for f in "${imu_cases[@]}"; do
  name=$(basename "$f")
  check_fails calibrate_imu 1 "$name" -- --imu="$f"
  check_fails solve_trajectory 1 "$name" -- --imu="$f" --out="$out/traj.csv" \
    --summary="$out/summary.json"
done

# Wrong units: one line saying what looks wrong, exit 1, no output file.
unit_cases=(
  "imu_time_ms.csv: column 't': median interval 10 s|--imu=$gen/imu_time_ms.csv"
  "imu_gyro_deg_s.csv: gyro: peak |rate| 120 rad/s|--imu=$gen/imu_gyro_deg_s.csv"
  "imuRaw1.p: accelerometer: median |accel||--imu=$imu_ok --sensor=si"
)
for entry in "${unit_cases[@]}"; do
  hint=${entry%%|--*}
  read -r -a args <<<"--${entry#*|--}"
  check_fails calibrate_imu 1 "$hint" -- "${args[@]}"
  check_fails solve_trajectory 1 "$hint" -- "${args[@]}" --out="$out/traj.csv" \
    --summary="$out/summary.json"
done

# Bad trajectories: evaluate_trajectory, render_camera_frames and stitch_panorama.
trajectory_cases=(
  "$corpus/traj_backwards.csv" "$corpus/traj_repeated_time.csv" "$corpus/traj_zero_quat.csv"
  "$corpus/traj_nan.csv" "$corpus/traj_text.csv" "$corpus/traj_few_columns.csv"
  "$corpus/traj_header_only.csv" "$corpus/empty.csv" "$corpus/imu_short.csv"
  "$gen/vicon_all_invalid.p" "$gen/vicon_backwards.p" "$gen/vicon_rots_2d.p"
  "$gen/mat_rots_2d.mat" "$corpus/global_os_system.p" "$gen/trunc_data.p" "$gen/deep_marks.p"
  "$work/no_such_file.csv"
)
for f in "${trajectory_cases[@]}"; do
  name=$(basename "$f")
  check_fails evaluate_trajectory 1 "$name" -- --trajectory="$f" --truth="$truth_ok" \
    --json_out="$out/scores.json" --plots_dir="$out/plots"
  check_fails render_camera_frames 1 "$name" -- --world="$world_ok" --trajectory="$f" \
    --out="$out/cam.p"
  check_fails stitch_panorama 1 "$name" -- --cam="$cam_ok" --trajectory="$f" \
    --out="$out/pano.png" --summary="$out/stitch.json"
  check_fails simulate_imu 1 "$name" -- --trajectory="$f" --out="$out/imu.csv"
done

# Bad ground truth: evaluate_trajectory --truth.
truth_cases=(
  "$gen/vicon_all_invalid.p" "$gen/vicon_backwards.p" "$gen/vicon_rots_2d.p"
  "$gen/mat_rots_2d.mat" "$gen/mat_header_then_garbage.mat" "$corpus/traj_zero_quat.csv"
  "$corpus/empty.p" "$gen/p2_posix_system.p" "$gen/trunc_before_stop.p" "$gen/imu_huge_shape.p"
  "$gen/imu_valid.csv"
)
for f in "${truth_cases[@]}"; do
  check_fails evaluate_trajectory 1 "$(basename "$f")" -- --trajectory="$traj_ok" \
    --truth="$f" --json_out="$out/scores.json" --plots_dir="$out/plots"
done

# Bad camera recordings: stitch_panorama --cam.
camera_cases=(
  "$gen/cam_ts_count_mismatch.p" "$gen/cam_small_frames.p" "$gen/cam_float_frames.p"
  "$gen/cam_ts_nan.p" "$gen/camdir_no_csv" "$gen/camdir_missing_frame"
  "$gen/camdir_huge_frame_number" "$gen/camdir_corrupt_frame" "$gen/camdir_truncated_jpeg"
  "$gen/camdir_time_backwards"
  "$gen/camdir_time_repeated" "$corpus/empty.p"
  "$corpus/global_os_system.p" "$gen/p4_subprocess_popen.p" "$gen/imu_huge_shape.p"
  "$gen/trunc_data.p" "$gen/deep_tuples.p" "$gen/vicon_invalid_samples.p"
  "$work/no_such_camera.p"
)
for f in "${camera_cases[@]}"; do
  check_fails stitch_panorama 1 "$(basename "$f")" -- --cam="$f" --trajectory="$traj_ok" \
    --out="$out/pano.png" --summary="$out/stitch.json"
done

# Bad world photographs: render_camera_frames --world.
for f in "$corpus/world_empty.jpg" "$corpus/world_text.jpg" "$corpus/world_square.ppm" \
  "$gen/world_truncated.jpg" "$work/no_such_world.jpg"; do
  check_fails render_camera_frames 1 "$(basename "$f")" -- --world="$f" --trajectory="$traj_ok" \
    --out="$out/cam.p"
done

# Outputs that cannot be written: checked before the work, exit 2 naming the path, nothing left
# (tools_behaviour_test.sh has the other cases).
check_fails solve_trajectory 2 "no_such_dir" -- --imu="$gen/imu_valid.csv" \
  --out="$out/no_such_dir/traj.csv"
check_fails evaluate_trajectory 2 "no_such_dir" -- --trajectory="$truth_ok" \
  --truth="$truth_ok" --json_out="$out/no_such_dir/scores.json"
check_fails stitch_panorama 2 "no_such_dir" -- --cam="$cam_ok" --trajectory="$traj_ok" \
  --width_px=256 --out="$out/no_such_dir/pano.png"

# Bad flags (with good inputs): exit 2, naming the flag.
check_fails solve_trajectory 2 node_spacing_s -- --imu="$imu_ok" --out="$out/t.csv" --node_spacing_s=-1
check_fails solve_trajectory 2 backend -- --imu="$imu_ok" --out="$out/t.csv" --backend=nope
check_fails solve_trajectory 2 pgd_iterations -- --imu="$imu_ok" --out="$out/t.csv" --pgd_iterations=-5
check_fails solve_trajectory 2 max_num_iterations -- --imu="$imu_ok" --out="$out/t.csv" --max_num_iterations=abc
check_fails solve_trajectory 2 sensor -- --imu="$imu_ok" --out="$out/t.csv" --sensor=nope
check_fails solve_trajectory 2 initial_trust_region_radius -- --imu="$imu_ok" --out="$out/t.csv" --initial_trust_region_radius=0
check_fails solve_trajectory 2 orientation_tolerance_rad -- --imu="$imu_ok" --out="$out/t.csv" --orientation_tolerance_rad=nan
check_fails solve_trajectory 2 gyro_rotation_prior_sigma_rad -- --imu="$imu_ok" --out="$out/t.csv" --gyro_rotation_prior_sigma_rad=-0.1
check_fails solve_trajectory 2 no_such_flag -- --imu="$imu_ok" --out="$out/t.csv" --no_such_flag=1
check_fails solve_trajectory 2 stray -- --imu="$imu_ok" --out="$out/t.csv" stray
check_fails solve_trajectory 2 out -- --imu="$imu_ok"
check_fails calibrate_imu 2 window_s -- --imu="$imu_ok" --window_s=0
check_fails calibrate_imu 2 min_static_s -- --imu="$imu_ok" --min_static_s=-1
check_fails calibrate_imu 2 sensor -- --imu="$imu_ok" --sensor=nope
check_fails calibrate_imu 2 no_such_flag -- --imu="$imu_ok" --no_such_flag
check_fails calibrate_imu 2 imu -- --sensor=auto
check_fails evaluate_trajectory 2 no_such_flag -- --trajectory="$truth_ok" --truth="$truth_ok" --no_such_flag
check_fails evaluate_trajectory 2 summary -- --trajectory="$truth_ok" --truth="$truth_ok" --summary=a.json
check_fails evaluate_trajectory 2 truth -- --trajectory="$truth_ok"
check_fails evaluate_trajectory 2 stray -- --trajectory="$truth_ok" --truth="$truth_ok" stray
# Noise or biases beyond any sensor's (1e308 wrote inf samples): bad flags.
check_fails simulate_imu 2 gyro_noise_rad_s_sqrt_hz -- --trajectory="$traj_ok" --out="$out/imu.csv" --gyro_noise_rad_s_sqrt_hz=1e308
check_fails simulate_imu 2 gyro_bias_rad_s -- --trajectory="$traj_ok" --out="$out/imu.csv" --gyro_bias_rad_s=1e308,0,0
check_fails render_camera_frames 2 rows -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --rows=0
check_fails render_camera_frames 2 rate_hz -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --rate_hz=-1
check_fails render_camera_frames 2 hfov_deg -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --hfov_deg=0
check_fails render_camera_frames 2 camera_model -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --camera_model=nope
check_fails render_camera_frames 2 no_such_flag -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --no_such_flag
check_fails render_camera_frames 2 out -- --world="$world_ok" --trajectory="$traj_ok"
check_fails render_camera_frames 2 camera_rotation_deg -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --camera_rotation_deg=1,2
check_fails render_camera_frames 2 camera_rotation_deg -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --camera_rotation_deg=1,x,3
check_fails render_camera_frames 2 camera_rotation_deg -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --camera_rotation_deg=0,0,nan
check_fails render_camera_frames 2 camera_rotation_deg -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --camera_rotation_deg=0,120,160
check_fails render_camera_frames 2 time_offset_s -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --time_offset_s=11
check_fails render_camera_frames 2 time_offset_s -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --time_offset_s=inf
check_fails render_camera_frames 2 exposure_s -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --exposure_s=-0.01
check_fails render_camera_frames 2 exposure_s -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --exposure_s=0.1
check_fails render_camera_frames 2 exposure_s -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --rate_hz=0.5 --exposure_s=1
printf 't,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0,0,0\n' >"$work/traj_0.1_s.csv"
check_fails render_camera_frames 1 traj_0.1_s.csv -- --world="$world_ok" --trajectory="$work/traj_0.1_s.csv" --out="$out/cam.p" --rate_hz=5 --exposure_s=0.15
check_fails render_camera_frames 2 exposure_subviews -- --world="$world_ok" --trajectory="$traj_ok" --out="$out/cam.p" --exposure_s=0.01 --exposure_subviews=-1
# The camera model's flags and the rig's priors with --cam: bad flags (exit 2) before any file
# is read, named as the flags they are.
check_fails solve_trajectory 2 hfov_deg -- --imu="$imu_ok" --cam="$cam_ok" --out="$out/t.csv" --hfov_deg=0
check_fails solve_trajectory 2 focal_length_px -- --imu="$imu_ok" --cam="$cam_ok" --out="$out/t.csv" --focal_length_px=-5
check_fails solve_trajectory 2 "--time_offset_s=nan" -- --imu="$imu_ok" --cam="$cam_ok" --out="$out/t.csv" --time_offset_s=nan
check_fails stitch_panorama 2 width_px -- --cam="$cam_ok" --trajectory="$traj_ok" --out="$out/p.png" --width_px=0
check_fails stitch_panorama 2 width_px -- --cam="$cam_ok" --trajectory="$traj_ok" --out="$out/p.png" --width_px=7
check_fails stitch_panorama 2 blend -- --cam="$cam_ok" --trajectory="$traj_ok" --out="$out/p.png" --blend=nope
check_fails stitch_panorama 2 projection -- --cam="$cam_ok" --trajectory="$traj_ok" --out="$out/p.png" --projection=nope
check_fails stitch_panorama 2 multiband_num_bands -- --cam="$cam_ok" --trajectory="$traj_ok" --out="$out/p.png" --multiband_num_bands=0
check_fails stitch_panorama 2 no_such_flag -- --cam="$cam_ok" --trajectory="$traj_ok" --out="$out/p.png" --no_such_flag
check_fails stitch_panorama 2 cam -- --trajectory="$traj_ok" --out="$out/p.png"

# Flagfiles: read by the tools themselves (gflags recursed without end on a file that names
# itself and skipped a flagfile's mistakes), so a bad one is exit 2 naming the file or the flag.
printf -- '--flagfile=%s\n' "$work/self.flags" >"$work/self.flags"
printf -- '--flagfile=%s\n' "$work/loop_b.flags" >"$work/loop_a.flags"
printf -- '--flagfile=%s\n' "$work/loop_a.flags" >"$work/loop_b.flags"
printf -- '# comment\n--node_spacing=0.1\n' >"$work/typo.flags"
printf -- '--imu=%s\nnot = a flag\n' "$imu_ok" >"$work/nonflag.flags"
printf -- '--out=%s\n--imu\n--quiet\n' "$out/t.csv" >"$work/novalue.flags"
check_fails solve_trajectory 2 "self.flags: includes itself" -- --flagfile="$work/self.flags"
check_fails solve_trajectory 2 "loop_a.flags: includes itself" -- --flagfile="$work/loop_a.flags"
check_fails solve_trajectory 2 "node_spacing" -- --imu="$imu_ok" --out="$out/t.csv" \
  --flagfile="$work/typo.flags"
check_fails solve_trajectory 2 "nonflag.flags:2" -- --flagfile="$work/nonflag.flags"
check_fails solve_trajectory 2 "novalue.flags:2: --imu needs a value" -- \
  --flagfile="$work/novalue.flags"
check_fails stitch_panorama 2 "is a folder" -- --flagfile="$work"
check_fails solve_trajectory 2 bias_knot_spacing_s -- --imu="$imu_ok" --out="$out/t.csv" \
  --bias_knot_spacing_s=1e-9

# gflags' own flagfile forms: a comma list of files, sections of flags for named programs (the
# other program's unknown flag is not this one's).
printf -- '--imu=%s\n' "$imu_ok" >"$work/imu.flags"
printf -- '--out=%s\n--summary=%s\nstitch_* render_camera_frames\n--width_px=64\n' \
  "$out/traj.csv" "$out/summary.json" >"$work/outputs.flags"
check_accepts solve_trajectory '"samples": ' "imu.flags,outputs.flags" -- \
  --flagfile="$work/imu.flags,$work/outputs.flags" --quiet

# An output that is an input: refused before anything is read (exit 2), the input intact.
cp "$gen/imu_valid.csv" "$work/same.csv"
check_fails solve_trajectory 2 "is the input --imu" -- --imu="$work/same.csv" --out="$work/same.csv"
check_fails solve_trajectory 2 "is the input --imu" -- --imu="$work/same.csv" --out="$out/t.csv" \
  --summary="$work/same.csv"
check_fails solve_trajectory 2 "is also --out" -- --imu="$imu_ok" --out="$out/t.csv" \
  --summary="$out/t.csv"
check_fails evaluate_trajectory 2 "is the input --trajectory" -- --trajectory="$work/same.csv" \
  --truth="$truth_ok" --json_out="$work/same.csv"
check_fails simulate_imu 2 "is the input --trajectory" -- --trajectory="$work/same.csv" \
  --out="$work/same.csv"
check_fails calibrate_imu 2 "is the input --imu" -- --imu="$work/same.csv" --out="$work/same.csv"
if in_part; then
  if cmp -s "$gen/imu_valid.csv" "$work/same.csv"; then
    report OK "outputs naming an input leave it intact" "same.csv unchanged"
  else
    report FAIL "outputs naming an input leave it intact" "same.csv was overwritten"
  fi
fi

# Bad device calibration files (solve_trajectory --calibration): exit 1, one line naming the
# file and the key, nothing written.
calibration_ok=$source_dir/data/ece276a_device_calibration.json
grep -v '"gyro_error_theta"' "$calibration_ok" >"$work/cal_missing_field.json"
sed 's/"sensor": "ece276a"/"sensor": 5/' "$calibration_ok" >"$work/cal_wrong_type.json"
sed 's/"gyro_error_theta": \[[^,]*,/"gyro_error_theta": [null,/' "$calibration_ok" >"$work/cal_nan.json"
sed 's/"sensor": "ece276a"/"sensor": "broad"/' "$calibration_ok" >"$work/cal_wrong_sensor.json"
printf '{"format": "orientrack device calibration", "format_version": 1,' >"$work/cal_truncated.json"
sed 's/"gyro_error_theta": \[[^,]*,/"gyro_error_theta": [-1,/' "$calibration_ok" >"$work/cal_singular.json"
for f in cal_missing_field.json cal_wrong_type.json cal_nan.json cal_wrong_sensor.json \
  cal_truncated.json no_such_calibration.json cal_singular.json; do
  check_fails solve_trajectory 1 "$f" -- --imu="$imu_ok" --out="$out/t.csv" \
    --calibration="$work/$f" --quiet
done
check_fails solve_trajectory 1 "gyro_error_theta" -- --imu="$imu_ok" --out="$out/t.csv" \
  --calibration="$work/cal_missing_field.json" --quiet
check_fails solve_trajectory 1 "key 'sensor'" -- --imu="$imu_ok" --out="$out/t.csv" \
  --calibration="$work/cal_wrong_sensor.json" --quiet
check_fails solve_trajectory 2 calibration_mode -- --imu="$imu_ok" --out="$out/t.csv" \
  --calibration="$calibration_ok" --calibration_mode=nope
check_fails solve_trajectory 2 calibration_mode -- --imu="$imu_ok" --out="$out/t.csv" \
  --calibration_mode=prior
check_fails calibrate_imu 2 out -- --imu="$imu_ok" --out="$work/no_such_dir/device.json"
check_accepts solve_trajectory '"device_calibration": \{[[:space:]]*"file": "[^"]*ece276a_device_calibration.json",[[:space:]]*"mode": "prior"' \
  ece276a_device_calibration.json -- --imu="$imu_ok" --out="$out/traj.csv" \
  --summary="$out/summary.json" --calibration="$calibration_ok" --calibration_mode=prior --quiet
check_accepts calibrate_imu '"format": "orientrack device calibration"' imuRaw1.p -- \
  --imu="$imu_ok,$imu_ok" --out="$out/device.json"

# Accepted: duplicate timestamps are dropped and counted; invalid VICON samples are skipped and
# counted.
check_accepts calibrate_imu 'duplicates dropped: 2\)' imu_duplicates.csv -- \
  --imu="$gen/imu_duplicates.csv"
check_accepts solve_trajectory '"duplicates_dropped": 2[,}]' imu_duplicates.csv -- \
  --imu="$gen/imu_duplicates.csv" --out="$out/traj.csv" --summary="$out/summary.json" --quiet
check_accepts evaluate_trajectory '"truth_invalid": ?4[,}]' vicon_invalid_samples.p -- \
  --trajectory="$traj_ok" --truth="$gen/vicon_invalid_samples.p"
if [[ -f $shared/ece276a/viconRot6.p ]]; then
  check_accepts evaluate_trajectory '"truth_invalid": ?[1-9][0-9]*' viconRot6.p -- \
    --trajectory="$shared/ece276a/viconRot6.p" --truth="$shared/ece276a/viconRot6.p"
fi

# check_solve_warning LABEL WARNING CONVERGED -- ARGS...: solve_trajectory exits 0; its stderr
# has a line with WARNING (empty: no "warning" line at all) and its summary says "converged":
# CONVERGED.
check_solve_warning() {
  in_part || return 0
  local label="solve_trajectory $1" warning=$2 converged=$3
  shift 4
  run_tool solve_trajectory "$@" --summary="$out/summary.json" --quiet
  local problems=() line found="" summary status_text
  for line in "${stderr_lines[@]}"; do
    if [[ $line == *warning* ]]; then
      if [[ -n $warning && $line == *"$warning"* ]]; then found=$line; else problems+=("'$line'"); fi
    fi
  done
  [[ -z $warning || -n $found ]] || problems+=("no warning '$warning'")
  local text=""
  [[ -f $out/summary.json ]] && text=$(<"$out/summary.json")
  [[ $text =~ \"converged\":\ $converged, ]] || problems+=("summary lacks \"converged\": $converged")
  ((status == 0)) || { describe_status; problems+=("$status_text"); }
  summarize_stderr
  if ((${#problems[@]} == 0)); then
    report OK "$label" "exit 0: ${found:-no warning}"
  else
    local joined
    printf -v joined '%s; ' "${problems[@]}"
    report FAIL "$label" "${joined%; } -- $summary"
  fi
}

# A solve whose cost rises is not converged (the weighted cost is not what pgd's fixed step
# suits); Levenberg-Marquardt on the same data converges without a warning; at its iteration cap
# it warns.
check_solve_warning "--backend=pgd --cost=weighted (cost rises)" "the cost rose" false -- \
  --imu="$imu_ok" --out="$out/traj.csv" --backend=pgd --cost=weighted
check_solve_warning "--backend=ceres_lm" "" true -- --imu="$imu_ok" --out="$out/traj.csv"
check_solve_warning "--max_num_iterations=1" "raise --max_num_iterations" false -- \
  --imu="$imu_ok" --out="$out/traj.csv" --max_num_iterations=1

# Ctrl-C during long runs.
check_interrupted 0.3 solve_trajectory --imu="$imu_ok" --backend=pgd --pgd_iterations=100000 \
  --out="$out/traj.csv" --summary="$out/summary.json" --quiet
check_interrupted 0.2 stitch_panorama --cam="$gen/cam_valid_12_frames.p" --trajectory="$traj_ok" \
  --width_px=8192 --blend=feather --out="$out/pano.png" --summary="$out/stitch.json"
check_interrupted 0.5 render_camera_frames --world="$world_ok" --trajectory="$traj_ok" \
  --out="$out/cam.p"

echo "tools_bad_input_test (part $part/$parts): $passed passed, $failed failed, $((SECONDS - started)) s"
[[ $failed -eq 0 ]]
