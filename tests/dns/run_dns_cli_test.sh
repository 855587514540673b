#!/usr/bin/env bash
# Command-line contract of run-dns: bad scenes exit 2 with one line, --print-scene, outputs, SIGTERM
# checkpoints, an interrupted checkpoint write leaves the previous checkpoint intact, restart.
# usage: run_dns_cli_test.sh BUILD_DIR SOURCE_DIR MPIRUN
set -u
build=$1 src=$2 mpirun=$3
dns=$build/dns/run-dns
source "$src/tests/cli_lib.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
scene() { sed "$1" "$src/datasets/scenes/couette.toml" >"$tmp/$2.toml"; }

run "$dns" --help;                                                  check "help exits 0" rc 0
run "$dns" "$src/datasets/scenes/poiseuille.toml" --print-scene;   check "print-scene exits 0" rc 0
check "print-scene shows defaults" grep -q "max_dt_s" "$tmp/out"

scene 's/viscosity_pa_s = 1e-3/viscosity_pa_s = -1e-3/' negvisc
run "$dns" "$tmp/negvisc.toml" --out "$tmp/o";   check "negative viscosity: 2" rc 2; check "negative viscosity: one line" one_line_err
check "negative viscosity: names key" err_has "fluid.viscosity_pa_s"
scene 's/cells = \[4, 32, 4\]/cells = [4, 0, 4]/' zero
run "$dns" "$tmp/zero.toml" --out "$tmp/o";      check "zero cells: 2" rc 2; check "zero cells: names key" err_has "domain.cells"
scene 's/viscosity_pa_s/viscocity_pa_s/' typo
run "$dns" "$tmp/typo.toml" --out "$tmp/o";      check "unknown key: 2" rc 2; check "unknown key: hint" err_has "did you mean 'viscosity_pa_s'"
scene 's/cells = \[4, 32, 4\]/cells = [4, 32, 3]/' odd
run "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$tmp/odd.toml" --out "$tmp/o"
check "cells not divisible by ranks: 2" rc 2; check "not divisible: says so" err_has "not divisible by the 2 MPI ranks"
scene 's/diffusion = "crank-nicolson"/diffusion = "explicit"/' explicit
run "$dns" "$tmp/explicit.toml" --out "$tmp/o"; check "explicit past viscous limit: 2" rc 2
check "explicit: states the limit" err_has "exceeds the explicit viscous limit"
check "no output for bad scenes" test ! -e "$tmp/o"

# A run and its outputs.
run "$dns" "$src/datasets/scenes/couette.toml" --out "$tmp/run"
check "couette runs" rc 0
for f in series.h5 checkpoint.h5 scene.toml snapshots.xmf; do check "output $f" test -s "$tmp/run/$f"; done
check "snapshots written" test -s "$tmp/run/snapshots/snap_00000600.h5"
check "xdmf lists the snapshots" grep -q "snap_00000600.h5:/fluid/u" "$tmp/run/snapshots.xmf"
check "couette exact" /usr/bin/python3 -c "
import h5py, numpy as np, sys
f = h5py.File('$tmp/run/snapshots/snap_00000600.h5'); u = f['fluid/u'][...]
y = (np.arange(32) + 0.5) / 32
sys.exit(0 if np.max(np.abs(u[0, :, 0] - 0.01 * y)) < 1e-14 and f.attrs['step'] == 600 else 1)"

# SIGTERM: checkpoint at the end of the step, exit 128 + 15 (base/program.hpp); then restart to the end.
sed 's/^end_time_s = .*/end_time_s = 1.0e9/; s/cells = \[4, 32, 4\]/cells = [16, 64, 16]/' \
  "$src/datasets/scenes/couette.toml" >"$tmp/long.toml"
