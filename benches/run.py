#!/usr/bin/env python3
"""The benchmark suite: `fascicle run` on the biceps phantom at three mesh sizes.

Prints a markdown table: seconds per stage (from report.json's timings_s), total wall time and
peak memory (max RSS of the child process), with the machine noted. Usage (from the repo root):

    cargo build --release -p fascicle-cli && python3 benches/run.py [--sizes 24,48,96]
"""
import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

STAGES = ["prepare", "attach", "mesh", "solve", "trace", "metrics", "tubes", "render"]


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def run_once(binary, resolution, seeds, workdir):
    out = os.path.join(workdir, f"res{resolution}")
    cmd = [binary, "-q", "--force", "run", "--phantom", "biceps", "--resolution", str(resolution),
           "--seeds", str(seeds), "--no-glb", "-o", out]
    start = time.monotonic()
    child = subprocess.Popen(cmd)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.monotonic() - start
    if status != 0:
        sys.exit(f"{' '.join(cmd)} failed with status {status}")
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)
    return report, wall, usage.ru_maxrss / 1024.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default="target/release/fascicle")
    parser.add_argument("--sizes", default="24,48,96", help="lattice resolutions")
    parser.add_argument("--seeds", type=int, default=1000)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as workdir:
        for r in [int(s) for s in args.sizes.split(",")]:
            report, wall, rss = run_once(args.binary, r, args.seeds, workdir)
            t = report["timings_s"]
            # Every output together, wall (the core files are written concurrently).
            writes = t.get("outputs", sum(v for k, v in t.items() if k.startswith("write:")))
            rows.append([str(r), f"{report['mesh']['tets']:,}", f"{report['fascicles']['seeded']:,}"]
                        + [f"{t.get(s, 0.0):.2f}" for s in STAGES]
                        + [f"{writes:.2f}", f"{wall:.2f}", f"{rss:.0f}"])
    head = ["resolution", "tets", "fascicles"] + [f"{s} s" for s in STAGES] + ["outputs s", "total s", "peak MiB"]
    print(f"biceps phantom, `fascicle run`, {time.strftime('%Y-%m-%d')}; machine: {machine()}\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
