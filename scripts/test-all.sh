#!/usr/bin/env bash
# Every test of the repository, on a fresh machine with only Rust and Python >= 3.11 (with its venv module)
# installed (the pinned test tools, numpy 2.4 and pandas 3.1 among them, need 3.11; the wheel itself runs on 3.9):
#   1. a virtualenv (target/venv) with the pinned tools of crates/wristpass-py/requirements-test.txt, from PyPI;
#   2. cargo test --workspace --locked;
#   3. the Python package: a wheel built by maturin and installed in the virtualenv;
#   4. its pytest suite (python/tests), which compares it with the CLI built in step 2.
# Exits non-zero if any step fails, including a pytest run that collects no test (pytest's exit code 5).
#
# Environment: PYTHON (default python3) creates the virtualenv; WRISTPASS_VENV (default target/venv);
# CARGO_TARGET_DIR is honoured.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
VENV=${WRISTPASS_VENV:-target/venv}
TARGET=${CARGO_TARGET_DIR:-target}

echo "== python tools ($VENV)"
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    echo "error: PYTHON=$PYTHON is $("$PYTHON" --version 2>&1); the pinned test tools need Python >= 3.11 (set PYTHON)" >&2
    exit 2
fi
if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    echo "error: the virtualenv $VENV has $("$VENV/bin/python" --version 2>&1); remove it to recreate it with PYTHON" >&2
    exit 2
fi
VENV="$(cd "$VENV" && pwd)"
"$VENV/bin/python" -m pip install --disable-pip-version-check --quiet -r crates/wristpass-py/requirements-test.txt

echo "== cargo test"
cargo test --workspace --locked

echo "== wheel (maturin)"
rm -rf target/wheels
"$VENV/bin/maturin" build --release --locked --manifest-path crates/wristpass-py/Cargo.toml --out target/wheels
"$VENV/bin/python" -m pip install --disable-pip-version-check --quiet --force-reinstall --no-deps target/wheels/wristpass-*.whl

echo "== pytest"
# The tests import the installed wheel (not the source tree) and compare with the CLI of `cargo test`.
export WRISTPASS_CLI="$(cd "$TARGET" && pwd)/debug/wristpass"
status=0
(cd crates/wristpass-py/python/tests && "$VENV/bin/python" -m pytest -q -p no:cacheprovider .) || status=$?
if [ "$status" -eq 5 ]; then
    echo "pytest collected no test: failing" >&2
    exit 1
fi
exit "$status"