wait_for() {  # wait_for FILE SECONDS: until FILE exists (the run is inside its time loop by then)
  local n=0
  while [ ! -e "$1" ] && [ $n -lt $(($2 * 10)) ]; do sleep 0.1; n=$((n + 1)); done
}
"$dns" "$tmp/long.toml" --out "$tmp/long" >"$tmp/long.out" 2>&1 &
pid=$!
wait_for "$tmp/long/scene.toml" 60
sleep 1
kill -TERM $pid
wait $pid
echo $? >"$tmp/rc"
check "SIGTERM: exit 143" rc 143
check "SIGTERM: says stopped" grep -q "stopped by signal" "$tmp/long.out"
check "SIGTERM: checkpoint" test -s "$tmp/long/checkpoint.h5"

# Checkpoints every step, killed with SIGKILL at a random moment: the last complete checkpoint survives.
sed 's/checkpoint_every = 0//; s/\[output\]/[output]\ncheckpoint_every = 1/' "$tmp/long.toml" >"$tmp/kill.toml"
grep -q "checkpoint_every = 1" "$tmp/kill.toml" || printf '[output]\ncheckpoint_every = 1\n' >>"$tmp/kill.toml"
"$dns" "$tmp/kill.toml" --out "$tmp/kill" >/dev/null 2>&1 &
pid=$!
wait_for "$tmp/kill/checkpoint.h5" 60
sleep 1.5
kill -KILL $pid
wait $pid 2>/dev/null
h5_readable() { h5ls "$1" >/dev/null 2>&1; }
check "killed mid-run: checkpoint readable" h5_readable "$tmp/kill/checkpoint.h5"
step=$(/usr/bin/python3 -c "import h5py; import numpy as np; print(int(np.asarray(h5py.File('$tmp/kill/checkpoint.h5').attrs['step']).reshape(-1)[0]))")
sed "s/end_time_s = 1.0e9/max_steps = $((step + 2))/" "$tmp/kill.toml" >"$tmp/resume.toml"
run "$dns" "$tmp/resume.toml" --out "$tmp/resume" --restart "$tmp/kill/checkpoint.h5"
check "restart from the surviving checkpoint" rc 0
check "restart continued to step+2" grep -q "at step $((step + 2))," "$tmp/out"

