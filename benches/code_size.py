#!/usr/bin/env python3
"""The size limits of the code: no Rust file over 900 lines before its `#[cfg(test)]` module,
no function over 120 lines (test files and test modules apart).

A function is measured from its `fn` line to the closing brace at the same indentation, so a
function's length includes its doc-free signature, body and nested closures. Prints the
longest files and functions and exits 1 when a limit is broken:

    python3 benches/code_size.py            # check (CI runs this)
    python3 benches/code_size.py --top 20   # the 20 longest of each
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
MAX_FILE = 900
MAX_FN = 120
FN = re.compile(r"^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)")


def code_lines(path):
    """The lines of `path` before its `#[cfg(test)]` module (all of them without one)."""
    lines = path.read_text().split("\n")
    for i, line in enumerate(lines):
        if line.strip() == "#[cfg(test)]":
            return lines[:i]
    return lines


def functions(path, lines):
    for i, line in enumerate(lines):
        m = FN.match(line)
        if not m or line.rstrip().endswith(";"):
            continue
        indent = m.group(1)
        for j in range(i + 1, len(lines)):
            if lines[j] == indent + "}":
                yield (j - i + 1, f"{path}:{i + 1}", m.group(7))
                break


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--top", type=int, default=5)
    args = ap.parse_args()
    files, fns = [], []
    for path in sorted((ROOT / "crates").rglob("*.rs")):
        rel = path.relative_to(ROOT)
        if "target" in rel.parts:
            continue
        lines = code_lines(path)
        tests = path.name == "tests.rs" or "tests" in rel.parts or "benches" in rel.parts
        if not tests:
            files.append((len(lines), str(rel)))
            fns.extend(functions(rel, lines))
    files.sort(reverse=True)
    fns.sort(reverse=True)
    print(f"longest files (limit {MAX_FILE} lines before the tests):")
    for n, f in files[: args.top]:
        print(f"  {n:5}  {f}")
    print(f"longest functions (limit {MAX_FN} lines):")
    for n, where, name in fns[: args.top]:
        print(f"  {n:5}  {name}  {where}")
    bad = [f for f in files if f[0] > MAX_FILE] + [f for f in fns if f[0] > MAX_FN]
    for b in bad:
        print("over the limit:", *b, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
