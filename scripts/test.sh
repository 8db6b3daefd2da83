#!/usr/bin/env bash
# The whole test suite: formatting (cargo fmt --check, rustfmt.toml), Rust (unit, integration,
# doc tests), clippy, the Python package built by maturin, and pytest. Heavy numerical code runs
# optimised (see the test profile).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/setup.sh"
cd "$root"

echo "== cargo fmt --check"
cargo fmt --all --check

echo "== cargo test (workspace)"
cargo test --workspace --exclude funnel-py

echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings

echo "== Python package (maturin develop) and pytest"
# shellcheck disable=SC1091
source "$root/.venv/bin/activate"
# The dev profile reuses the optimised dependencies `cargo test` just built (see the profile
# settings in Cargo.toml) instead of compiling everything again in release mode.
(cd crates/funnel-py && maturin develop -q)
set +e
python -m pytest -q tests/python
rc=$?
set -e
if [ $rc -eq 5 ]; then
  echo "pytest collected no tests: the Python suite must not be empty" >&2
  exit 1
fi
exit $rc
