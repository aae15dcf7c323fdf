#!/usr/bin/env bash
# Builds the Python package `lense` (std-adapter/python) into a venv and runs its pytest
# suite, then proves the suite can fail: with LENSE_PY_FAIL_CHECK=1 one test expects wrong
# labels and must fail. Exits non-zero when anything goes wrong.
#
# Needs python3 with venv (Debian: python3-venv) and the packages maturin, pytest, numpy and
# scikit-learn from PyPI (installed into the venv). The venv is $LENSE_PY_VENV, default
# .cache/pyvenv at the repository's root; cargo builds into $CARGO_TARGET_DIR if set.
# The tests read the restaurant dataset under $LENSE_SHARED (default ../shared).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="${LENSE_PY_VENV:-$ROOT/.cache/pyvenv}"
export LENSE_SHARED="${LENSE_SHARED:-$ROOT/../shared}"

if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.5,<2" pytest numpy scikit-learn

# maturin installs into the venv it finds in VIRTUAL_ENV; pyo3 builds for that Python.
export VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" PYO3_PYTHON="$VENV/bin/python"
start=$(date +%s)
(cd "$HERE" && maturin develop --release --quiet)
echo "lense python package built and installed in $(( $(date +%s) - start )) s"

# The suite compares its answers with the command line's when a lense binary is at hand.
if [ -z "${LENSE_BIN:-}" ]; then
  for candidate in "${CARGO_TARGET_DIR:-$ROOT/target}/debug/lense" "$ROOT/target/debug/lense"; do
    if [ -x "$candidate" ]; then export LENSE_BIN="$candidate"; break; fi
  done
fi
echo "lense binary for the comparison test: ${LENSE_BIN:-none (that test is skipped)}"

cd "$HERE"
python -m pytest -q -rs tests
echo "failing-check proof: with LENSE_PY_FAIL_CHECK=1 the recognition test must fail"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if LENSE_PY_FAIL_CHECK=1 python -m pytest -q tests -k held_out_views >"$log" 2>&1; then
  cat "$log"
  echo "FAIL: the suite passed although a test expected wrong labels" >&2
  exit 1
fi
grep -q "held-out views recognised" "$log" || {
  cat "$log"
  echo "FAIL: the failing check failed for another reason than the wrong labels" >&2
  exit 1
}
echo "ok: the failing check failed as it must"
