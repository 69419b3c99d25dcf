#!/usr/bin/env bash
# Generates the bad inputs that are binary, large or derived from real recordings (the small text
# cases are committed in tests/bad_inputs/; tests/bad_inputs/README.md lists every case).
#
#   bash tests/make_bad_inputs.sh OUT_DIR SOURCE_DIR [SHARED_DATA_DIR]
#
# SOURCE_DIR is the checkout (for data/imuRaw1.p); with SHARED_DATA_DIR the truncated real .mat
# cases are made too. Uses only bash, printf and head: no python (CI has no numpy).
set -euo pipefail

if [[ $# -lt 2 ]]; then
  echo "usage: $0 OUT_DIR SOURCE_DIR [SHARED_DATA_DIR]" >&2
  exit 2
fi
out=$1
src=$2
shared=${3:-}
mkdir -p "$out"

imu_pickle="$src/data/imuRaw1.p"
if [[ ! -f $imu_pickle ]]; then
  echo "$0: $imu_pickle: missing" >&2
  exit 1
fi

# ---------------------------------------------------------------------------------------------
# Byte helpers.

# repeat TEXT COUNT: TEXT repeated COUNT times (by doubling: fast for 10^5).
repeat() {
  local unit=$1 count=$2 result=""
  while ((count > 0)); do
    if ((count & 1)); then result+=$unit; fi
    unit+=$unit
    count=$((count >> 1))
  done
  printf '%s' "$result"
}

# le32 N: N as 4 little-endian bytes.
le32() {
  local n=$1 escaped
  printf -v escaped '\\x%02x\\x%02x\\x%02x\\x%02x' $((n & 255)) $(((n >> 8) & 255)) \
    $(((n >> 16) & 255)) $(((n >> 24) & 255))
  printf '%b' "$escaped"
}

# Doubles given as 16 hex digits (IEEE 754 bit patterns, most significant first).
readonly F8_ZERO=0000000000000000 F8_ONE=3ff0000000000000 F8_TWO=4000000000000000
readonly F8_MINUS_ONE=bff0000000000000 F8_NAN=7ff8000000000000

# f8_escaped HEX...: little-endian bytes as Python escapes (\x00...), for protocol 0 S'...'.
f8_escaped() {
  local hex i escaped=""
  for hex in "$@"; do
    for ((i = 14; i >= 0; i -= 2)); do escaped+="\\x${hex:i:2}"; done
  done
  printf '%s' "$escaped"
}
# f8_raw HEX...: the same bytes, raw (for .mat files).
f8_raw() {
  local hex i escaped=""
  for hex in "$@"; do
    for ((i = 14; i >= 0; i -= 2)); do escaped+="\\x${hex:i:2}"; done
  done
  printf '%b' "$escaped"
}
# f8_seconds N...: the doubles N (small non-negative integers: timestamps in seconds) as Python
# escapes, like f8_escaped.
f8_seconds() {
  local n exponent hex escaped="" i
  for n in "$@"; do
    exponent=0
    while ((n >> (exponent + 1) > 0)); do exponent=$((exponent + 1)); done
    if ((n == 0)); then hex=0; else
      hex=$((((1023 + exponent) << 52) | ((n << (52 - exponent)) & ((1 << 52) - 1))))
    fi
    printf -v hex '%016x' "$hex"
    for ((i = 14; i >= 0; i -= 2)); do escaped+="\\x${hex:i:2}"; done
  done
  printf '%s' "$escaped"
}

# ---------------------------------------------------------------------------------------------
# Protocol 0 pickles written the way the course's files are (numpy _reconstruct + BUILD), as
# streams: { p0_dict_open; p0_item KEY COMMAND...; ...; p0_dict_close; } >file.

# p0_array SHAPE DTYPE FORTRAN COMMAND...: one ndarray. SHAPE "3 3 6"; DTYPE "f8" / "u1" / "u2";
# FORTRAN I00 or I01; COMMAND prints the S'...' body (escaped, or printable bytes).
p0_array() {
  local shape=$1 dtype=$2 fortran=$3 dim order='<'
  shift 3
  [[ $dtype == u1 ]] && order='|'
  printf 'cnumpy.core.multiarray\n_reconstruct\n(cnumpy\nndarray\n(I0\ntS%s\ntR(I1\n(' "'b'"
  for dim in $shape; do printf 'L%sL\n' "$dim"; done
  printf "tcnumpy\ndtype\n(S'%s'\nI0\nI1\ntR(I3\nS'%s'\nNNNI-1\nI-1\nI0\ntb%s\nS'" \
    "$dtype" "$order" "$fortran"
  "$@"
  printf "'\ntb"
}
# ts_p0 SECONDS...: a (1, N) float64 timestamp array.
ts_p0() { p0_array "1 $#" f8 I00 f8_seconds "$@"; }
# spaces N: N bytes of value 32 (printable pixel and count data).
spaces() { printf '%*s' "$1" ''; }
p0_dict_open() { printf '(dp0\n'; }
p0_dict_close() { printf '.'; }
# p0_item KEY COMMAND...: one dict entry whose value COMMAND prints.
p0_item() {
  printf "S'%s'\n" "$1"
  shift
  "$@"
  printf 's'
}

# ---------------------------------------------------------------------------------------------
# Truncated and damaged copies of the real imuRaw1.p (protocol 0, 321491 bytes).
size=$(($(wc -c <"$imu_pickle")))
head -c 3 "$imu_pickle" >"$out/trunc_header.p"          # "(dp": inside the dict opening
head -c 40 "$imu_pickle" >"$out/trunc_global.p"         # inside the _reconstruct global name
head -c 110 "$imu_pickle" >"$out/trunc_shape.p"         # inside the shape tuple (L6L, L5645L)
head -c 1000 "$imu_pickle" >"$out/trunc_data.p"         # inside the 'vals' data string
head -c $((size / 2)) "$imu_pickle" >"$out/trunc_half.p" # inside the 'ts' data string
head -c $((size - 1)) "$imu_pickle" >"$out/trunc_before_stop.p"  # everything but STOP

# Deep nesting: 10^5 MARKs inside a dict; 10^5 nested 1-tuples (protocol 2 TUPLE1), which only
# the object count limits.
{ printf "(dp0\nS'vals'\n"; repeat '(' 100000; } >"$out/deep_marks.p"
{ printf '\x80\x02)'; repeat $'\x85' 100000; printf '.'; } >"$out/deep_tuples.p"

# Protocol 2 with a dangerous global (what pickle.dumps(os.system) style exploits write).
printf '\x80\x02cposix\nsystem\nq\x00X\x02\x00\x00\x00lsq\x01\x85q\x02Rq\x03.' \
  >"$out/p2_posix_system.p"
printf '\x80\x02cbuiltins\neval\nq\x00X\x03\x00\x00\x001+1q\x01\x85q\x02Rq\x03.' \
  >"$out/p2_builtins_eval.p"
# Protocol 4 STACK_GLOBAL of subprocess.Popen.
printf '\x80\x04\x8c\x0asubprocess\x94\x8c\x05Popen\x94\x93\x94\x8c\x02ls\x94\x85\x94R\x94.' \
  >"$out/p4_subprocess_popen.p"
# An unsupported protocol.
printf '\x80\x09N.' >"$out/protocol9.p"

# ---------------------------------------------------------------------------------------------
# VICON-like ground truth: rots (3, 3, N) Fortran order, ts (1, N).
identity=("$F8_ONE" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ONE" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO"
  "$F8_ONE")
nan9=("$F8_NAN" "$F8_NAN" "$F8_NAN" "$F8_NAN" "$F8_NAN" "$F8_NAN" "$F8_NAN" "$F8_NAN" "$F8_NAN")
zero9=("$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO"
  "$F8_ZERO")
twice=("$F8_TWO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_TWO" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO"
  "$F8_TWO")
reflection=("$F8_ONE" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO" "$F8_ONE" "$F8_ZERO" "$F8_ZERO" "$F8_ZERO"
  "$F8_MINUS_ONE")
# Samples at t = 1..6 s: identity, NaN, zero, 2*I, a reflection (det -1), identity.
{
  p0_dict_open
  p0_item rots p0_array "3 3 6" f8 I01 f8_escaped "${identity[@]}" "${nan9[@]}" "${zero9[@]}" \
    "${twice[@]}" "${reflection[@]}" "${identity[@]}"
  p0_item ts ts_p0 1 2 3 4 5 6
  p0_dict_close
} >"$out/vicon_invalid_samples.p"
# Every sample invalid.
{
  p0_dict_open
  p0_item rots p0_array "3 3 2" f8 I01 f8_escaped "${nan9[@]}" "${zero9[@]}"
  p0_item ts ts_p0 1 2
  p0_dict_close
} >"$out/vicon_all_invalid.p"
# Time going backwards (valid matrices).
{
  p0_dict_open
  p0_item rots p0_array "3 3 3" f8 I01 f8_escaped "${identity[@]}" "${identity[@]}" \
    "${identity[@]}"
  p0_item ts ts_p0 1 3 2
  p0_dict_close
} >"$out/vicon_backwards.p"
# rots with the wrong shape (3, 3): one matrix, no sample axis.
{
  p0_dict_open
  p0_item rots p0_array "3 3" f8 I01 f8_escaped "${identity[@]}"
  p0_item ts ts_p0 1
  p0_dict_close
} >"$out/vicon_rots_2d.p"

# ---------------------------------------------------------------------------------------------
# IMU pickles with the right structure and wrong content. Raw counts are uint16 (2 bytes each;
# the data bytes are spaces: 0x2020 counts).
# imu_pickle VALS_SHAPE VALS_DTYPE DATA_BYTES [TS_SECONDS...]: vals, then ts if seconds are given.
imu_pickle() {
  local shape=$1 dtype=$2 bytes=$3
  shift 3
  p0_dict_open
  p0_item vals p0_array "$shape" "$dtype" I01 spaces "$bytes"
  (($# > 0)) && p0_item ts ts_p0 "$@"
  p0_dict_close
}
imu_pickle "5 2" u2 20 1 2 >"$out/imu_vals_5_rows.p"
imu_pickle "6 2" u2 24 1 2 3 >"$out/imu_ts_length_mismatch.p"
imu_pickle "6 2" u2 24 >"$out/imu_missing_ts.p"
# 10^12 elements declared, 24 bytes given (a 400-byte file must not allocate 2 TB).
imu_pickle "6 166666666667" u2 24 1 2 >"$out/imu_huge_shape.p"
# Data string shorter than the declared shape.
imu_pickle "6 100" u2 24 1 2 >"$out/imu_data_too_short.p"
# Unsupported dtypes: complex128 and object arrays.
imu_pickle "6 2" c16 192 1 2 >"$out/imu_dtype_c16.p"
imu_pickle "6 2" O 96 1 2 >"$out/imu_dtype_object.p"
# A NaN timestamp (6 samples).
{
  p0_dict_open
  p0_item vals p0_array "6 6" u2 I01 spaces 72
  p0_item ts p0_array "1 6" f8 I00 f8_escaped "$F8_ONE" "$F8_NAN" "$F8_TWO" "$F8_TWO" "$F8_TWO" \
    "$F8_TWO"
  p0_dict_close
} >"$out/imu_ts_nan.p"

# ---------------------------------------------------------------------------------------------
# Camera pickles: cam uint8 (rows, cols, 3, K), ts (1, K). Pixel bytes are spaces (value 32).
# camera_pickle CAM_SHAPE CAM_DTYPE DATA_BYTES TS_SECONDS...
camera_pickle() {
  local shape=$1 dtype=$2 bytes=$3
  shift 3
  p0_dict_open
  p0_item cam p0_array "$shape" "$dtype" I00 spaces "$bytes"
  p0_item ts ts_p0 "$@"
  p0_dict_close
}
# Full course size (240, 320, 3, 1) with 2 timestamps: frame count does not match (230 kB).
camera_pickle "240 320 3 1" u1 230400 1 2 >"$out/cam_ts_count_mismatch.p"
# Right count, frames of 2 x 2: not the camera model's 240 x 320.
camera_pickle "2 2 3 2" u1 24 1 2 >"$out/cam_small_frames.p"
# float64 frames.
camera_pickle "2 2 3 1" f8 96 1 >"$out/cam_float_frames.p"
# A NaN frame timestamp.
{
  p0_dict_open
  p0_item cam p0_array "2 2 3 2" u1 I00 spaces 24
  p0_item ts p0_array "1 2" f8 I00 f8_escaped "$F8_ONE" "$F8_NAN"
  p0_dict_close
} >"$out/cam_ts_nan.p"
# Valid course-size recordings: 1 frame at t = 1 s (for the trajectory cases of stitch_panorama)
# and 12 frames at t = 1..12 s (for its Ctrl-C test).
camera_pickle "240 320 3 1" u1 230400 1 >"$out/cam_valid_1_frame.p"
camera_pickle "240 320 3 12" u1 $((230400 * 12)) 1 2 3 4 5 6 7 8 9 10 11 12 \
  >"$out/cam_valid_12_frames.p"

# Camera folders (stitch_panorama --cam=FOLDER).
mkdir -p "$out/camdir_no_csv" "$out/camdir_missing_frame" "$out/camdir_huge_frame_number" \
  "$out/camdir_corrupt_frame"
printf 'frame,t\nframe_000000.png,1.0\n' >"$out/camdir_missing_frame/timestamps.csv"
printf 'frame,t\n99999999999999999999999,1.0\n' >"$out/camdir_huge_frame_number/timestamps.csv"
printf 'frame,t\nframe_000000.png,1.0\n' >"$out/camdir_corrupt_frame/timestamps.csv"
printf 'not a PNG\n' >"$out/camdir_corrupt_frame/frame_000000.png"
# A photograph cut in half: OpenCV decodes it without an error (the rest grey); refused.
photo="$src/data/indoor_kiara_2k.jpg"
head -c $(($(wc -c <"$photo") / 2)) "$photo" >"$out/world_truncated.jpg"
mkdir -p "$out/camdir_truncated_jpeg"
printf 'frame,t\nhalf.jpg,1.0\n' >"$out/camdir_truncated_jpeg/timestamps.csv"
cp "$out/world_truncated.jpg" "$out/camdir_truncated_jpeg/half.jpg"
mkdir -p "$out/camdir_time_backwards" "$out/camdir_time_repeated"
printf 'frame,t\nframe_000000.png,2.0\nframe_000001.png,1.0\n' \
  >"$out/camdir_time_backwards/timestamps.csv"
printf 'frame,t\nframe_000000.png,1.0\nframe_000000.png,1.0\n' \
  >"$out/camdir_time_repeated/timestamps.csv"

# ---------------------------------------------------------------------------------------------
# MATLAB v5 files by hand: a 128-byte header, then uncompressed miMATRIX elements.
mat_header() {  # mat_header [VERSION]: 116 bytes text, 8 bytes subsystem offset, version, "IM"
  local version=${1:-0x0100}
  printf '%-116s' 'MATLAB 5.0 MAT-file, Platform: GLNXA64, Created by: orientrack bad-input corpus'
  printf '\0\0\0\0\0\0\0\0'
  local escaped
  printf -v escaped '\\x%02x\\x%02x' $((version & 255)) $((version >> 8))
  printf '%bIM' "$escaped"
}
# mat_double NAME ROWS COLS HEX...: a double matrix (column-major values).
mat_double() {
  local name=$1 rows=$2 cols=$3
  shift 3
  local name_padded=$((((${#name} + 7) / 8) * 8)) data_bytes=$((8 * $#))
  le32 14
  le32 $((16 + 16 + 8 + name_padded + 8 + data_bytes))
  le32 6; le32 8; le32 6; le32 0                    # array flags: mxDOUBLE_CLASS
  le32 5; le32 8; le32 "$rows"; le32 "$cols"        # dimensions (int32)
  le32 1; le32 ${#name}; printf '%s' "$name"        # name (int8), padded to 8 bytes
  local padding
  printf -v padding '%*s' $((name_padded - ${#name})) ''
  printf '%b' "${padding// /\\0}"
  le32 9; le32 "$data_bytes"                        # real part (double)
  (($# > 0)) && f8_raw "$@"
  return 0
}

mat_header >"$out/mat_header_only.mat"
{ mat_header; printf '%*s' 200 '' ; } >"$out/mat_header_then_garbage.mat"
{ mat_header; le32 14; le32 4000000000; printf 'short'; } >"$out/mat_element_past_end.mat"
{ mat_header 0x0200; } >"$out/mat_v73_header.mat"
{ mat_header; mat_double foo 1 1 "$F8_ONE"; } >"$out/mat_no_imu_variables.mat"
{
  mat_header
  mat_double vals 5 2 "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" \
    "$F8_ONE" "$F8_ONE" "$F8_ONE"
  mat_double ts 1 2 "$F8_ONE" "$F8_TWO"
} >"$out/mat_vals_5_rows.mat"
{ mat_header; mat_double rots 3 3 "${identity[@]}"; mat_double ts 1 1 "$F8_ONE"; } \
  >"$out/mat_rots_2d.mat"
# A valid raw IMU file (vals 6 x 2, ts 1 x 2): the unit test checks that every prefix fails.
{
  mat_header
  mat_double vals 6 2 "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_ONE" "$F8_TWO" \
    "$F8_TWO" "$F8_TWO" "$F8_TWO" "$F8_TWO" "$F8_TWO"
  mat_double ts 1 2 "$F8_ONE" "$F8_TWO"
} >"$out/mat_raw_imu_valid.mat"
# 10^10 declared elements, 8 bytes of data.
{ mat_header; mat_double vals 100000 100000 "$F8_ONE"; } >"$out/mat_huge_dims.mat"

if [[ -n $shared && -f $shared/ese650/imuRaw1.mat ]]; then
  mat=$shared/ese650/imuRaw1.mat
  mat_size=$(($(wc -c <"$mat")))
  head -c 100 "$mat" >"$out/mat_real_trunc_100.mat"     # inside the text header
  head -c 200 "$mat" >"$out/mat_real_trunc_200.mat"     # inside the first element
  head -c $((mat_size / 2)) "$mat" >"$out/mat_real_trunc_half.mat"
  head -c $((mat_size - 8)) "$mat" >"$out/mat_real_trunc_end.mat"
fi

# ---------------------------------------------------------------------------------------------
# IMU CSVs long enough for the static detector: 300 rows at 100 Hz, at rest, level.
# imu_csv_rows FIRST LAST [BACK_AT] [DUP_EVERY]: rows t,gx,gy,gz,ax,ay,az with t = k / 100 s.
imu_csv_rows() {
  local first=$1 last=$2 back_at=${3:--1} dup_every=${4:-0} k ms
  for ((k = first; k <= last; ++k)); do
    ms=$((10 * k))
    ((k == back_at)) && ms=$((ms - 50))
    ((dup_every > 0 && k > 0 && k % dup_every == 0)) && ms=$((ms - 10))
    printf '%d.%03d,0.001,-0.002,0.003,0.01,-0.02,9.80665\n' $((ms / 1000)) $((ms % 1000))
  done
}
{ printf 't,gx,gy,gz,ax,ay,az\n'; imu_csv_rows 0 299 150; } >"$out/imu_backwards.csv"
# Every 100th sample repeats the previous timestamp: 2 duplicates (k = 100, 200): accepted.
{ printf 't,gx,gy,gz,ax,ay,az\n'; imu_csv_rows 0 299 -1 100; } >"$out/imu_duplicates.csv"
# A valid 3 s recording (positive control).
{ printf 't,gx,gy,gz,ax,ay,az\n'; imu_csv_rows 0 299; } >"$out/imu_valid.csv"
# Wrong units: time in milliseconds (median interval 10 "s"); a turn at 120 deg/s written as if
# rad/s (beyond any gyro's range in rad/s).
{
  printf 't,gx,gy,gz,ax,ay,az\n'
  for ((k = 0; k < 300; ++k)); do printf '%d,0.001,-0.002,0.003,0.01,-0.02,9.80665\n' $((10 * k)); done
} >"$out/imu_time_ms.csv"
{
  printf 't,gx,gy,gz,ax,ay,az\n'
  for ((k = 0; k < 300; ++k)); do
    printf '%d.%02d,0.5,-0.3,%d,0.01,-0.02,9.80665\n' $((k / 100)) $((k % 100)) $((k < 100 ? 0 : 120))
  done
} >"$out/imu_gyro_deg_s.csv"
# A NaN in the last row of an otherwise valid recording.
{ printf 't,gx,gy,gz,ax,ay,az\n'; imu_csv_rows 0 298; printf '2.990,0,0,nan,0,0,9.8\n'; } \
  >"$out/imu_nan_last_row.csv"