# Dry particle scenes: bed generation reproduces the bundled bed bit for bit (same rank count), the bed
# loads with its contact history and stays at rest.
run "$dns" "$src/datasets/scenes/bed_reduced.toml" --out "$tmp/bed"
check "bed generation exits 0" rc 0
check "bed.h5 written" test -s "$tmp/bed/bed.h5"
check "bed reproduces datasets/scenes/bed_reduced.h5 bit for bit" h5diff "$tmp/bed/bed.h5" "$src/datasets/scenes/bed_reduced.h5" /particles /particles
check "bed contact history reproduced" h5diff "$tmp/bed/bed.h5" "$src/datasets/scenes/bed_reduced.h5" /dem /dem
sed 's/max_steps = 10000/max_steps = 2000/' "$src/datasets/scenes/bed_reduced_rest.toml" >"$tmp/rest.toml"
cp "$src/datasets/scenes/bed_reduced.h5" "$tmp/bed_reduced.h5"  # initial = "bed_reduced.h5", beside the scene
run "$dns" "$tmp/rest.toml" --out "$tmp/rest"
check "bed at rest exits 0" rc 0
# (the kinetic energy of a resting bed rings at ~1e-14 J; a pop would bring ~1e-9 J, the elastic scale N m g 1e-3 R)
check "bed stays at rest (max speed < 1 mm/s, kinetic energy < 1e-12 J, contacts kept)" /usr/bin/python3 -c "
import h5py, sys
f = h5py.File('$tmp/rest/series.h5'); ke = f['kinetic_energy_j'][:]; c = f['contacts'][:]; v = f['max_speed_m_s'][:]
sys.exit(0 if v.max() < 1e-3 and ke.max() < 1e-12 and c.min() >= 0.99 * c[0] else 1)"
check "particle snapshots + xdmf" test -s "$tmp/rest/particles.xmf"
check "snapshot has /particles/F_contact_normal" bash -c "h5ls '$tmp/rest/snapshots/snap_00002000.h5/particles' | grep -q F_contact_normal"
# On 2 ranks (z-slabs): the bed generation repeats bit for bit, matches the 1-rank bed statistically, and
# the resting bed restarts from a 2-rank checkpoint bit for bit.
run "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$src/datasets/scenes/bed_reduced.toml" --out "$tmp/bed2"
check "bed generation on 2 ranks exits 0" rc 0
check "2-rank bed records its distribution" bash -c "h5dump -a /dem/rank_counts '$tmp/bed2/bed.h5' | grep -q '(0): [0-9]*, [0-9]*'"
run "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$src/datasets/scenes/bed_reduced.toml" --out "$tmp/bed2b"
check "2-rank bed repeats bit for bit" h5diff "$tmp/bed2/bed.h5" "$tmp/bed2b/bed.h5" /particles /particles
# The statistics of two random packings: the solid fraction within 0.01 and the mean height of the spheres
# within 0.15 d_p (the highest sphere is a single rattler, no statistic: after the k_n-floor fix of issue 13
# the tops differed by 0.32 d_p while the fractions agreed to 0.002).
check "2-rank bed: solid fraction and mean height within 0.01 and 0.15 d_p of the 1-rank bed" /usr/bin/python3 -c "
import h5py, numpy as np, sys
def stats(f):
    h = h5py.File(f); x = h['particles/x'][:]; r = h['particles/radius'][:]
    top = (x[:, 1] + r).max(); y0, y1 = 2.5e-3, top - 2e-3; v = 0.0
    for (y, R) in zip(x[:, 1], r):
        lo, hi = max(y0 - y, -R), min(y1 - y, R)
        if hi > lo: v += np.pi * (R * R * (hi - lo) - (hi**3 - lo**3) / 3)
    return v / (10e-3 * 5e-3 * (y1 - y0)), x[:, 1].mean()
(p1, t1), (p2, t2) = stats('$tmp/bed/bed.h5'), stats('$tmp/bed2/bed.h5')
print(p1, t1, p2, t2); sys.exit(0 if abs(p1 - p2) < 0.01 and abs(t1 - t2) < 0.15e-3 else 1)"
sed -e 's/max_steps = 10000/max_steps = 400/' -e 's/checkpoint_every = .*/checkpoint_every = 200/' "$src/datasets/scenes/bed_reduced_rest.toml" >"$tmp/rest2.toml"
grep -q checkpoint_every "$tmp/rest2.toml" || sed -i 's/^\[output\]/[output]\ncheckpoint_every = 200/' "$tmp/rest2.toml"
run "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$tmp/rest2.toml" --out "$tmp/rest2"
check "resting bed on 2 ranks exits 0" rc 0
sed -e 's/max_steps = 400/max_steps = 200/' "$tmp/rest2.toml" >"$tmp/rest2h.toml"
run "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$tmp/rest2h.toml" --out "$tmp/rest2h"
run "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$tmp/rest2.toml" --out "$tmp/rest2r" --restart "$tmp/rest2h/checkpoint.h5"
check "2-rank restart exits 0" rc 0
check "2-rank restart continues bit for bit" h5diff "$tmp/rest2/checkpoint.h5" "$tmp/rest2r/checkpoint.h5" /particles /particles
# Whether the series has its first row and whether the last step still needs a snapshot are rank 0's word
# (the series and the checkpoint's snapshot list are read there; the particle figures are collective): a
# restart on 2 ranks, one with nothing left to run included, must not leave a rank waiting in a collective.
run timeout 120 "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$tmp/rest2.toml" --out "$tmp/rest2n" --restart "$tmp/rest2/checkpoint.h5"
check "2-rank restart of a finished run returns" rc 0

