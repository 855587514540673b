#!/usr/bin/env bash
# Command-line contract of dns-profiles on a short coupled run (the reduced sheared bed, 20 steps): the
# Profile, CSV, summary, figures and time blocks; fit-rheology reads the blocks as replicates; bad inputs
# exit 2 with one line and write nothing.
# usage: dns_profiles_cli_test.sh BUILD_DIR SOURCE_DIR
set -u
build=$1 src=$2
dns=$build/dns/run-dns prof=$build/dns/analysis/dns-profiles fit=$build/fits/fit-rheology
source "$src/tests/cli_lib.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

run "$prof" --help;   check "help exits 0" rc 0
(cd "$src/datasets/scenes" && "$dns" sheared_bed_reduced.toml --out "$tmp/run" --set time.max_steps=20 \
   --set output.snapshot_every=5 >"$tmp/run.log" 2>&1)
check "run-dns: the coupled run" test -e "$tmp/run/snapshots/snap_00000020.h5"

# --static-strain 1e-3: the 15 ms start-up window strains the whole bed by less than the default 1 %.
run "$prof" "$tmp/run" --from 0 --to 1 --out "$tmp/p/p.h5" --csv "$tmp/p/p.csv" --summary "$tmp/p/s.json" \
    --blocks 2 --plots "$tmp/p/plots" --static-strain 1e-3
check "profiles: exit 0" rc 0
for f in p.h5 p.csv s.json p.block_1.h5 p.block_2.h5 p.block_1.csv plots/fig_bed_momx.png \
         plots/fig_bed_momy.pdf plots/fig_bed_flow.png plots/depth_profiles.csv; do
  check "profiles: writes $f" test -s "$tmp/p/$f"
done
check "profiles: the summary has h_p and sigma_ref" grep -q '"sigma_ref_pa"' "$tmp/p/s.json"
check "profiles: the balance columns" grep -q '^y_m,.*,tau_residual_pa' "$tmp/p/p.csv"
# Single-snapshot profiles: the window's time average is their trapezoidal combination.
for step in 5 10 15 20; do
  t=$(awk -v s=$step 'BEGIN { printf "%.6f", s * 1e-3 }')
  "$prof" "$tmp/run" --from "$t" --to "$t" --out "$tmp/p/one_$step.h5" >/dev/null 2>&1
done
/usr/bin/python3 - "$tmp/p" <<'PY' >"$tmp/py.out" 2>&1
import sys, h5py, numpy as np
d = sys.argv[1]
f = h5py.File(d + "/p.h5")
y = f["profile/y_m"][:]
assert y[0] >= 0.68 * f.attrs["y_ref_m"], "rows below 0.68 y_ref are excluded"
# ... and those above h_p (mutation tried: profile() keeping them: this fails).
assert y[-1] <= f.attrs["h_p_m"] and y[-1] > f.attrs["h_p_m"] - f.attrs["dy_m"], (y[-1], f.attrs["h_p_m"])
assert f.attrs["snapshots"] == 4 and np.isclose(f.attrs["t0"], 0.005) and np.isclose(f.attrs["t1"], 0.02)
b1, b2 = h5py.File(d + "/p.block_1.h5"), h5py.File(d + "/p.block_2.h5")
assert b1.attrs["snapshots"] == 2 and b2.attrs["snapshots"] == 2 and np.isclose(b2.attrs["t0"], 0.015)
# The window is the trapezoidal rule over its snapshots' times (0.005 ... 0.02 s: weights 1/2, 1, 1, 1/2 of
# the spacing), each block the same over its own two (every column is linear in the snapshots but u_p, u_f
# and the rates, which are ratios). Mutation tried: dns-profiles adding every snapshot with weight 1 (equal
# weights: the whole-window assertion fails).
one = [h5py.File(d + "/one_%d.h5" % s) for s in (5, 10, 15, 20)]
# The static base: the window flags it, each block takes the window's h_s (a replicate of the window, not
# its own half of the strain; mutation tried: the blocks flagged by their own h_s, 9.25 and 8.85 mm
# against the window's 5.95 mm here: this fails), and one snapshot, which strains nothing, has none.
assert "static_bed" in f["profile"] and f.attrs["static_strain"] == 1e-3
assert 0 < f["profile/static_bed"][:].sum() < len(y), "the base ends inside the bed"
for b in (b1, b2):
    assert b.attrs["h_s_m"] == f.attrs["h_s_m"], (b.attrs["h_s_m"], f.attrs["h_s_m"])
    assert np.array_equal(b["profile/static_bed"][:], (b["profile/y_m"][:] <= f.attrs["h_s_m"]) * 1.0)
