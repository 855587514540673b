#!/usr/bin/env bash
# Command-line contract of reconstruct-images and render-frames (DESIGN.md §3): exit codes, one-line
# errors naming file and field, nothing written on failure, every output on success; and that the bundled
# frame sets are reproduced byte for byte by the commands in datasets/frames/README.md.
# usage: cli_test.sh BUILD_DIR SOURCE_DIR
set -u
build=$1 src=$2
rec=$build/reconstruct/reconstruct-images ren=$build/reconstruct/render-frames
source "$src/tests/cli_lib.sh"
nothing() { [ ! -e "$tmp/o.h5" ] && [ ! -e "$tmp/o.csv" ] && [ ! -e "$tmp/o.json" ]; }

run "$rec" --help;                       check "help exits 0" rc 0
run "$rec" --frames "$tmp" --out "$tmp/o.h5"; check "missing --meta: usage error 2" rc 2
check "usage error: one line" one_line_err

# A full run on the bundled run 1 frames, with the figure.
d=$src/datasets/frames/run1
run "$rec" --frames "$d" --meta "$d/experiment.toml" --out "$tmp/r1.h5" --csv "$tmp/r1.csv" --summary "$tmp/r1.json" --plots "$tmp/plots" --series "$tmp/r1_bursts.csv"
check "bundled run 1 exits 0" rc 0
# The per-burst series: one row per burst (4), h_p of each within 0.3 d_p of the truth, u_p,in positive.
check "series has a row per burst" /usr/bin/python3 -c "
import csv, json, sys
rows = list(csv.DictReader(open('$tmp/r1_bursts.csv'))); t = json.load(open('$d/truth.json'))
ok = len(rows) == 4 and [r['burst'] for r in rows] == ['0', '1', '2', '3'] and rows[0]['first_frame'] == 'frame_000_00.tif'
ok = ok and all(abs(float(r['h_p_m']) - t['h_p_m']) < 0.3 * t['d_p_m'] and float(r['u_p_in_m_s']) > 0 for r in rows)
sys.exit(0 if ok else 1)"
for f in r1.h5 r1.csv r1.json plots/fig_exp.png plots/fig_exp.pdf plots/fig_exp_data.csv plots/mean_image.png plots/grey_profile.csv; do
  check "writes $f" test -s "$tmp/$f"
done
check "no temporary files left" bash -c "[ -z \"\$(find '$tmp' -name '.*tmp*' -o -name '*.tmp*')\" ]"
for s in h_p_m h_c_m u_p_in_m_s phi_in q_f_m2_s dpdx_pa_m tau_f_hp_pa P0l y0_m A_c h_p_stderr_m dpdx_stderr_pa_m; do
  check "summary has $s" grep -q "\"$s\"" "$tmp/r1.json"
done
check "csv has the profile columns" grep -q '^y_m,phi,u_p_m_s,u_f_m_s,gamma_dot_1_s,tau_pa,p_p_pa,J,mu,eta_s,eta_n' "$tmp/r1.csv"
check "h_p within 0.3 d_p of the truth" /usr/bin/python3 -c "
import json,sys; s=json.load(open('$tmp/r1.json')); t=json.load(open('$d/truth.json'))
sys.exit(0 if abs(s['h_p_m']-t['h_p_m']) < 0.3*t['d_p_m'] else 1)"
# The same run again gives the same profile to the last digit (PIV's FFTW plans are FFTW_ESTIMATE: with
# FFTW_MEASURE the timed choice of algorithm changed u_p in the 7th digit from run to run). Mutation tried:
# FFTW_MEASURE plans: the CSVs differed in 3 of 3 pairs of runs, this fails.
run "$rec" --frames "$d" --meta "$d/experiment.toml" --out "$tmp/r1b.h5" --csv "$tmp/r1b.csv"
check "a second run gives the same profile" cmp -s <(grep -v '^#' "$tmp/r1.csv") <(grep -v '^#' "$tmp/r1b.csv")
# --set overrides a key of experiment.toml (the drag-coupled fluid here) and the provenance records it; a
# malformed or invalid override is a one-line error naming it, and nothing is written.
run "$rec" --frames "$d" --meta "$d/experiment.toml" --out "$tmp/r1dc.h5" --summary "$tmp/r1dc.json" \
  --set 'processing.fluid_model="drag-coupled"'
