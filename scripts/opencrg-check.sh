#!/usr/bin/env bash
# The project's OpenCRG export (LRFI and KRBI) against the ASAM reference library through its
# Python binding, pycrg, installed with pip. Under CI (`CI=true`) a missing python3 or a pycrg
# that cannot be installed fails the check; elsewhere it says it skipped (the recorded heights of
# terrain/tests/data/opencrg keep the reader's check in the tests).
set -euo pipefail
cd "$(dirname "$0")/.."
unavailable() {
    if [ "${CI:-}" = true ]; then
        echo "opencrg check: FAILED: $1 (CI=true: the check must run)" >&2
        exit 1
    fi
    echo "opencrg check: skipped ($1)"
    exit 0
}
command -v python3 >/dev/null || unavailable "no python3"
if ! python3 -c "import pycrg" 2>/dev/null; then
    python3 -m pip install --quiet pycrg >/dev/null 2>&1 || unavailable "pip could not install pycrg"
    python3 -c "import pycrg" 2>/dev/null || unavailable "pycrg installed but does not import"
fi
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
for out in a.csv a.crg b.crg; do
    fmt=lrfi; [ "$out" = b.crg ] && fmt=krbi
    cargo run --release -q -- terrain --class D --length-m 500 --dx-m 0.05 --seed 11 \
        --crg-format "$fmt" --out "$d/$out" >/dev/null
done
python3 scripts/opencrg-check.py "$d/a.csv" "$d/a.crg" "$d/b.crg"
