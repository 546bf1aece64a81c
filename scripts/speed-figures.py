#!/usr/bin/env python3
"""The whole-run speed figures of the paper case and the 1000-run sweep, measured on this
machine, as a Markdown table against their targets.

Every figure is the command line's own: `real_time_factor` from `summary.json` (the run loop,
the time series' writing left out) and the wall time of whole `honker` processes, start-up and
output included (timed around the child process, so a millisecond or so of starting it is
in); one run of a command gives both of its figures. Virtual machines scatter by tens of per
cent from run to run, so each figure is given as the median of its runs and the best of each
three runs in turn; the runs of the three commands are interleaved, so a slow stretch of the
machine falls on all of them.

    python3 scripts/speed-figures.py                 # 15 runs a figure, the sweep 3 times
    python3 scripts/speed-figures.py --runs 6 --sweeps 0
    python3 scripts/speed-figures.py --honker target/release/honker   # a binary already built
    python3 scripts/speed-figures.py --honker NEW --vs OLD --runs 11    # two builds, in turn

Without `--honker` it builds the release binary first (`cargo build --release --bin honker`).
With `--vs OTHER` every run of a command is followed by the same run of the other binary (A B
A B ...), and each figure gets the ratio of the two pair by pair (this binary's over the
other's: its median and range), which holds when the machine's speed drifts between pairs.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAPER = os.path.join(ROOT, "assets", "scenarios", "paper.toml")
THOUSAND = os.path.join(ROOT, "assets", "sweeps", "thousand.toml")

# The commands timed, each run of one giving every figure read from it.
COMMANDS = {
    "paper": ["run", "--scenario", PAPER],
    "paper, no time series": ["run", "--scenario", PAPER, "--no-timeseries"],
    "rapier": ["run", "--scenario", PAPER, "--model", "rapier"],
}

# (name, command, what is read, target): `loop` reads real_time_factor (higher is better),
# `wall` the whole process's seconds (lower is better).
FIGURES = [
    ("paper case loop figure, CSV", "paper", "loop", 4000.0),
    ("paper case loop figure, no time series", "paper, no time series", "loop", None),
    ("paper case whole process, CSV", "paper", "wall", 0.040),
    ("rapier loop figure, CSV", "rapier", "loop", 250.0),
    ("rapier whole process, CSV", "rapier", "wall", 0.120),
]


def fail(msg):
    print(f"speed-figures: {msg}", file=sys.stderr)
    sys.exit(1)


def once(honker, args, out):
    """One whole process: its wall seconds and its summary (None for a sweep)."""
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    r = subprocess.run(
        [honker, *args, "--out", out],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        last = r.stderr.strip().splitlines()[-1:] or ["(no message)"]
        fail(f"`honker {' '.join(args)}` exited {r.returncode}: {last[0]}")
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            return wall, json.load(f)
    return wall, None


def best_of_threes(values, higher):
    pick = max if higher else min
    return [pick(values[i : i + 3]) for i in range(0, len(values) - len(values) % 3, 3)]


def fmt(x, kind):
    return f"{x:,.0f}x".replace(",", " ") if kind == "loop" else f"{1000 * x:.0f} ms"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=15, help="runs a figure (3 to 300, default 15)")
    ap.add_argument(
        "--sweeps", type=int, default=3, help="runs of the 1000-run sweep (0 to 20, default 3)"
    )
    ap.add_argument("--honker", help="a honker binary to measure (default: build the release one)")
    ap.add_argument("--vs", help="a second honker binary, run in turn with the first")
    a = ap.parse_args()
    if not 3 <= a.runs <= 300:
        fail(f"--runs {a.runs}: give 3 to 300")
    if not 0 <= a.sweeps <= 20:
        fail(f"--sweeps {a.sweeps}: give 0 to 20")
    honker = a.honker
    if honker is None:
        print("building the release binary ...", file=sys.stderr)
        r = subprocess.run(["cargo", "build", "--release", "--bin", "honker"], cwd=ROOT)
        if r.returncode != 0:
            fail("cargo build --release --bin honker failed")
        target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
        honker = os.path.join(target, "release", "honker")
    binaries = [honker] + ([a.vs] if a.vs else [])
    for b in binaries:
        if not os.access(b, os.X_OK):
            fail(f"{b}: not an executable")

    tmp = tempfile.mkdtemp(prefix="speed-figures-")
    values = {
        (b, cmd, kind): [] for b in range(len(binaries)) for cmd in COMMANDS for kind in ("loop", "wall")
    }
    sweeps = [[] for _ in binaries]
    try:
        # One warm-up of each command, not counted (page cache, the binary's first load).
        for b in binaries:
            for args in COMMANDS.values():
                once(b, args, os.path.join(tmp, "warm"))
        for i in range(a.runs):
            print(f"run {i + 1} of {a.runs} of each command ...", file=sys.stderr)
            for k, (cmd, args) in enumerate(COMMANDS.items()):
                for j, b in enumerate(binaries):
                    wall, summary = once(b, args, os.path.join(tmp, f"c{k}-{j}"))
                    values[(j, cmd, "loop")].append(summary["real_time_factor"])
                    values[(j, cmd, "wall")].append(wall)
        for i in range(a.sweeps):
            print(f"sweep {i + 1} of {a.sweeps} (1000 runs x 60 s) ...", file=sys.stderr)
            for j, b in enumerate(binaries):
                wall, _ = once(b, ["sweep", THOUSAND], os.path.join(tmp, f"sweep-{j}"))
                sweeps[j].append(wall)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    if a.vs:
        compare(binaries, a.runs, values, sweeps)
        return
    sweeps = sweeps[0]
    values = {(cmd, kind): v for (j, cmd, kind), v in values.items() if j == 0}
    cores = os.cpu_count()
    print(f"| figure ({a.runs} runs each, interleaved; {cores} cores) | median | best of each three | target |")
    print("|---|---|---|---|")
    for name, cmd, kind, target in FIGURES:
        v = values[(cmd, kind)]
        higher = kind == "loop"
        best = best_of_threes(v, higher)
        if target is None:
            verdict = ""
        else:
            met = sum(1 for b in best if (b >= target if higher else b <= target))
            sign = ">=" if higher else "<="
            verdict = f"{sign} {fmt(target, kind)}: met in {met} of {len(best)} threes"
        print(
            f"| {name} | {fmt(statistics.median(v), kind)} | "
            f"{', '.join(fmt(b, kind) for b in best)} | {verdict} |"
        )
    if sweeps:
        met = sum(1 for s in sweeps if s <= 8.0)
        print(
            f"| `thousand.toml`, all cores | {statistics.median(sweeps):.2f} s | "
            f"{', '.join(f'{s:.2f} s' for s in sweeps)} (each run) | <= 8 s: met in {met} of {len(sweeps)} |"
        )


def ratios(mine, other):
    """This binary's figure over the other's, pair by pair: median, smallest, largest."""
    r = [m / o for m, o in zip(mine, other)]
    return f"{statistics.median(r):.3f} ({min(r):.3f}-{max(r):.3f})"


def compare(binaries, runs, values, sweeps):
    """The two binaries' medians side by side and their ratios pair by pair."""
    print(f"`--honker` {binaries[0]} against `--vs` {binaries[1]}, {runs} runs each in turn ({os.cpu_count()} cores)")
    print()
    print("| figure | median, --honker | median, --vs | ratio pair by pair | target |")
    print("|---|---|---|---|---|")
    for name, cmd, kind, target in FIGURES:
        mine, other = values[(0, cmd, kind)], values[(1, cmd, kind)]
        sign = ">=" if kind == "loop" else "<="
        print(
            f"| {name} | {fmt(statistics.median(mine), kind)} | {fmt(statistics.median(other), kind)} | "
            f"{ratios(mine, other)} | {'' if target is None else f'{sign} {fmt(target, kind)}'} |"
        )
    if sweeps[0]:
        print(
            f"| `thousand.toml`, all cores | {statistics.median(sweeps[0]):.2f} s | "
            f"{statistics.median(sweeps[1]):.2f} s | {ratios(sweeps[0], sweeps[1])} | <= 8 s |"
        )


if __name__ == "__main__":
    main()
