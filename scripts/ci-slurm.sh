#!/usr/bin/env bash
# CI: start a one-node Slurm cluster (scripts/slurm-up.sh; apt as root, or through sudo) and run
# the farm's Slurm end-to-end test, which must then run rather than skip.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
if [ "$(id -u)" -eq 0 ]; then
  scripts/slurm-up.sh
elif command -v sudo >/dev/null 2>&1; then
  sudo scripts/slurm-up.sh
else
  echo "ci-slurm: needs root or sudo to install and start Slurm" >&2
  exit 1
fi
BRUME_REQUIRE_SLURM=1 cargo test --release --test farm_slurm -- --nocapture
echo "ci-slurm: $(($(date +%s) - start)) s"
