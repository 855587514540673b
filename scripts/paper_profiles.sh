#!/usr/bin/env bash
# dns-profiles over the averaging window of each run of a chain written by scripts/paper_runs.sh (tab:bed_runs:
# Re17 [16, 47.2], Re33 [44, 52.15], Re8 [77, 92.05] t_base), with four time blocks, and the bundle of
# datasets/dns/: per run the Profile (h5, csv, json), its blocks (h5), the run's series, its resolved scene, its
# log and wall time, and the window as a reduced run (reduced/: dns-profiles --reduced-run, the fluid as its
# plane averages, deflated, without /contacts: bundle_snapshots.py), which dns-profiles reads to the same
# Profile but for the branch-vector columns.
#
#   scripts/paper_profiles.sh CHAIN_DIR BUNDLE_DIR [--runs "Re17 Re33 Re8 Re8_140"] [--blocks N] [--plots]
#                             [--keep-contacts] [--no-reduced]
# (--no-reduced: the profiles only, without the window's reduced snapshots; Re8_140: [100, 140] t_base.)
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=${RHEOBED_BIN:-$src/build/release}
chain=${1:?usage: paper_profiles.sh CHAIN_DIR BUNDLE_DIR [--runs LIST] [--blocks N] [--plots] [--keep-contacts] [--no-reduced]}
bundle=${2:?usage: paper_profiles.sh CHAIN_DIR BUNDLE_DIR [--runs LIST] [--blocks N] [--plots] [--keep-contacts] [--no-reduced]}
shift 2
runs="Re17 Re33 Re8" blocks=4 plots=0 keep_contacts=0 reduced=1
while (($#)); do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --blocks) blocks=$2; shift 2 ;;
    --plots) plots=1; shift ;;
    --keep-contacts) keep_contacts=1; shift ;;
    --no-reduced) reduced=0; shift ;;
    *) echo "paper_profiles.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
t_base=$(sed -n 's/.*t_base = \([0-9.eE+-]*\) s.*/\1/p' "$chain/t_base.txt")
[[ -n $t_base ]] || { echo "paper_profiles.sh: no t_base in $chain/t_base.txt" >&2; exit 2; }
declare -A avg0=([Re17]=16 [Re33]=44 [Re8]=77 [Re8_140]=100) avg1=([Re17]=47.2 [Re33]=52.15 [Re8]=92.05 [Re8_140]=140)
mkdir -p "$bundle"
cp "$chain/t_base.txt" "$bundle/"
for run in $runs; do
  dir=$chain/$run out=$bundle/$run
  [[ -d $dir/snapshots ]] || { echo "paper_profiles.sh: $dir has no snapshots (has the run finished?)" >&2; exit 2; }
  mkdir -p "$out"
  # The window in seconds; 1e-9 s of slack so that snapshots on its edges are inside.
  t0=$(awk -v a="${avg0[$run]}" -v b="$t_base" 'BEGIN { printf "%.9g", a * b - 1e-9 }')
  t1=$(awk -v a="${avg1[$run]}" -v b="$t_base" 'BEGIN { printf "%.9g", a * b + 1e-9 }')
  plot_args=()
  ((plots)) && plot_args=(--plots "$out/plots")
  reduced_args=()
  # With --no-reduced a reduced run already in the bundle stays (reference_runs_fits.sh reads it).
  ((reduced)) && rm -rf "$out/reduced" && reduced_args=(--reduced-run "$out/reduced")
  "$bin/dns/analysis/dns-profiles" "$dir" --from "$t0" --to "$t1" --blocks "$blocks" --out "$out/profile.h5" \
    --csv "$out/profile.csv" --summary "$out/profile.json" "${reduced_args[@]}" "${plot_args[@]}"
  # The bundle's reduced snapshots: deflated, without /contacts unless --keep-contacts (bundle_snapshots.py).
  keep=()
  ((keep_contacts)) && keep=(--keep-contacts)
  ((reduced)) && /usr/bin/python3 "$src/scripts/bundle_snapshots.py" "${keep[@]}" "$out"/reduced/snapshots/snap_*.h5
  # The blocks are bundled as .h5 only: their CSVs are copies that fit-rheology does not read (each ~150 kB;
  # removed from the bundles on 2026-12-25 to keep datasets/dns/ under its 50 MB). The window's CSV stays.
  rm -f "$out"/profile.block_*.csv
  cp "$dir/scene.toml" "$dir/series.h5" "$dir/run.log" "$dir/wall.txt" "$out/"
  echo "paper_profiles.sh: $run window [$t0, $t1] s -> $out"
done
