#!/usr/bin/env python3
"""Do two builds of fascicle write the same files? The check behind structural changes.

Runs `fascicle run` with default options on every phantom and on the real surfaces of
../shared/data (those present), plus a few option sets that reach the other writers (binary
MSH, compressed f64 VTP, the printing set), and records a SHA-256 of every output file.
report.json is compared without what changes from run to run: `timings_s`, the command line
(`input.command_line`) and every key that holds measured seconds.

Record with one build, then check another against it:

    python3 benches/same_outputs.py --bin /tmp/old/fascicle --record /tmp/base.json
    python3 benches/same_outputs.py --bin target/release/fascicle --check /tmp/base.json

`--check` prints every file that differs (with the first differing JSON key for report.json)
and exits 1 if any does. `--only NAME` (repeatable) limits the cases; `--keep DIR` keeps the
run folders.
"""
import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "data"))

PHANTOMS = ["cylinder", "spindle", "lbend", "biceps", "biceps-whole", "bipennate", "fan"]
SURFACES = ["biceps-cut.stl", "triceps-cut.stl", "triceps-raw.stl", "dti/MG.stl"]
EXTRA = {
    "cylinder-writers": ["--phantom", "cylinder", "--binary", "--precision", "f64",
                         "--compress", "--pos-volume", "--print"],
    "biceps-flux": ["--phantom", "biceps", "--bc", "flux", "--seeding", "area",
                    "--seeds", "400"],
    "spindle-refine": ["--phantom", "spindle", "--grading", "off", "--refine", "1",
                       "--seeds", "300"],
}


def cases():
    out = {f"phantom-{name}": ["--phantom", name] for name in PHANTOMS}
    for rel in SURFACES:
        path = os.path.join(DATA, rel)
        if os.path.exists(path):
            out[os.path.basename(rel)] = [path]
        else:
            print(f"skipping {rel}: {path} is missing", file=sys.stderr)
    out.update(EXTRA)
    return out


def stable_report(path):
    """report.json without what differs between two runs of the same build."""
    with open(path) as f:
        report = json.load(f)
    report.pop("timings_s", None)
    report.get("input", {}).pop("command_line", None)
    return without_seconds(report)


def without_seconds(value):
    """`value` without the keys that hold measured times (`read_seconds`, `phase_seconds`)."""
    if isinstance(value, dict):
        return {k: without_seconds(v) for k, v in value.items() if "seconds" not in k and k != "timings_s"}
    if isinstance(value, list):
        return [without_seconds(v) for v in value]
    return value


def digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def record_run(binary, args, folder):
    cmd = [binary, "-q", "run", *args, "-o", folder, "--force"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": done.stderr.strip()}
    files = {}
    for root, _, names in os.walk(folder):
        for name in sorted(names):
            full = os.path.join(root, name)
            rel = os.path.relpath(full, folder)
            files[rel] = digest(full)
    files["report.json"] = stable_report(os.path.join(folder, "report.json"))
    return files


def first_difference(a, b, prefix=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                return f"{prefix}{key} (only in {'new' if key in b else 'old'})"
            d = first_difference(a[key], b[key], f"{prefix}{key}.")
            if d:
                return d
        return None
    return None if a == b else f"{prefix.rstrip('.')}: {json.dumps(a)[:80]} -> {json.dumps(b)[:80]}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", default=os.path.join(HERE, "..", "target", "release", "fascicle"))
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--record", metavar="JSON")
    group.add_argument("--check", metavar="JSON")
    parser.add_argument("--only", action="append", default=[])
    parser.add_argument("--keep", metavar="DIR")
    opts = parser.parse_args()

    chosen = {k: v for k, v in cases().items() if not opts.only or k in opts.only}
    base = tempfile.mkdtemp(prefix="same-outputs-") if not opts.keep else opts.keep
    results = {}
    for name, args in chosen.items():
        results[name] = record_run(opts.bin, args, os.path.join(base, name))
        print(f"{name}: {len(results[name])} files", file=sys.stderr)
    if not opts.keep:
        shutil.rmtree(base, ignore_errors=True)

    if opts.record:
        with open(opts.record, "w") as f:
            json.dump(results, f, indent=1, sort_keys=True)
        return 0
    with open(opts.check) as f:
        expected = json.load(f)
    differ = 0
    for name, files in results.items():
        old = expected.get(name)
        if old is None:
            print(f"{name}: not in {opts.check}")
            continue
        for rel in sorted(set(old) | set(files)):
            a, b = old.get(rel), files.get(rel)
            if a == b:
                continue
            differ += 1
            if isinstance(a, dict) and isinstance(b, dict):
                print(f"{name}/{rel}: {first_difference(a, b)}")
            else:
                print(f"{name}/{rel}: {'missing' if b is None else 'new' if a is None else 'differs'}")
    print(f"{differ} files differ in {len(results)} cases" if differ else
          f"all files identical in {len(results)} cases")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
