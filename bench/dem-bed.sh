#!/usr/bin/env bash
# dem-bed.sh: rheobed's DEM against LIGGGHTS 3.8 on the paper's settled bed (issue 6's benchmark).
#   bench/dem-bed.sh [--steps N] [--ranks R] [--bed FILE.h5] [--split x|z]
# Builds the paper's bed once (datasets/scenes/bed_paper.toml's 4339 mobile + 200 fixed spheres, d = 1 mm,
# rho = 2100 kg/m^3, 20 x 30(50) x 10 d_p, but settled with the benchmark's own law; cached in
# build/release/bench-data/bed_paper_hertz.h5), then runs N steps of the settled bed with both codes on the
# same particles and step: Hertz material law (E = 1e8 Pa, nu = 0.3) with tangential history, mu_f = 0.15,
# e = 0.97, dt = 2e-6 s, gravity, no lubrication. Fails if the codes end with different contact counts
# (then they did not run the same resting bed).
# Both codes run on R ranks split in x (--split z: rheobed in z-slabs, the fluid's decomposition, which on
# this bed's 10 d_p span gives twice the ghost layers).
# Also reported: rheobed with its adaptive collision-time law and with lubrication on (their extra cost).
# Timing: rheobed's loop time = wall time of N steps minus that of 1 step (start-up and outputs);
# LIGGGHTS's own "Loop time". The codes run in turn, three times; medians. Installs liggghts from Debian
# if missing (idempotent).
# Last line: dem_bed particles=N ranks=R rheobed_particle_steps_per_s=X liggghts_particle_steps_per_s=Y ratio=X/Y
set -euo pipefail
steps=4000 ranks=1 bed="" split=x
while (($#)); do
  case $1 in
    --steps) steps=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    --bed) bed=$2; shift 2 ;;
    --split) split=$2; shift 2 ;;
    *) echo "dem-bed.sh: unknown option $1 (expected --steps N, --ranks R, --bed FILE, --split x|z)" >&2; exit 2 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$root/build/release
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
if ! command -v liggghts >/dev/null; then
  sudo_cmd=(); [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends liggghts >/dev/null
fi
[[ -x $bin/dns/run-dns ]] || { cmake --preset release >/dev/null && cmake --build --preset release --target run-dns; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [[ -z $bed ]]; then
  # The bed is settled with the benchmark's own contact law (Hertz, E = 1e8 Pa, dt = 2e-6 s): a bed settled
  # with another law (the adaptive one of bed_paper.toml) is not at rest under this one, and LIGGGHTS, which
  # starts without contact history, sees it spring apart and then runs a nearly contact-free gas (measured:
  # 24 170 -> 996 contacts within 1000 steps, and 2.2x the throughput of the resting bed).
  bed=$bin/bench-data/bed_paper_hertz.h5
  if [[ ! -s $bed ]]; then
    mkdir -p "$bin/bench-data"
    echo "# settling the paper's bed with the benchmark's Hertz law (once, ~75 s)"
    sed -e 's/^name = .*/name = "bed_paper_hertz"/' -e 's/^dt_s = .*/dt_s = 2e-6/' \
      -e 's/^normal = .*/normal = "hertz"\nyoungs_modulus_pa = 1e8\npoisson_ratio = 0.3/' \
      -e 's/^progress_every = .*/progress_every = 0/' "$root/datasets/scenes/bed_paper.toml" >"$work/bed_hertz.toml"
    "$bin/dns/run-dns" "$work/bed_hertz.toml" --out "$work/gen" >/dev/null
    cp "$work/gen/bed.h5" "$bed"
  fi
fi
cp "$bed" "$work/bed.h5"
# The bed for LIGGGHTS (atom_style granular: id type diameter density x y z; type 2 = fixed) and its box.
read -r n lx ly lz phi < <(/usr/bin/python3 - "$work/bed.h5" "$work/bed.data" <<'PY'
import h5py, sys, numpy as np
f = h5py.File(sys.argv[1]); p = f["particles"]; x = p["x"][:]; r = p["radius"][:]; rho = p["density"][:]
fixed = p["fixed"][:]; lx, ly, lz = f.attrs["domain_m"]
top = np.quantile(x[:, 1] + r, 0.99); y0, y1 = 3 * 2 * r.max(), top - 2 * 2 * r.max()
lo = np.clip(y0 - x[:, 1], -r, r); hi = np.clip(y1 - x[:, 1], -r, r)
phi = np.sum(np.pi * (r**2 * (hi - lo) - (hi**3 - lo**3) / 3)) / (lx * lz * (y1 - y0))
with open(sys.argv[2], "w") as o:
    o.write("rheobed bed\n\n%d atoms\n2 atom types\n\n0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n\nAtoms\n\n" % (len(r), lx, ly, lz))
    for i in range(len(r)):
        o.write("%d %d %.17g %.17g %.17g %.17g %.17g\n" % (i + 1, 2 if fixed[i] else 1, 2 * r[i], rho[i], *x[i]))
print(len(r), lx, ly, lz, phi)
PY
)
cells_x=$(/usr/bin/python3 -c "print(round($lx/1e-3))") cells_y=$(/usr/bin/python3 -c "print(round($ly/1e-3))")
cells_z=$(/usr/bin/python3 -c "print(round($lz/1e-3))")
echo "# bed: $n spheres, box $lx x $ly x $lz m, solid fraction $phi away from the walls; $steps steps"

scene() {  # scene NAME STEPS NORMAL LUBRICATION_VISCOSITY
  cat >"$work/$1.toml" <<TOML
name = "$1"
[domain]
cells = [$cells_x, $cells_y, $cells_z]
spacing_m = 1e-3
boundaries = ["periodic", "wall", "periodic"]
[time]
dt_s = 2e-6
max_steps = $2
[particles]
initial = "bed.h5"
[dem]
normal = "$3"
restitution = 0.97
collision_time_s = 4e-4
youngs_modulus_pa = 1e8
poisson_ratio = 0.3
friction = 0.15
lubrication_viscosity_pa_s = $4
lubrication_range_m = 1e-4
split_axis = "$split"
[output]
series_every = 0
snapshot_every = 0
checkpoint_every = 0
progress_every = 0
TOML
}
seconds() {  # seconds SCENE: wall time of one run-dns
  local t0 t1
  t0=$(date +%s.%N)
  if ((ranks > 1)); then
    mpirun --oversubscribe -np "$ranks" "$bin/dns/run-dns" "$work/$1.toml" --out "$work/out_$1" >"$work/$1.log"
  else
    "$bin/dns/run-dns" "$work/$1.toml" --out "$work/out_$1" >"$work/$1.log"
  fi
  t1=$(date +%s.%N)
  /usr/bin/python3 -c "print($t1 - $t0)"
}
once() {  # once NORMAL LUBRICATION: particle-steps/s of one rheobed measurement (N steps minus 1 step)
  scene one 1 "$1" "$2"
  scene many "$steps" "$1" "$2"
  local t1 tn
  t1=$(seconds one) tn=$(seconds many)
  sed -n 's/.* \([0-9]*\) contacts, .*/\1/p' "$work/many.log" | tail -1 >"$work/contacts_$1_$2"
  /usr/bin/python3 -c "print($n * ($steps - 1) / max($tn - $t1, 1e-9))"
}
median() { printf '%s\n' "$@" | sort -g | sed -n "$(( ($# + 1) / 2 ))p"; }

cat >"$work/in.bed" <<LIG
atom_style granular
atom_modify map array
boundary p f p
newton off
communicate single vel yes
units si
processors $ranks 1 1
read_data bed.data
neighbor 1e-4 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 1e8 1e8
fix m2 all property/global poissonsRatio peratomtype 0.3 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 2 0.97 0.97 0.97 0.97
fix m4 all property/global coefficientFriction peratomtypepair 2 0.15 0.15 0.15 0.15
pair_style gran model hertz tangential history
pair_coeff * *
timestep 2e-6
fix wall0 all wall/gran model hertz tangential history primitive type 1 yplane 0.0
fix wall1 all wall/gran model hertz tangential history primitive type 1 yplane $ly
group mobile type 1
fix integr mobile nve/sphere
fix grav all gravity 9.81 vector 0.0 -1.0 0.0
compute cn all contact/atom
compute contacts all reduce sum c_cn
thermo_style custom step atoms c_contacts
thermo $steps
run $steps
LIG
liggghts_once() {
  if ((ranks > 1)); then
    (cd "$work" && mpirun --oversubscribe -np "$ranks" liggghts -in in.bed -log log.lammps >"$work/lig.out" 2>&1)
  else
    (cd "$work" && liggghts -in in.bed -log log.lammps >"$work/lig.out" 2>&1)
  fi
  loop=$(sed -n 's/^Loop time of \([0-9.e+-]*\) on.*/\1/p' "$work/lig.out" | tail -1)
  [[ -n $loop ]] || { echo "dem-bed.sh: LIGGGHTS failed:" >&2; tail -5 "$work/lig.out" >&2; exit 1; }
  # contact/atom counts each pair contact on both spheres
  awk -v s="$steps" '$1 == s && NF == 3 { printf "%d\n", $3 / 2 }' "$work/lig.out" | tail -1 >"$work/contacts_liggghts"
  /usr/bin/python3 -c "print($n * $steps / $loop)"
}
# The two codes in turn, three times (the machine is shared and its speed drifts): medians of 3.
rh=() lig=() ad=() lu=()
for k in 1 2 3; do
  rh+=("$(once hertz 0)")
  lig+=("$(liggghts_once)")
  ad+=("$(once adaptive 0)")
  lu+=("$(once hertz 1e-3)")
done
rheobed=$(median "${rh[@]}") adaptive=$(median "${ad[@]}") lubricated=$(median "${lu[@]}")
liggghts_rate=$(median "${lig[@]}")
ratio=$(/usr/bin/python3 -c "print('%.3f' % ($rheobed / $liggghts_rate))")
# Both codes must have run the same resting bed: the contacts at the end agree (rheobed's count includes
# the few sphere-wall contacts, LIGGGHTS's does not).
c_rh=$(cat "$work/contacts_hertz_0") c_lig=$(cat "$work/contacts_liggghts")
printf '# contacts after %d steps: rheobed %s, LIGGGHTS %s\n' "$steps" "$c_rh" "$c_lig"
/usr/bin/python3 -c "import sys; sys.exit(abs($c_rh - $c_lig) > 0.03 * $c_rh)" || {
  echo "dem-bed.sh: the two codes ended with different contact counts ($c_rh, $c_lig): not the same bed at rest" >&2
  exit 1
}
printf '# runs (particle-steps/s, in turn): rheobed %s; LIGGGHTS %s\n' \
  "$(printf '%.3g ' "${rh[@]}")" "$(printf '%.3g ' "${lig[@]}")"
printf '# rheobed (%d rank(s), %s-slabs): Hertz material law %.3g, adaptive law %.3g, Hertz + lubrication %.3g particle-steps/s\n' \
  "$ranks" "$split" "$rheobed" "$adaptive" "$lubricated"
printf '# LIGGGHTS 3.8 (%d rank(s)): %.3g particle-steps/s (median of 3)\n' "$ranks" "$liggghts_rate"
printf 'dem_bed particles=%d ranks=%d rheobed_particle_steps_per_s=%.4g liggghts_particle_steps_per_s=%.4g ratio=%s\n' \
  "$n" "$ranks" "$rheobed" "$liggghts_rate" "$ratio"