# --set overrides a key and the resolved scene records it; a bad override is one line naming it.
run "$dns" "$src/datasets/scenes/couette.toml" --set time.max_steps=3 --set 'name="overridden"' --print-scene
check "--set exits 0" rc 0
check "--set recorded in the resolved scene" grep -q "max_steps = 3" "$tmp/out"
run "$dns" "$src/datasets/scenes/couette.toml" --set time.max_step=3 --out "$tmp/o"
check "--set unknown key: 2" rc 2; check "--set unknown key: hint" err_has "did you mean 'max_steps'"
run "$dns" "$src/datasets/scenes/couette.toml" --set time.max_steps --out "$tmp/o"
check "--set without a value: 2" rc 2; check "--set without a value: names --set" err_has "--set"

# Particles in a fluid (the reduced sheared bed, coupled by immersed boundaries): 3 steps on 1 and 2 ranks
# write particle snapshots with the step-averaged forces and agree (the DEM replicated, markers split):
# to 1e-10 of the largest speed here (measured 1.2e-11: the bed's stiff resting contacts amplify the
# round-off of the slab sums; four spheres agree to 1.4e-13 over 100 steps, test_mpi.cpp).
run "$dns" "$src/datasets/scenes/sheared_bed_reduced.toml" --set time.max_steps=3 --out "$tmp/sheared"
check "coupled scene runs" rc 0
check "coupled: says particles and contacts" grep -q "445 particles" "$tmp/out"
check "coupled: particle snapshot + xdmf" test -s "$tmp/sheared/particles.xmf"
check "coupled: snapshot has F_hydro" bash -c "h5ls '$tmp/sheared/snapshots/snap_00000003.h5/particles' | grep -q F_hydro"
# The last step a snapshot step (snapshot_every = 3): rank 0 alone used to know it was written, and the other
# rank waited in the final snapshot's gather for ever (timeout: a hang fails, it does not block the suite).
run timeout 300 "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$dns" "$src/datasets/scenes/sheared_bed_reduced.toml" \
  --set time.max_steps=3 --set output.snapshot_every=3 --out "$tmp/sheared2"
check "coupled scene on 2 ranks runs (and ends after a snapshot step)" rc 0
check "coupled: /contacts in the snapshot" bash -c "h5ls '$tmp/sheared2/snapshots/snap_00000003.h5/contacts' | grep -q F_normal"
check "coupled: 2 ranks agree with 1 to 1e-10 of the largest speed" /usr/bin/python3 -c "
import h5py, numpy as np, sys
a = h5py.File('$tmp/sheared/snapshots/snap_00000003.h5')['particles']
b = h5py.File('$tmp/sheared2/snapshots/snap_00000003.h5')['particles']
du = np.abs(a['u'][...] - b['u'][...]).max(); dx = np.abs(a['x'][...] - b['x'][...]).max()
umax = np.abs(a['u'][...]).max()
print('2 vs 1 rank: dx', dx, 'du', du, 'umax', umax)
sys.exit(0 if umax > 0 and du <= 1e-10 * umax and dx <= 1e-15 else 1)"

# The key reference is generated from the schema tables (base/config.hpp): docs/scene-keys.md must be the
# current one (regenerate: run-dns --scene-reference > docs/scene-keys.md).
"$dns" --scene-reference >"$tmp/keys.md"
check "docs/scene-keys.md is current" cmp -s "$tmp/keys.md" "$src/docs/scene-keys.md"

# render-frames reads a snapshot that run-dns wrote (the one particle-snapshot schema, base/).
ren=$build/reconstruct/render-frames
if [ -x "$ren" ]; then
  run "$ren" --out "$tmp/frames_from_dns" --bursts 2 --frames-per-burst 2 --width 200 --height 120 \
    --snapshot "$tmp/rest/snapshots/snap_00002000.h5"
  check "render-frames renders a run-dns snapshot" rc 0
  check "frames from the snapshot" test -s "$tmp/frames_from_dns/frame_001_01.tif"
  check "their truth names the snapshot" grep -q snap_00002000.h5 "$tmp/frames_from_dns/truth.json"
fi

finish
