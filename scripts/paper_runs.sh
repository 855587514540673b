#!/usr/bin/env bash
# The paper's run chain (tab:bed_runs) on a [paper_run] scene: Re67 from the bed, then Re17 and Re33 as
# restarts of Re67's last checkpoint, and Re8 as a restart of Re17's, each with its forcing (paper_run.run)
# and its end time t_end t_base (the paper's, except Re33, which stops at the end of its averaging window
# 52.15 t_base instead of 58.8: the 6.65 t_base after it are never averaged). Steps follow the CFL number
# of the scene (the paper's 0.5). Snapshots with the fluid are written every SNAP steps inside each averaging
# window's run, for dns-profiles (scripts/paper_profiles.sh). Re8_140 (not the paper's) continues Re8 at
# Re8's force to 140 t_base (docs/reference-runs.md "A deeper bed").
#
#   scripts/paper_runs.sh --match Re|Sh --out DIR [--scene FILE] [--ranks N] [--runs "Re67 Re17 Re8 Re33 Re8_140"]
#                         [--snapshot-every N] [--set KEY=VALUE ...]
#
# Each run writes DIR/<run>/ (run-dns's outputs, a log and wall.txt with its wall time in seconds). A run
# whose DIR/<run>/checkpoint.h5 exists is skipped, so an interrupted chain continues where it stopped.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=${RHEOBED_BIN:-$src/build/release}
scene=$src/datasets/scenes/sheared_bed_paper_narrow.toml
match="" out="" ranks=2 runs="Re67 Re17 Re8 Re33" snap=50
sets=()
while (($#)); do
  case $1 in
    --match) match=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --scene) scene=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --snapshot-every) snap=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    *) echo "paper_runs.sh: unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
if [[ $match != Re && $match != Sh ]] || [[ -z $out ]]; then
  echo "paper_runs.sh: give --match Re or --match Sh, and --out DIR" >&2
  exit 2
fi
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# t_base [s] of the scene under this match, as run-dns reports it (its first progress line).
t_base=$(mpirun --oversubscribe -np 1 "$bin/dns/run-dns" "$scene" "${sets[@]}" --set paper_run.match="\"$match\"" \
  --set paper_run.run='"Re67"' --set time.max_steps=0 --out "$out/.t_base" 2>&1 |
  sed -n 's/.*t_base = \([0-9.eE+-]*\) s.*/\1/p' | head -1)
rm -rf "$out/.t_base"
[[ -n $t_base ]] || { echo "paper_runs.sh: run-dns did not report t_base for $scene" >&2; exit 1; }
echo "paper_runs.sh: match $match, t_base = $t_base s" | tee "$out/t_base.txt"
# Re8_140 is not the paper's: Re8 continued at Re8's force to 140 t_base (averaged over [100, 140]), for a
# bed whose base is still slowing down in the paper's window (docs/reference-runs.md "A deeper bed").
declare -A from=([Re67]="" [Re17]=Re67 [Re33]=Re67 [Re8]=Re17 [Re8_140]=Re8)
declare -A t_end=([Re67]=10 [Re17]=47.2 [Re33]=52.15 [Re8]=92.05 [Re8_140]=140)
for run in $runs; do
  dir=$out/$run
  if [[ -f $dir/checkpoint.h5 ]]; then echo "paper_runs.sh: $run done already ($dir)"; continue; fi
  [[ -n ${from[$run]+x} ]] || { echo "paper_runs.sh: unknown run '$run' (Re67 Re17 Re33 Re8 Re8_140)" >&2; exit 2; }
  row=${run%_140}  # the row of tab:bed_runs whose force the run takes
  restart=()
  if [[ -n ${from[$run]} ]]; then
    prev=$out/${from[$run]}/checkpoint.h5
    [[ -f $prev ]] || { echo "paper_runs.sh: $run continues ${from[$run]}, which has not run ($prev)" >&2; exit 2; }
    restart=(--restart "$prev" --accept-scene-changes)
  fi
  end=$(awk -v a="${t_end[$run]}" -v b="$t_base" 'BEGIN { printf "%.9g", a * b }')
  every=$snap
  [[ $run == Re67 ]] && every=0  # the initialisation is not averaged: its last state only
  start=$(date +%s.%N)
  rm -rf "$dir.partial"
  mpirun --oversubscribe -np "$ranks" "$bin/dns/run-dns" "$scene" "${sets[@]}" \
    --set paper_run.match="\"$match\"" --set paper_run.run="\"$row\"" --set time.end_time_s="$end" \
    --set output.snapshot_every="$every" "${restart[@]}" --out "$dir.partial" >"$out/$run.log" 2>&1 || {
    echo "paper_runs.sh: $run failed (log: $out/$run.log)" >&2
    exit 1
  }
  awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f\n", b - a }' >"$dir.partial/wall.txt"
  mv "$out/$run.log" "$dir.partial/run.log"
  mv "$dir.partial" "$dir"
  echo "paper_runs.sh: $run to t = $end s in $(cat "$dir/wall.txt") s on $ranks rank(s)"
done
