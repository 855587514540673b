#!/usr/bin/env bash
# dns-profiles over the averaging window of each run of a chain written by scripts/paper_runs.sh (tab:bed_runs:
# Re17 [16, 47.2], Re33 [44, 52.15], Re8 [77, 92.05] t_base), with four time blocks, and the bundle of
# datasets/dns/: per run the Profile (h5, csv, json), its blocks, the run's series, its resolved scene, its
# log and wall time, and the window's first and last snapshots without the fluid fields (particles and
# contacts only).
#
#   scripts/paper_profiles.sh CHAIN_DIR BUNDLE_DIR [--runs "Re17 Re33 Re8"] [--blocks N] [--plots]
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=${RHEOBED_BIN:-$src/build/release}
chain=${1:?usage: paper_profiles.sh CHAIN_DIR BUNDLE_DIR [--runs LIST] [--blocks N] [--plots]}
bundle=${2:?usage: paper_profiles.sh CHAIN_DIR BUNDLE_DIR [--runs LIST] [--blocks N] [--plots]}
shift 2
runs="Re17 Re33 Re8" blocks=4 plots=0
while (($#)); do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --blocks) blocks=$2; shift 2 ;;
    --plots) plots=1; shift ;;
    *) echo "paper_profiles.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
t_base=$(sed -n 's/.*t_base = \([0-9.eE+-]*\) s.*/\1/p' "$chain/t_base.txt")
[[ -n $t_base ]] || { echo "paper_profiles.sh: no t_base in $chain/t_base.txt" >&2; exit 2; }
declare -A avg0=([Re17]=16 [Re33]=44 [Re8]=77) avg1=([Re17]=47.2 [Re33]=52.15 [Re8]=92.05)
mkdir -p "$bundle"
cp "$chain/t_base.txt" "$bundle/"
for run in $runs; do
  dir=$chain/$run out=$bundle/$run
  [[ -d $dir/snapshots ]] || { echo "paper_profiles.sh: $dir has no snapshots (has the run finished?)" >&2; exit 2; }
  mkdir -p "$out/snapshots"
  # The window in seconds; 1e-9 s of slack so that snapshots on its edges are inside.
  t0=$(awk -v a="${avg0[$run]}" -v b="$t_base" 'BEGIN { printf "%.9g", a * b - 1e-9 }')
  t1=$(awk -v a="${avg1[$run]}" -v b="$t_base" 'BEGIN { printf "%.9g", a * b + 1e-9 }')
  plot_args=()
  ((plots)) && plot_args=(--plots "$out/plots")
  "$bin/dns/analysis/dns-profiles" "$dir" --from "$t0" --to "$t1" --blocks "$blocks" --out "$out/profile.h5" \
    --csv "$out/profile.csv" --summary "$out/profile.json" "${plot_args[@]}"
  cp "$dir/scene.toml" "$dir/series.h5" "$dir/run.log" "$dir/wall.txt" "$out/"
  # The window's first and last snapshots, without the fluid (0.1 of the size).
  mapfile -t snaps < <(/usr/bin/python3 - "$dir/snapshots" "$t0" "$t1" <<'EOF'
import glob, sys, h5py
d, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
inside = []
for f in sorted(glob.glob(d + "/snap_*.h5")):
    with h5py.File(f, "r") as h:
        if t0 <= float(h.attrs["time_s"]) <= t1:
            inside.append(f)
print(inside[0]); print(inside[-1])
EOF
  )
  for s in "${snaps[@]}"; do
    /usr/bin/python3 - "$s" "$out/snapshots/$(basename "$s")" <<'EOF'
import sys, h5py
src, dst = sys.argv[1], sys.argv[2]
with h5py.File(src, "r") as a, h5py.File(dst + ".tmp", "w") as b:
    for k, v in a.attrs.items():
        b.attrs[k] = v
    for name in ("particles", "contacts"):
        if name in a:
            a.copy(name, b)
import os
os.replace(dst + ".tmp", dst)
EOF
  done
  echo "paper_profiles.sh: $run window [$t0, $t1] s -> $out"
done
