#!/usr/bin/env bash
# Installs what a fresh machine lacks for funnelgen, idempotently: Debian's OpenBLAS and
# gfortran runtime (Clarabel's SDP support needs LAPACK, DESIGN §8), pkg-config, and a Python
# venv (.venv) with maturin and pytest. Sourced by demo.sh and test.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

need_apt=()
for pkg in libopenblas-dev libgfortran-12-dev pkg-config; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${need_apt[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

if [ "${FUNNELGEN_SKIP_VENV:-0}" != "1" ]; then
  if [ ! -x "$root/.venv/bin/python" ]; then
    echo "setup: creating Python venv in .venv"
    python3 -m venv "$root/.venv"
  fi
  if ! "$root/.venv/bin/python" -c "import maturin, pytest, numpy, mcap, mcap_protobuf" 2>/dev/null; then
    echo "setup: installing maturin, pytest, numpy, mcap (with protobuf decoding) into .venv"
    "$root/.venv/bin/pip" install -q --disable-pip-version-check "maturin>=1.5,<2" pytest numpy mcap mcap-protobuf-support
  fi
fi