assert "static_bed" not in one[0]["profile"] and "h_s_m" not in one[0].attrs
for c in ("phi", "p_p_pa", "tau_contact_pa", "tau_viscous_pa"):
    v = [o["profile/" + c][:] for o in one]
    tol = 1e-12 * max(np.abs(x).max() for x in v)
    assert np.allclose(f["profile/" + c][:], (0.5 * v[0] + v[1] + v[2] + 0.5 * v[3]) / 3, rtol=0, atol=tol), c
    assert np.allclose(b1["profile/" + c][:], 0.5 * (v[0] + v[1]), rtol=0, atol=tol), c
    assert np.allclose(b2["profile/" + c][:], 0.5 * (v[2] + v[3]), rtol=0, atol=tol), c
PY
echo $? >"$tmp/rc"
check "profiles: the window, its blocks and the exclusion (h5py)" rc 0
[ "$(cat "$tmp/rc")" = 0 ] || cat "$tmp/py.out"

# y_ref from the scene: a [paper_run] scene's reference_height_m is the default (the deeper bed's 10 d_p of
# L_y = 40 d_p); --y-ref-m overrides it. Mutation tried: the scene not read (y_ref = L_y/3 = 5.33 mm): fails.
cp -r "$tmp/run" "$tmp/run_yref"
printf '\n[paper_run]\nrun = "Re8"\nmatch = "Re"\nreference_height_m = 0.004\n' >>"$tmp/run_yref/scene.toml"
run "$prof" "$tmp/run_yref" --from 0 --to 1 --out "$tmp/p/yref.h5" --summary "$tmp/p/yref.json"
check "y_ref from the scene: exit 0" rc 0
y_ref_is() { /usr/bin/python3 -c "import json, sys; sys.exit(json.load(open(sys.argv[1]))['y_ref_m'] != float(sys.argv[2]))" "$@"; }
check "y_ref from the scene" y_ref_is "$tmp/p/yref.json" 0.004
run "$prof" "$tmp/run_yref" --from 0 --to 1 --out "$tmp/p/yref2.h5" --summary "$tmp/p/yref2.json" --y-ref-m 0.005
check "--y-ref-m over the scene's" y_ref_is "$tmp/p/yref2.json" 0.005

# The reduced run (the fluid as plane averages, as datasets/dns bundles runs): dns-profiles reads it to the
# same Profile, bit for bit, and its snapshots are far smaller. Mutation tried: fluid_planes() leaving out
# <u v> (uv zero in the reduced file): tau_convective_pa differs and the h5diff fails.
run "$prof" "$tmp/run" --from 0 --to 1 --out "$tmp/r/full.h5" --reduced-run "$tmp/reduced"
check "reduced run: exit 0" rc 0
check "reduced run: a run directory" test -s "$tmp/reduced/scene.toml" -a -s "$tmp/reduced/snapshots/snap_00000020.h5"
run "$prof" "$tmp/reduced" --from 0 --to 1 --out "$tmp/r/reduced.h5"
check "reduced run: dns-profiles reads it" rc 0
check "reduced run: the same Profile bit for bit" h5diff "$tmp/r/full.h5" "$tmp/r/reduced.h5" /profile /profile
full_size=$(stat -c %s "$tmp/run/snapshots/snap_00000020.h5") small_size=$(stat -c %s "$tmp/reduced/snapshots/snap_00000020.h5")
check "reduced run: a tenth of the snapshot or less ($small_size of $full_size bytes)" test $((small_size * 10)) -lt "$full_size"
/usr/bin/python3 -c "import h5py; f = h5py.File('$tmp/reduced/snapshots/snap_00000010.h5', 'r+'); del f['fluid_planes/uv']"
run "$prof" "$tmp/reduced" --from 0 --to 1 --out "$tmp/bad/p.h5"
check "reduced run without uv: 2" rc 2; check "reduced run without uv: names the field" err_has "fluid_planes"

