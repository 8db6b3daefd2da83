#!/usr/bin/env bash
# The whole test suite: no file-import cycles (scripts/import_cycles.py), formatting (cargo fmt
# --check, rustfmt.toml), Rust (unit, integration, doc tests), clippy, the API documentation
# built with warnings as errors, the Python package built by maturin, and pytest.
#
# Rust builds in the `ci` profile (Cargo.toml), tests and clippy alike: the release build with
# overflow checks and debug assertions in the workspace's own crates. The heavy numerical tests
# run optimised, they test the code as it ships (plus the checks), and clippy reuses the test
# build's build scripts and proc macros. The test profile would take about twice as long on the
# 2-core machine; the checks cost no build time and a little of the tests' run time
# (docs/BENCHMARKS.md, "Choices made by measurement", has the numbers).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/setup.sh"
cd "$root"

echo "== file-import cycles (scripts/import_cycles.py)"
python3 scripts/import_cycles.py

echo "== cargo fmt --check"
cargo fmt --all --check

echo "== cargo test (workspace)"
# deep_input.rs holds the build to its overflow checks when this is set.
FUNNELGEN_EXPECT_OVERFLOW_CHECKS=1 cargo test --profile ci --workspace --exclude funnel-py

echo "== cargo clippy"
cargo clippy --profile ci --workspace --all-targets -- -D warnings

echo "== cargo doc (warnings are errors: broken or private links, missing docs)"
RUSTDOCFLAGS="-D warnings" cargo doc --profile ci --no-deps --workspace

echo "== Python: the release wheel, installed into a fresh venv, and pytest against that install"
# The package is tested the way a user gets it: `maturin build --release` makes the abi3 wheel
# (one wheel for every CPython >= 3.9), a venv made afresh installs it with its extras, and
# pytest imports funnelgen from that venv's site-packages, not from the source tree.
wheels="$root/target/wheels"
rm -f "$wheels"/funnelgen-*.whl
# .venv/bin on PATH: maturin runs the patchelf installed beside it.
PATH="$root/.venv/bin:$PATH" maturin build --release --quiet --manifest-path crates/funnel-py/Cargo.toml --out "$wheels"
wheel="$(ls "$wheels"/funnelgen-*-abi3-*.whl)"
echo "built $(basename "$wheel")"
fresh="$root/target/wheel-venv"
python3 -m venv --clear "$fresh"
"$fresh/bin/python" -m pip install -q --disable-pip-version-check "$wheel[plot,dask]" -r tests/python/requirements.txt
set +e
# The comparisons with the command line run the binary `cargo test` built above.
FUNNEL_BIN="$root/target/ci/funnel" FUNNELGEN_TEST_INSTALLED=1 "$fresh/bin/python" -m pytest -q tests/python
rc=$?
set -e
if [ $rc -eq 5 ]; then
  echo "pytest collected no tests: the Python suite must not be empty" >&2
  exit 1
fi
exit $rc
