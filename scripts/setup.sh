#!/usr/bin/env bash
# Installs what a bare Debian (or Ubuntu) machine with only Rust and Python lacks for funnelgen,
# idempotently: only what is missing, with one `apt-get update` and only when something is.
#
#   C toolchain   build-essential, when there is no `cc` (Rust links with it; build scripts
#                 compile C)
#   OpenBLAS      libopenblas-dev and pkg-config: Clarabel's SDP support needs LAPACK, which
#                 crates/funnel-blas finds with pkg-config and links (the shared library, so
#                 libgfortran comes as its dependency and no Fortran compiler is needed)
#   test tooling  (test.sh only; demo.sh sets FUNNELGEN_SKIP_VENV=1) rustfmt and clippy
#                 through rustup if they are missing, python3-venv when Python has no
#                 `ensurepip`, and a venv in .venv with maturin and patchelf (which build the
#                 wheel) and pytest, numpy and mcap for working on the package in place
#                 (`maturin develop`); the wheel itself is tested in a venv of its own
#
# Sourced by demo.sh and test.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
test_tooling=1
[ "${FUNNELGEN_SKIP_VENV:-0}" = "1" ] && test_tooling=0

deb_installed() {
  command -v dpkg-query >/dev/null 2>&1 &&
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"
}

need_apt=()
command -v cc >/dev/null 2>&1 || need_apt+=(build-essential)
deb_installed libopenblas-dev || need_apt+=(libopenblas-dev)
command -v pkg-config >/dev/null 2>&1 || need_apt+=(pkg-config)
if [ "$test_tooling" = "1" ] && [ ! -x "$root/.venv/bin/python" ] && ! python3 -c "import ensurepip" 2>/dev/null; then
  need_apt+=(python3-venv)
fi

if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${need_apt[*]}"
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "setup: no apt-get here; install the equivalents of: ${need_apt[*]}" >&2
    exit 1
  fi
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
      echo "setup: not root and no sudo; as root run: apt-get install ${need_apt[*]}" >&2
      exit 1
    fi
    sudo_cmd=(sudo)
  fi
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

if [ "$test_tooling" = "1" ]; then
  for pair in fmt:rustfmt clippy:clippy; do
    subcommand="${pair%%:*}"
    component="${pair#*:}"
    if ! cargo "$subcommand" --version >/dev/null 2>&1; then
      if ! command -v rustup >/dev/null 2>&1; then
        echo "setup: \`cargo $subcommand\` is missing and there is no rustup to add $component" >&2
        exit 1
      fi
      echo "setup: adding the Rust component $component"
      rustup component add "$component"
    fi
  done

  # A venv made while ensurepip was missing has a python but no pip: make it again.
  if [ ! -x "$root/.venv/bin/python" ] || ! "$root/.venv/bin/python" -m pip --version >/dev/null 2>&1; then
    echo "setup: creating Python venv in .venv"
    python3 -m venv --clear "$root/.venv"
  fi
  # patchelf: maturin copies OpenBLAS and libgfortran into the wheel (a manylinux wheel that
  # needs nothing from the system) and rewrites the extension's rpath with it.
  if ! "$root/.venv/bin/python" -c "import maturin, pytest, numpy, mcap, mcap_protobuf" 2>/dev/null \
    || [ ! -x "$root/.venv/bin/patchelf" ]; then
    echo "setup: installing maturin (with patchelf), pytest, numpy, mcap (with protobuf decoding) into .venv"
    "$root/.venv/bin/python" -m pip install -q --disable-pip-version-check \
      "maturin[patchelf]>=1.5,<2" pytest numpy mcap mcap-protobuf-support
  fi
fi