# The closed loop's renderer (render-frames --preset dns): the experiment of the reduced run's snapshots.
# Its Q_f is q L_z with q the flow rate of the series at the same step (the mean of <u> over the rows); its
# phi_c the bed's packing. Mutation tried: q without the dy factor (Q_f 8000 times too large: the flow-rate
# check fails).
render=$build/reconstruct/render-frames
if [ -x "$render" ]; then
  run "$render" --preset dns --snapshot "$tmp/reduced/snapshots/snap_00000020.h5" --bursts 1 \
      --frames-per-burst 2 --out "$tmp/frames"
  check "render-frames --preset dns: exit 0" rc 0
  /usr/bin/python3 - "$tmp" <<'PY' >"$tmp/py2.out" 2>&1
import sys, tomllib, h5py, numpy as np
d = sys.argv[1]
e = tomllib.load(open(d + "/frames/experiment.toml", "rb"))
s = h5py.File(d + "/run/series.h5")
step = np.asarray(s["step"][:])
q = float(np.asarray(s["flow_rate_m2_s"][:])[step == 20][0])
assert np.isclose(e["fluid"]["flow_rate_m3_s"], q * 5e-3, rtol=1e-9), (e["fluid"]["flow_rate_m3_s"], q * 5e-3)
assert e["channel"]["height_m"] == 0.016 and e["channel"]["width_m"] == 0.005
assert 0.5 < e["particles"]["phi_c"] < 0.65, e["particles"]["phi_c"]
assert e["particles"]["diameter_m"] == 1e-3 and np.isclose(e["particles"]["density_kg_m3"], 2100)
PY
  echo $? >"$tmp/rc"
  check "render-frames --preset dns: Q_f, the channel and phi_c of the run" rc 0
  [ "$(cat "$tmp/rc")" = 0 ] || cat "$tmp/py2.out"
  run "$render" --preset dns --out "$tmp/frames_bad"
  check "render-frames --preset dns without snapshots: 2" rc 2; check "names --snapshot" err_has "snapshot"
fi

if [ -x "$fit" ]; then
  run "$fit" "$tmp/p/p.block_1.h5" "$tmp/p/p.block_2.h5" --scheme replicates --bootstrap 50 --out "$tmp/fit.json"
  check "fit-rheology reads the blocks as replicates" rc 0
  check "fit-rheology: replicates scheme" grep -q "replicates bootstrap" "$tmp/fit.json"
fi

# Bad inputs: exit 2, one line, nothing written.
run "$prof" "$tmp/nothing" --from 0 --to 1 --out "$tmp/bad/p.h5"
check "not a run: 2" rc 2; check "not a run: one line" one_line_err; check "not a run: says so" err_has "run-dns output directory"
run "$prof" "$tmp/run" --from 5 --to 6 --out "$tmp/bad/p.h5"
check "empty window: 2" rc 2; check "empty window: one line" one_line_err; check "empty window: the span" err_has "span 0.005 to 0.02"
run "$prof" "$tmp/run" --from 0 --to 1 --out "$tmp/bad/p.h5" --blocks 9
check "too many blocks: 2" rc 2; check "too many blocks: names it" err_has "blocks"
run "$prof" "$tmp/run" --from 0 --to 1 --out "$tmp/bad/p.h5" --kernel-width-d-p 50
check "kernel wider than the channel: 2" rc 2; check "kernel: names the option" err_has "kernel-width-d-p"
cp -r "$tmp/run" "$tmp/other"
/usr/bin/python3 -c "import h5py; h5py.File('$tmp/other/snapshots/snap_00000010.h5', 'r+').attrs['schema_version'] = 99"
run "$prof" "$tmp/other" --from 0 --to 1 --out "$tmp/bad/p.h5"
check "another schema: 2" rc 2; check "another schema: one line" one_line_err; check "another schema: names the file" err_has "snap_00000010.h5"
check "bad inputs write nothing" test ! -e "$tmp/bad"
finish dns_profiles_cli
