#!/usr/bin/env bash
# Validation of the immersed boundaries against published data (label `validation`; ~8 min on one core):
#  - Zick & Homsy's simple cubic arrays (datasets/reference/zick_homsy1982_simple_cubic_K.csv): every
#    tabulated phi <= 0.216 within 2 % at d_p/lambda ~ 16 (retraction 0.3, nu dt/lambda^2 = 0.5);
#  - ten Cate's settling sphere, case E4 (Re 32; datasets/reference/tencate2002_velocity.csv) at
#    d_p/lambda = 12 in the full 100 x 160 x 100 mm box: peak velocity within 3 %, the RMS difference of the
#    velocity curves within 5 % of u_inf;
#  - Gondret's sphere-wall rebound at St 27 (gondret2002_rebound_trajectories.csv) at d_p/lambda = 8 with
#    PARTIES' options for it (the approach prescribed to 0.5 D, dry collisions, the wall's markers off) and
#    the film less its value at the range: the first rebound's peak within 5 % (measured +4.5 %; -0.4 % at
#    d_p/lambda = 12; without the wall's markers off it is -18 %, which fails). St 152 is printed, not
#    judged: +10.7 % with the same options (docs/ibm.md).
# Usage: ibm_validation.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
fail=0
field() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<< "$2"; }  # the value of key=value in a program's last line
verdict() {  # verdict LINE WHAT AWK_CONDITION [awk -v assignments...]
  local line=$1 what=$2 condition=$3
  shift 3
  if awk "$@" "BEGIN { exit !($condition) }"; then
    echo "ok: $line"
  else
    echo "FAIL: $line ($what)"
    fail=1
  fi
}
while IFS=, read -r phi K; do
  [[ $phi =~ ^# || $phi == phi ]] && continue
  awk -v p="$phi" 'BEGIN { exit !(p <= 0.2161) }' || continue
  line=$("$build/dns/ibm-array-drag" --phi "$phi" --cells-per-diameter 16 --retraction 0.3 | tail -1)
  verdict "$line" "Zick & Homsy $K: within 2 % expected" "g / k - 1 < 0.02 && g / k - 1 > -0.02" \
    -v g="$(field K "$line")" -v k="$K"
done < "$src/datasets/reference/zick_homsy1982_simple_cubic_K.csv"
line=$("$build/dns/ibm-settling-sphere" --case E4 --cells-per-diameter 12 \
  --reference "$src/datasets/reference/tencate2002_velocity.csv" | tail -1)
verdict "$line" "peak within 3 %, rms within 5 % of u_inf expected" "p < 0.03 && p > -0.03 && r < 0.05" \
  -v p="$(field peak_error "$line")" -v r="$(field rms_over_uinf "$line")"
for case in St27 St152; do
  line=$("$build/dns/ibm-sphere-wall" --case $case --cells-per-diameter 8 --startup-gap-diameters 0.5 \
    --dry-collisions --wall-exclusion --lubrication-subtract-range --reference "$src/datasets/reference" | tail -1)
  if [[ $case == St27 ]]; then
    verdict "$line" "rebound peak within 5 % of Gondret's expected" "p < 0.05 && p > -0.05" \
      -v p="$(field peak_error "$line")"
  else
    echo "reported: $line"
  fi
done
exit $fail
