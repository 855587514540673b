#!/usr/bin/env bash
# The README's main job: installs, builds, and runs the end-to-end demo on the bundled datasets, writing
# tables and the paper's figures to out/ (or the directory given as $1).
# At this stage: the Boyer 2011, Morris & Boulay 1999 and Einstein correlations, tabulated and plotted.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
bin=build/release
mkdir -p "$out/correlations"
"$bin/rheology/rheology-correlations" --out "$out/correlations"
# Debian's matplotlib is installed for the system interpreter (not a pyenv one that may come first on PATH).
/usr/bin/python3 scripts/plot_correlations.py "$out/correlations"
echo "demo: results in $out/"
