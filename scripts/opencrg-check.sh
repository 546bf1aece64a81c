#!/usr/bin/env bash
# The project's OpenCRG export (LRFI and KRBI) against the ASAM reference library through its
# Python binding, pycrg. Installs pycrg with pip where Python is there; says it skipped otherwise
# (the recorded heights of terrain/tests/data/opencrg keep the reader's check in the tests).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v python3 >/dev/null; then
    echo "opencrg check: skipped (no python3)"
    exit 0
fi
if ! python3 -c "import pycrg" 2>/dev/null; then
    if ! python3 -m pip install --quiet pycrg >/dev/null 2>&1; then
        echo "opencrg check: skipped (pip could not install pycrg)"
        exit 0
    fi
fi
d=$(mktemp -d)
for out in a.csv a.crg b.crg; do
    fmt=lrfi; [ "$out" = b.crg ] && fmt=krbi
    cargo run --release -q -- terrain --class D --length-m 500 --dx-m 0.05 --seed 11 \
        --crg-format "$fmt" --out "$d/$out" >/dev/null
done
python3 scripts/opencrg-check.py "$d/a.csv" "$d/a.crg" "$d/b.crg"
