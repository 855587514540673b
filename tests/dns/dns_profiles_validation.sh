#!/usr/bin/env bash
# Issue 14's validation on the coupled engine: the reduced sheared bed (datasets/scenes/sheared_bed_reduced.toml)
# run on 2 ranks to T_END (~9 min), dns-profiles over [T_FROM, T_END]. The x-balance residual
# (tau_residual_max_over_sigma_ref, between max(w, 0.68 y_ref) and L_y - w for the kernel half width w) falls
# as the kernel widens, the remainder of the markers' force moments beyond the second (docs/dns-profiles.md:
# 1.7 % at the paper's 1.5 d_p, 0.64 % at 2.5 d_p measured over [1.55, 1.8] s): below 3 % at 1.5 d_p and
# below 1 % (the issue's target) at 2.5 d_p. And p_p is linear in depth inside the bed (a straight line fits
# it to 1 % of its range).
# usage: dns_profiles_validation.sh BUILD_DIR SOURCE_DIR MPIRUN [T_FROM=1.0] [T_END=1.5] [KEEP_DIR]
set -u
build=$1 src=$2 mpirun=$3 t_from=${4:-1.0} t_end=${5:-1.5} keep=${6:-}
source "$src/tests/cli_lib.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=${keep:-$tmp}
steps=$(/usr/bin/python3 -c "print(round($t_end / 1e-3))")
(cd "$src/datasets/scenes" && "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$build/dns/run-dns" \
   sheared_bed_reduced.toml --out "$work/run" --set time.max_steps="$steps" --set output.snapshot_every=50 \
   --set output.progress_every=0 >"$work/run.log" 2>&1)
check "run-dns: the sheared bed to $t_end s" test -e "$work/run/checkpoint.h5"
run "$build/dns/analysis/dns-profiles" "$work/run" --from "$t_from" --to "$t_end" --out "$work/p.h5" \
    --csv "$work/p.csv" --plots "$work/plots" --blocks 2
check "dns-profiles: exit 0" rc 0
cat "$tmp/out"
run "$build/dns/analysis/dns-profiles" "$work/run" --from "$t_from" --to "$t_end" --out "$work/p_wide.h5" \
    --kernel-width-d-p 2.5
check "dns-profiles (2.5 d_p): exit 0" rc 0
/usr/bin/python3 - "$work/p.h5" "$work/p_wide.h5" <<'PY' >"$tmp/py.out" 2>&1
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1])
a = f.attrs
r = a["tau_residual_max_over_sigma_ref"]
r_wide = h5py.File(sys.argv[2]).attrs["tau_residual_max_over_sigma_ref"]
print(f"x-balance residual max {r:.4f} sigma_ref (kernel 1.5 d_p), {r_wide:.4f} (2.5 d_p)")
assert r < 0.03, "the x-balance closes within 3 % of sigma_ref at 1.5 d_p"
assert r_wide < 0.01, "the x-balance closes within 1 % of sigma_ref at 2.5 d_p"
y, pp = f["profile/y_m"][:], f["profile/p_p_pa"][:]
d, hp = a["d_p_m"], a["h_p_m"]
inside = (y > y[0] + 1.5 * d) & (y < hp - 2 * d)
c = np.polyfit(y[inside], pp[inside], 1)
dev = np.abs(np.polyval(c, y[inside]) - pp[inside]).max() / (pp[inside].max() - pp[inside].min())
print(f"p_p: straight-line deviation {dev:.4f} of its range over {inside.sum()} rows")
assert dev < 0.01, "p_p linear in depth inside the bed"
PY
echo $? >"$tmp/rc"
cat "$tmp/py.out"
check "closure and linear p_p" rc 0
finish dns_profiles_validation