check "--set: exits 0" rc 0
check "--set: the summary says the drag-coupled fluid" grep -q '"fluid_drag_coupled": 1.0' "$tmp/r1dc.json"
for bad in 'processing.fluid_model' 'processing.fluid_model="x"' 'processing.no_such_key=1'; do
  run "$rec" --frames "$d" --meta "$d/experiment.toml" --out "$tmp/bad_set.h5" --set "$bad"
  check "--set $bad: exit 2" rc 2
  check "--set $bad: one line" one_line_err
  check "--set $bad: nothing written" test ! -e "$tmp/bad_set.h5"
done
# The profile feeds fit-rheology.
run "$build/fits/fit-rheology" "$tmp/r1.h5" --out "$tmp/fit.json" --bootstrap 50
check "fit-rheology reads the profile" rc 0
# ... all of it: every row of r1.h5 counted in fit.json, points used and a finite mu_c (mutation: a reader
# that stops early, or a fit of no point, fails here).
check "fit.json accounts for every row of the profile" /usr/bin/python3 -c "
import h5py, json, sys
rows = len(h5py.File('$tmp/r1.h5')['profile/y_m'])
j = json.load(open('$tmp/fit.json')); run = j['inputs'][0]
sys.exit(0 if run['rows'] == rows and run['file'].endswith('r1.h5') and j['n_points'] > 0
         and j['mu_c']['value'] is not None else 1)"

# A manifest of runs: every run analysed into --out-dir with one summary.csv; a run that fails (a directory
# without frames) is a row with its error, and the program exits 2 after writing the rest.
mkdir -p "$tmp/m/empty"
cat >"$tmp/m/runs.toml" <<TOML
[[run]]
name = "run1"
frames = "$src/datasets/frames/run1"
[[run]]
name = "run12"
frames = "$src/datasets/frames/run12"
[[run]]
name = "nothing"
frames = "empty"
meta = "$src/datasets/frames/run1/experiment.toml"
TOML
run "$rec" --manifest "$tmp/m/runs.toml" --out-dir "$tmp/m/out"
check "manifest with a failing run exits 2" rc 2
check "manifest: every run in summary.csv, the failure with its error" /usr/bin/python3 -c "
import csv, sys
rows = {r['name']: r for r in csv.DictReader(open('$tmp/m/out/summary.csv'))}
ok = list(rows) == ['run1', 'run12', 'nothing'] and rows['run1']['error'] == '' and rows['run12']['error'] == ''
ok = ok and float(rows['run1']['h_p_m']) > 0.05 and float(rows['run12']['dpdx_pa_m']) < 0
ok = ok and 'frames' in rows['nothing']['error'] and rows['nothing']['h_p_m'] == 'nan'
sys.exit(0 if ok else 1)"
for f in run1.h5 run1.json run1_bursts.csv run12.h5 run12.json run12_bursts.csv; do
  check "manifest writes $f" test -s "$tmp/m/out/$f"
done
check "manifest: nothing for the failed run" test ! -e "$tmp/m/out/nothing.h5"
printf '[[run]]\nname = "a"\nframs = "x"\n' >"$tmp/m/typo.toml"
run "$rec" --manifest "$tmp/m/typo.toml" --out-dir "$tmp/m/out2"
check "manifest typo: exit 2" rc 2
check "manifest typo: one line" one_line_err
check "manifest typo: names run 1's key frams" err_has "run.1.\.frams"
check "manifest typo: suggests frames" err_has "did you mean 'frames'"
check "manifest typo: nothing written" test ! -e "$tmp/m/out2"
run "$rec" --manifest "$tmp/m/runs.toml" --out-dir "$tmp/m/out3" --out "$tmp/m/x.h5"
check "manifest with --out: usage error" rc 2

# Bad experiment.toml: exit 2, one line naming the file and the field, nothing written.
bad() {  # bad NAME SED-EXPRESSION FIELD
  sed "$2" "$d/experiment.toml" >"$tmp/bad.toml"
  run "$rec" --frames "$d" --meta "$tmp/bad.toml" --out "$tmp/o.h5" --csv "$tmp/o.csv" --summary "$tmp/o.json"
  check "$1: exit 2" rc 2
  check "$1: one line" one_line_err
  check "$1: names the file" err_has "bad.toml"
  check "$1: names $3" err_has "$3"
  check "$1: nothing written" nothing
}
bad "negative viscosity" 's/^viscosity_pa_s = .*/viscosity_pa_s = -0.39/' fluid.viscosity_pa_s
bad "phi_c = 1" 's/^phi_c = .*/phi_c = 1.0/' particles.phi_c
bad "unknown key" 's/^mm_per_pixel/mm_per_pixl/' camera.mm_per_pixl
bad "missing key" '/^frame_interval_s/d' camera.frame_interval_s
bad "unknown table" 's/^\[processing\]/[procesing]/' procesing
run "$rec" --frames "$d" --meta "$tmp/none.toml" --out "$tmp/o.h5"
check "missing toml: exit 2" rc 2
check "missing toml: names it" err_has "none.toml"

