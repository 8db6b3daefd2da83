#!/usr/bin/env bash
# The main job: install what is missing, build the `funnel` binary (release) and run the demo.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FUNNELGEN_SKIP_VENV=1 source "$root/scripts/setup.sh"
cd "$root"
cargo build --release --bin funnel
exec ./target/release/funnel demo "$@"
