#!/usr/bin/env bash
# The README's test command: installs the Debian packages, configures, builds and runs the default test
# suite (labels unit and mpi; the slow `validation` label is excluded: run it with
#   ctest --preset validation).
# Usage: scripts/test.sh [release|debug]   (debug = AddressSanitizer + UndefinedBehaviorSanitizer)
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
scripts/install-deps.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # CI runs as root
cmake --preset "$preset"
cmake --build --preset "$preset" -j "$(nproc)"
ctest --preset "$preset" -j "$(nproc)"
