#!/usr/bin/env bash
# The Python package end to end, as a user gets it: a fresh virtual environment,
# `pip install ./crates/corral-py` (maturin comes from PyPI as the build backend and builds
# the crates in release), then the pytest suite with NumPy and Gymnasium installed
# (Gymnasium's environment checker runs on corral.Env). The tests that compare with the
# CLI use $CORRAL_BIN (default: target/debug/corral, which `cargo test` builds).
# crates/corral-py is its own Cargo workspace: formatting and clippy are checked here.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
cargo fmt --manifest-path crates/corral-py/Cargo.toml -- --check
cargo clippy --manifest-path crates/corral-py/Cargo.toml --all-targets --locked -- -D warnings
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m venv "$tmp/venv"
py="$tmp/venv/bin/python"
"$py" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$py" -m pip install --quiet --disable-pip-version-check "./crates/corral-py[gym,test]"
# the example script plans and plots (matplotlib, Agg backend): run it too
"$py" -m pip install --quiet --disable-pip-version-check matplotlib
(cd "$tmp" && "$py" "$OLDPWD/examples/python/plan_and_plot.py" test/sort-4 0 && test -s plan_and_plot.png)
if [ -z "${CORRAL_BIN:-}" ] && [ -x target/debug/corral ]; then
    export CORRAL_BIN="$PWD/target/debug/corral"
fi
"$py" -m pytest -q -p no:cacheprovider crates/corral-py/tests
