#!/usr/bin/env bash
# Command-line contract of fit-rheology (DESIGN.md §3): exit codes, one-line errors, the fit.json keys,
# nothing half-written; and the reproducibility of the bundled datasets.
# usage: cli_test.sh BUILD_DIR SOURCE_DIR
set -u
build=$1 src=$2
fit=$build/fits/fit-rheology gen=$build/fits/make-rheology-datasets
source "$src/tests/cli_lib.sh"

run "$fit" --help;                                            check "help exits 0" rc 0
run "$fit" --out "$tmp/x.json";                               check "no profile: usage error 2" rc 2

# A full run on the bundled beds.
run "$fit" "$src/datasets/rheology/boyer_bed_a.h5" "$src/datasets/rheology/boyer_bed_b.csv" --out "$tmp/fit.json" --bootstrap 200
check "bundled beds exit 0" rc 0
for key in mu_c phi_c n_points j_max sensitivity boyer_fit morris_fit comparisons jamming_exponent dropped provenance; do
  check "fit.json has $key" grep -q "\"$key\"" "$tmp/fit.json"
done
check "mu_c has ci95" /usr/bin/python3 -c "import json,sys; j=json.load(open('$tmp/fit.json')); sys.exit(0 if len(j['mu_c']['ci95'])==2 and j['mu_c']['stderr']>0 else 1)"

# No point below J_max: exit 2, naming J_max and the smallest J.
printf 'J,mu,phi\n0.05,0.8,0.4\n0.2,1.2,0.3\n' >"$tmp/high.csv"
run "$fit" "$tmp/high.csv" --out "$tmp/high.json"
check "no point below J_max: exit 2" rc 2
check "no point below J_max: one line" one_line_err
check "names J_max" err_has "J_max = 0.01"
check "names the smallest J" err_has "0.05"
check "nothing written" test ! -e "$tmp/high.json"

# Malformed input: exit 2, one line naming file and field.
printf 'J,phi\n0.001,0.5\n' >"$tmp/nomu.csv"
run "$fit" "$tmp/nomu.csv" --out "$tmp/nomu.json"
check "missing column: exit 2" rc 2
check "missing column: names file and field" err_has "nomu.csv: field 'mu'"
check "missing column: one line" one_line_err
run "$fit" "$tmp/absent.h5" --out "$tmp/a.json";            check "absent file: exit 2" rc 2
run "$fit" "$src/datasets/rheology/boyer_bed_a.h5" --out "$tmp/b.json" --loss bogus
check "bad loss: exit 2" rc 2
# Errors in variables: rows need J_std, mu_std, phi_std (a one-line error naming the first missing one and
# the file, nothing written); with them, fit.json says so; not with a robust loss.
printf 'J,mu,phi\n1e-4,0.31,0.58\n4e-4,0.32,0.575\n9e-4,0.33,0.57\n' >"$tmp/nosd.csv"
run "$fit" "$tmp/nosd.csv" --out "$tmp/nosd.json" --errors-in-variables --bootstrap 20
check "errors in variables without J_std: exit 2" rc 2
check "errors in variables without J_std: one line" one_line_err
check "errors in variables without J_std: names file and field" err_has "nosd.csv: field 'J_std'"
check "errors in variables without J_std: nothing written" test ! -e "$tmp/nosd.json"
printf 'J,mu,phi,J_std,mu_std,phi_std\n1e-4,0.31,0.58,2e-5,0.01,0.004\n4e-4,0.32,0.575,8e-5,0.01,0.004\n9e-4,0.331,0.57,2e-4,0.01,0.004\n1.6e-3,0.34,0.566,3e-4,0.01,0.004\n' >"$tmp/sd.csv"
run "$fit" "$tmp/sd.csv" --out "$tmp/sd.json" --errors-in-variables --bootstrap 20
check "errors in variables: exit 0" rc 0
check "errors in variables: fit.json says so" /usr/bin/python3 -c "import json,sys; sys.exit(0 if json.load(open('$tmp/sd.json'))['errors_in_variables'] is True else 1)"
run "$fit" "$tmp/sd.csv" --out "$tmp/sdl.json" --errors-in-variables --loss huber --loss-scale 0.01
check "errors in variables with a robust loss: exit 2" rc 2
check "errors in variables with a robust loss: names the option" err_has "--errors-in-variables"
run "$fit" "$src/datasets/rheology/boyer_bed_a.h5" --out "$tmp/b.json" --fix-boyer mu9=1
check "unknown parameter: exit 2" rc 2

# Two points: a fit whose uncertainty is flagged undefined.
printf 'J,mu,phi\n1e-4,0.31,0.58\n4e-4,0.32,0.575\n' >"$tmp/two.csv"
run "$fit" "$tmp/two.csv" --out "$tmp/two.json"
check "two points: exit 0" rc 0
check "two points: stderr undefined" /usr/bin/python3 -c "import json,sys; j=json.load(open('$tmp/two.json')); sys.exit(0 if j['mu_c']['stderr'] is None and not j['mu_c']['stderr_defined'] and j['mu_c']['ci95'] is None else 1)"

# NaN/inf/negative rows are dropped and counted.
printf 'J,mu,phi,p_p_pa\n1e-4,0.31,0.58,10\nnan,0.3,0.5,5\n2e-4,0.315,0.578,-1\n-1e-3,0.3,0.5,3\n9e-4,0.33,0.57,2\ninf,1,0.1,1\n' >"$tmp/dirty.csv"
run "$fit" "$tmp/dirty.csv" --out "$tmp/dirty.json"
check "dirty rows: exit 0" rc 0
check "dirty rows counted" /usr/bin/python3 -c "import json,sys; d=json.load(open('$tmp/dirty.json'))['dropped']; sys.exit(0 if d['total']==4 and d['non_finite']==2 and d['bad_pressure']==1 and d['negative']==1 else 1)"

# The bundled datasets are reproduced by their generator: every value to 1e-12 relative (bit for bit in a
# Release build; a -O0 sanitizer build differs in the last bit of a few values).
same_numbers() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import math, sys
def rows(p):
    return [l.strip().split(",") for l in open(p) if not l.startswith("#")]
a, b = rows(sys.argv[1]), rows(sys.argv[2])
if len(a) != len(b) or a[0] != b[0]:
    sys.exit(1)
for ra, rb in zip(a[1:], b[1:]):
    for x, y in zip(map(float, ra), map(float, rb)):
        if math.isnan(x) and math.isnan(y):
            continue
        if x != y and abs(x - y) > 1e-12 * max(abs(x), abs(y)):
            sys.exit(1)
PY
}
run "$gen" --out "$tmp/ds"
check "generator exits 0" rc 0
for f in boyer_bed_a.csv boyer_bed_b.csv sqrtj_manufactured.csv boyer_bed_a_exact.csv sqrtj_manufactured_exact.csv; do
  check "dataset $f reproduced" same_numbers "$src/datasets/rheology/$f" "$tmp/ds/$f"
done

finish