# Bad frames: exit 2, one line naming the frame file and the field, nothing written.
mkdir -p "$tmp/fr"
cp "$d"/frame_000_0[0-4].tif "$tmp/fr/"
run "$rec" --frames "$tmp/fr" --meta "$d/experiment.toml" --out "$tmp/o.h5"
check "fewer frames than one average: exit 2" rc 2
check "fewer frames: names frames" err_has "frames_per_average"
check "fewer frames: nothing written" nothing
cp "$d"/frame_000_0[5-9].tif "$tmp/fr/"
printf 'garbage' >"$tmp/fr/frame_000_05.tif"
run "$rec" --frames "$tmp/fr" --meta "$d/experiment.toml" --out "$tmp/o.h5"
check "unreadable frame: exit 2" rc 2
check "unreadable frame: names it" err_has "frame_000_05.tif"
check "unreadable frame: one line" one_line_err
check "unreadable frame: nothing written" nothing
run "$rec" --frames "$tmp/missing" --meta "$d/experiment.toml" --out "$tmp/o.h5"
check "missing frame directory: exit 2" rc 2

# render-frames: bad options exit 2 with one line; the bundled sets are reproduced byte for byte.
run "$ren" --preset run3 --out "$tmp/x";         check "unknown preset: exit 2" rc 2
check "unknown preset: one line" one_line_err
run "$ren" --bit-depth 12 --out "$tmp/x";        check "bit depth 12: exit 2" rc 2
# The optics of issue 15 §2: each bad value names its option (the library's field mapped back); a halo
# level without a width names the missing width.
for case in "--tilt-deg 7|--tilt-deg" "--sheet-fwhm-mm 5|--sheet-fwhm-mm" "--halo-level 0.3|--halo-width" \
  "--halo-level 2 --halo-width 2|--halo-level"; do
  bad=${case%|*} named=${case#*|}
  # shellcheck disable=SC2086  # the options and their values are separate words
  run "$ren" $bad --out "$tmp/x"
  check "render-frames $bad: exit 2" rc 2
  check "render-frames $bad: one line" one_line_err
  check "render-frames $bad: names $named" grep -q -- "$named" "$tmp/err"
done
check "render-frames bad optics: nothing written" test ! -e "$tmp/x"
run "$ren" --preset run12 --width 480 --bursts 4 --seed 12 --out "$tmp/run12"
check "render run12 exits 0" rc 0
check "run12 frames reproduce datasets/frames/run12" diff -r -q "$tmp/run12" "$src/datasets/frames/run12"
run "$ren" --preset run1 --bursts 4 --seed 1 --out "$tmp/run1"
check "run1 frames reproduce datasets/frames/run1" diff -r -q "$tmp/run1" "$src/datasets/frames/run1"
run "$ren" --preset run1 --out "$tmp/run1"
check "existing output refused without --overwrite" rc 2
# --flat-field writes the clear-channel reference and names it; reconstruct-images uses it.
run "$ren" --preset run1 --bursts 1 --frames-per-burst 4 --illumination-x 0.5 --flat-field --out "$tmp/flat"
check "render-frames --flat-field exits 0" rc 0
check "render-frames --flat-field writes flat_field.tif" test -s "$tmp/flat/flat_field.tif"
check "experiment.toml names the flat field" grep -q 'flat_field_image = "flat_field.tif"' "$tmp/flat/experiment.toml"
run "$rec" --frames "$tmp/flat" --meta "$tmp/flat/experiment.toml" --out "$tmp/flat.h5" --summary "$tmp/flat.json"
check "reconstruct-images with the flat field exits 0" rc 0
check "the flat field is not a frame (4 frames, 1 burst, none unused)" /usr/bin/python3 -c "
import json, sys; s = json.load(open('$tmp/flat.json')); sys.exit(0 if s['bursts'] == 1 and s['frames_unused'] == 0 else 1)"

# The key reference is generated from the schema tables (base/config.hpp): docs/experiment-keys.md must be
# the current one (regenerate: reconstruct-images --experiment-reference > docs/experiment-keys.md).
"$rec" --experiment-reference >"$tmp/keys.md"
check "docs/experiment-keys.md is current" cmp -s "$tmp/keys.md" "$src/docs/experiment-keys.md"

finish "reconstruct cli"
