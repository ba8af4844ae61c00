#!/usr/bin/env python3
"""Side by side with the paper's pipeline, and 250,000 fascicles: two benchmarks of issue 15.

1. `anchor`: the paper's Gmsh + GetDP chain (../shared/anchor/pipeline.py, in the venv its
   setup.sh makes) on biceps-anchor.stl, then `fascicle run` on the same surface with
   `--origin top --insertion bottom`, the smallest `--resolution` that meshes at least as many
   tets, and as many fascicles as the pipeline traced; back to back, wall time and peak memory
   of each.
2. `250k`: `fascicle run --phantom biceps` for a field, then
   `fascicle trace field.vtu --seeds 250000 -o f.vtp`: wall time, peak memory, file size and the
   trace's own steps.

Prints markdown tables. Usage (from the repo root, after `cargo build --release -p fascicle-cli`):

    python3 benches/side_by_side.py [--only anchor|250k] [--pairs N] [--venv target/anchor-venv]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ANCHOR = os.path.normpath(os.path.join(ROOT, "..", "shared", "anchor"))
PIPELINE_ARGS = ["--nx", "100", "--ny", "100", "--refine", "1", "--steps", "300",
                 "--dt", "41666.667"]


def timed(cmd, **kwargs):
    """Runs `cmd`; returns (wall seconds, peak RSS MiB, stdout)."""
    start = time.monotonic()
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, **kwargs)
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.monotonic() - start
    if status != 0:
        sys.exit(f"{' '.join(cmd)} failed with status {status}")
    return wall, usage.ru_maxrss / 1024.0, out.decode()


def tets_at(binary, surface, resolution, workdir):
    out = os.path.join(workdir, f"mesh-{resolution}.msh")
    _, _, text = timed([binary, "-q", "--force", "--json", "mesh", surface, "--resolution",
                        str(resolution), "-o", out])
    return json.loads(text)["tets"]


def smallest_resolution(binary, surface, tets, workdir):
    """The smallest --resolution whose mesh has at least `tets` tets: steps of 4 up from 40,
    then back one at a time while the count stays at or above it."""
    resolution = 40
    while tets_at(binary, surface, resolution, workdir) < tets:
        resolution += 4
    while resolution > 40 and tets_at(binary, surface, resolution - 1, workdir) >= tets:
        resolution -= 1
    return resolution


def anchor(binary, venv, workdir, pairs=1):
    """`pairs` back-to-back pairs (pipeline, then fascicle); a row per pair and the ratio of the
    median wall times, as this machine's speed drifts by a third within a day."""
    python = os.path.join(venv, "bin", "python")
    if not os.path.exists(python):
        print(f"anchor: skipped ({python} missing: bash ../shared/anchor/setup.sh {venv})\n")
        return
    surface = os.path.join(ANCHOR, "biceps-anchor.stl")
    run_dir = os.path.join(workdir, "anchor-run")
    resolution = None
    rows = []
    for _ in range(pairs):
        p_wall, p_rss, _ = timed([python, os.path.join(ANCHOR, "pipeline.py"), surface]
                                 + PIPELINE_ARGS + ["--out", run_dir], stderr=subprocess.DEVNULL)
        with open(os.path.join(run_dir, "timings.json")) as f:
            info = json.load(f)
        tets, seeds = info["tets"], info["inside_seeds"]
        if resolution is None:
            resolution = smallest_resolution(binary, surface, tets, workdir)
        out = os.path.join(workdir, "fascicle-run")
        f_wall, f_rss, _ = timed([binary, "-q", "--force", "run", surface, "--origin", "top",
                                  "--insertion", "bottom", "--resolution", str(resolution),
                                  "--seeds", str(seeds), "-o", out])
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        rows.append((tets, seeds, p_wall, p_rss, report, f_wall, f_rss, info))
    print(f"biceps-anchor.stl, {time.strftime('%Y-%m-%d')}, back to back\n")
    print("| pair | chain | tets | fascicles | wall s | peak MiB |")
    print("|---|---|---|---|---|---|")
    for k, (tets, seeds, p_wall, p_rss, report, f_wall, f_rss, _) in enumerate(rows, 1):
        print(f"| {k} | Gmsh + GetDP pipeline | {tets:,} | {seeds:,} | {p_wall:.1f} | "
              f"{p_rss:.0f} |")
        print(f"| {k} | fascicle run --resolution {resolution} | {report['mesh']['tets']:,} | "
              f"{report['fascicles']['seeded']:,} | {f_wall:.2f} | {f_rss:.0f} |")
    p_median = statistics.median(r[2] for r in rows)
    f_median = statistics.median(r[5] for r in rows)
    ratios = ", ".join(f"{r[2] / r[5]:.1f}" for r in rows)
    print(f"\nfascicle is {p_median / f_median:.1f} times faster (medians {p_median:.1f} s and "
          f"{f_median:.2f} s; per pair {ratios}; last pipeline's seconds: "
          f"{json.dumps(rows[-1][7].get('seconds', {}))})\n")


def many(binary, workdir, seeds=250000):
    field_run = os.path.join(workdir, "biceps")
    timed([binary, "-q", "--force", "run", "--phantom", "biceps", "--outputs", "field.vtu",
           "-o", field_run])
    out = os.path.join(workdir, "f.vtp")
    wall, rss, text = timed([binary, "--json", "--force", "trace",
                             os.path.join(field_run, "field.vtu"), "--seeds", str(seeds),
                             "--tendon", "off", "-o", out])
    summary = json.loads(text)
    steps = ", ".join(f"{k} {v:.2f}" for k, v in summary["timings_s"].items())
    print(f"{seeds:,} fascicles on the biceps phantom's field, {time.strftime('%Y-%m-%d')}\n")
    print("| fascicles | reached insertion | wall s | peak MiB | file MB | steps (s) |")
    print("|---|---|---|---|---|---|")
    print(f"| {summary['seeded']:,} | {summary['reached_insertion']:,} | {wall:.2f} | {rss:.0f} "
          f"| {os.path.getsize(out) / 1e6:.0f} | {steps} |\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "fascicle"))
    parser.add_argument("--venv", default=os.path.join(ROOT, "target", "anchor-venv"))
    parser.add_argument("--only", choices=["anchor", "250k"])
    parser.add_argument("--pairs", type=int, default=1,
                        help="back-to-back pairs of the side-by-side run (medians compared)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as workdir:
        if args.only in (None, "anchor"):
            anchor(args.binary, args.venv, workdir, max(args.pairs, 1))
        if args.only in (None, "250k"):
            many(args.binary, workdir)


if __name__ == "__main__":
    main()
