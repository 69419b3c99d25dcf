#!/usr/bin/env python3
"""What the Python binding adds to a solve's time (issue 12's target: < 5%).

For each course recording (../shared/data/ece276a/imuRawN.p) and each repetition, interleaved:
  - cpp_s:    the solve's own time as the library measures it (summary "solve_time_s":
              preintegration + solve + per-sample output, inside EstimateTrajectory);
  - call_s:   the wall time of the EstimateTrajectory call itself (Solution.library_call_s: also
              its input checks and the Ceres problem's teardown, which the CLI pays too);
  - python_s: the wall time of orientrack.solve(recording) from Python (option keywords, GIL
              release, the library call, the summary dict, the output arrays);
  - cli_s:    the wall time of `solve_trajectory --imu=... --out=... --quiet` (process start,
              reading and calibrating the file, the solve, writing the CSV), against
  - py_file_s: load_imu(path) + solve() + save_trajectory() from Python: the same work.
Medians over the repetitions. The binding's overhead is python_s / call_s - 1 (what the binding
adds to the library call); python_s / cpp_s - 1 also counts the library's work outside its clock.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--repeats=15] [--bin=build/bin]
"""

import argparse
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import orientrack

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--bin", default=str(ROOT / "build" / "bin"))
    parser.add_argument("--data", default=str(ROOT.parent / "shared" / "data" / "ece276a"))
    parser.add_argument("--backend", default="ceres_lm")
    args = parser.parse_args()
    recordings = sorted(pathlib.Path(args.data).glob("imuRaw*.p"), key=lambda p: int(p.stem[6:]))
    if not recordings:
        sys.exit(f"{args.data}: no imuRaw*.p")
    solve_tool = pathlib.Path(args.bin) / "solve_trajectory"
    print(f"orientrack {orientrack.__version__} at {orientrack.__file__}; {args.repeats} repetitions, "
          f"backend {args.backend}, medians")
    print(f"{'recording':<12} {'samples':>7} {'cpp_ms':>8} {'call_ms':>8} {'python_ms':>9} {'vs_call':>8} "
          f"{'vs_cpp':>7} {'cli_ms':>8} {'py_file_ms':>10} {'py/cli':>7}")
    totals = {"cpp": 0.0, "call": 0.0, "python": 0.0, "cli": 0.0, "py_file": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "traj.csv"
        for path in recordings:
            recording = orientrack.load_imu(path)
            orientrack.solve(recording, backend=args.backend)  # warm up
            cpp, call, python, cli, py_file = [], [], [], [], []
            for _ in range(args.repeats):
                start = time.perf_counter()
                solution = orientrack.solve(recording, backend=args.backend)
                python.append(time.perf_counter() - start)
                cpp.append(solution.summary["solve_time_s"])
                call.append(solution.library_call_s)

                start = time.perf_counter()
                subprocess.run([str(solve_tool), f"--imu={path}", f"--out={out}", "--quiet",
                                f"--backend={args.backend}"], check=True)
                cli.append(time.perf_counter() - start)

                start = time.perf_counter()
                orientrack.save_trajectory(out, orientrack.solve(orientrack.load_imu(path), backend=args.backend))
                py_file.append(time.perf_counter() - start)
            m = {k: statistics.median(v) for k, v in
                 (("cpp", cpp), ("call", call), ("python", python), ("cli", cli), ("py_file", py_file))}
            for key in totals:
                totals[key] += m[key]
            row(path.stem, len(recording), m)
    row("all", "", totals)


def row(name, samples, m):
    print(f"{name:<12} {samples:>7} {1e3 * m['cpp']:>8.2f} {1e3 * m['call']:>8.2f} {1e3 * m['python']:>9.2f} "
          f"{100 * (m['python'] / m['call'] - 1):>7.1f}% {100 * (m['python'] / m['cpp'] - 1):>6.1f}% "
          f"{1e3 * m['cli']:>8.1f} {1e3 * m['py_file']:>10.1f} {m['py_file'] / m['cli']:>7.2f}")


if __name__ == "__main__":
    main()
