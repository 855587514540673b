#!/usr/bin/env bash
# The fits behind docs/reference-runs.md "What the runs give", from the bundles datasets/dns/paper_narrow and
# datasets/dns/paper_deep (the deeper bed, whose Re8_140 continues Re8 to 140 t_base) and datasets/dns/paper_full
# (the paper's whole floor at d_p/lambda = 6), and the chains with PARTIES' sticking coefficient (*_sticking):
# fit-rheology on each chain's runs pooled and run by run, on the time blocks as replicates, and on the
# second half of each averaging window (dns-profiles on the bundled reduced runs: the averaging-window
# effect); then the report tables (reference_runs_report.py).
#   scripts/reference_runs_fits.sh OUT_DIR
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=${RHEOBED_BIN:-$src/build/release}
out=${1:?usage: reference_runs_fits.sh OUT_DIR}
bundle=$src/datasets/dns
mkdir -p "$out"
# A fit that cannot be made (Re33 alone has no point below J_max) leaves {"error": "..."} for the report.
fit() {
  local args=("$@") json=${*: -1}
  if ! "$bin/fits/fit-rheology" "${args[@]}" >/dev/null 2>"$json.err"; then
    /usr/bin/python3 -c "import json, sys; json.dump({'error': open(sys.argv[1]).read().strip()}, open(sys.argv[2], 'w'))" \
      "$json.err" "$json"
  fi
  rm -f "$json.err"
}
chains=() fits=()
for path in paper_narrow/match_re paper_narrow/match_sh paper_narrow/match_re_6 paper_deep/match_re paper_deep/match_re_6 \
  paper_deep/match_re_6_loose paper_full/match_re_6 paper_deep/match_re_sticking paper_deep/match_re_6_sticking \
  paper_narrow/match_re_sticking paper_narrow/match_re_6_sticking paper_narrow/match_re_10_sticking; do
  [[ -d $bundle/$path ]] || continue
  chain=${path#paper_narrow/}  # the narrowed bed's chains keep their names; the deeper bed's: deep_match_re
  chain=${chain/paper_deep\//deep_}
  chain=${chain/paper_full\//full_}  # the paper's floor and depth at d_p/lambda = 6: full_match_re_6
  chains+=("$chain=$bundle/$path")
  runs=()
  for run in Re17 Re33 Re8 Re8_140; do
    [[ -f $bundle/$path/$run/profile.h5 ]] || continue
    [[ $run == Re8_140 ]] || runs+=("$bundle/$path/$run/profile.h5")  # Re8 continued: not another run to pool
    fit "$bundle/$path/$run/profile.h5" --out "$out/${chain}_$run.json"
    fits+=("$chain $run=$out/${chain}_$run.json")
    fit "$bundle/$path/$run"/profile.block_*.h5 --scheme replicates --out "$out/${chain}_${run}_blocks.json"
    fits+=("$chain $run, 4 blocks as replicates=$out/${chain}_${run}_blocks.json")
    if [[ -d $bundle/$path/$run/reduced ]]; then  # the window's second half
      mapfile -t t < <(/usr/bin/python3 -c "
import glob, h5py
ts = sorted(float(h5py.File(f, 'r').attrs['time_s']) for f in glob.glob('$bundle/$path/$run/reduced/snapshots/*.h5'))
print(ts[0]); print(ts[-1])")
      mid=$(awk -v a="${t[0]}" -v b="${t[1]}" 'BEGIN { printf "%.9g", 0.5 * (a + b) }')
      "$bin/dns/analysis/dns-profiles" "$bundle/$path/$run/reduced" --from "$mid" --to 1e9 \
        --out "$out/${chain}_${run}_late.h5" >/dev/null
      fit "$out/${chain}_${run}_late.h5" --out "$out/${chain}_${run}_late.json"
      fits+=("$chain $run, second half of the window=$out/${chain}_${run}_late.json")
    fi
  done
  ((${#runs[@]} > 1)) && {
    fit "${runs[@]}" --out "$out/${chain}_pooled.json"
    fits+=("$chain pooled=$out/${chain}_pooled.json")
  }
done
/usr/bin/python3 "$src/scripts/reference_runs_report.py" "$out/report.md" "${chains[@]}" -- "${fits[@]}"
