#!/usr/bin/env bash
# The benchmark suite of `fascicle run` (see benches/run.py): a markdown table on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p fascicle-cli >&2
python3 benches/run.py "$@"
