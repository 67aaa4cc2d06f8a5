#!/usr/bin/env bash
# Sets up (scripts/setup.sh) and runs the whole test suite: every ctest test (unit, golden,
# property, CLI, Python configparser, install-from-a-copy), then the SLURM cluster test
# (scripts/slurm_test.sh; it prints SKIPPED where slurm-wlm/munge cannot be installed).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"
bash scripts/slurm_test.sh build/revreplay
