#!/usr/bin/env bash
# The README's main job: installs, builds, and runs the end-to-end demo on the bundled datasets, writing
# tables and the paper's figures to out/ (or the directory given as $1).
# Stages: (1) the Boyer 2011, Morris & Boulay 1999 and Einstein correlations, tabulated and plotted;
# (2) fit-rheology on the synthetic profiles of datasets/rheology (certified parameters in truth.json);
# (3) run-dns on a bundled scene.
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

data=datasets/rheology
"$bin/fits/fit-rheology" "$data/boyer_bed_a.h5" "$data/boyer_bed_b.h5" --out "$out/fits/boyer_beds.json" \
  --plots "$out/fits/boyer_beds"
"$bin/fits/fit-rheology" "$data/sqrtj_manufactured.h5" --out "$out/fits/sqrtj_manufactured.json" \
  --plots "$out/fits/sqrtj_manufactured"

# (3) the DNS fluid core: a laminar Poiseuille channel relaxing to its discrete steady state.
"$bin/dns/run-dns" datasets/scenes/poiseuille.toml --out "$out/dns/poiseuille" 2>/dev/null
echo "demo: results in $out/ (correlations/, fits/, dns/); certified values in $data/truth.json"
