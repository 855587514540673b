#!/usr/bin/env bash
# dns-profiles on the issue's size (issue 14 "Speed"): N synthetic snapshots of P particles (random positions
# in the lower two thirds of a 20 x 30 x 10 d_p channel, random velocities and forces) with a 128 x 192 x 64
# fluid (u, v, w, p: 50 MB per snapshot), timed by hyperfine against the same window's particle-only pass
# (--from/--to over a copy without /fluid) and for N/2 snapshots (linear cost). The data only needs the
# schema's shapes; what the analysis computes does not change its cost.
# usage: bench/dns-profiles-speed.sh BUILD_DIR [N=100] [P=4539] [WORK=/tmp/dns-profiles-speed]
# Last line: dns_profiles snapshots=N particles=P cells=128*192*64 s_window=S s_half=H s_per_snapshot=...
set -euo pipefail
build=$1 n=${2:-100} np=${3:-4539} work=${4:-/tmp/dns-profiles-speed}
prof=$build/dns/analysis/dns-profiles
rm -rf "$work"; mkdir -p "$work/run/snapshots"
echo 'name = "synthetic"' >"$work/run/scene.toml"
/usr/bin/python3 - "$work/run" "$n" "$np" <<'PY'
import sys, h5py, numpy as np
d, n, npart = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
dp = 1e-3; L = np.array([20 * dp, 30 * dp, 10 * dp]); cells = np.array([128, 192, 64])
rng = np.random.default_rng(1)
for s in range(n):
    step = 100 * (s + 1)
    with h5py.File(f"{d}/snapshots/snap_{step:08d}.h5", "w") as f:
        a = f.attrs
        a["schema_version"] = np.int64(1); a["time_s"] = 1e-3 * step; a["step"] = np.int64(step)
        a["domain_m"] = L; a["cells"] = cells.astype(np.int64); a["periodic"] = np.array([1, 0, 1], np.int64)
        a["gravity_m_s2"] = np.array([0, -9.81, 0]); a["fluid_density"] = 1000.0; a["fluid_viscosity"] = 0.122
        a["body_force_x"] = 675.0; a["provenance"] = "bench/dns-profiles-speed.sh"
        p = f.create_group("particles")
        def put(name, v, unit):
            p.create_dataset(name, data=v).attrs["unit"] = unit
        put("id", np.arange(npart, dtype=np.int64), "1"); put("fixed", (np.arange(npart) < 200).astype(np.uint8), "1")
        put("radius", np.full(npart, 0.5 * dp), "m"); put("density", np.full(npart, 2100.0), "kg/m^3")
        x = rng.random((npart, 3)) * L * np.array([1, 2 / 3, 1]); x[:, 1] = np.maximum(x[:, 1], 0.5 * dp)
        put("x", x, "m")
        for name, unit in (("u", "m/s"), ("omega", "1/s"), ("F_hydro", "N"), ("F_contact_normal", "N"),
                           ("F_contact_tangential", "N"), ("F_lubrication", "N"), ("F_gravity", "N"),
                           ("T_hydro", "N m"), ("T_contact", "N m")):
            put(name, rng.standard_normal((npart, 3)) * 1e-5, unit)
        g = f.create_group("fluid")
        for name, off in (("u", [0, .5, .5]), ("v", [.5, 0, .5]), ("w", [.5, .5, 0]), ("p", [.5, .5, .5])):
            ds = g.create_dataset(name, data=rng.standard_normal((cells[2], cells[1], cells[0])) * 1e-2)
            ds.attrs["unit"] = "Pa" if name == "p" else "m/s"; ds.attrs["offset_cells"] = np.array(off)
PY
t_end=$(/usr/bin/python3 -c "print(1e-3 * 100 * $n)") t_half=$(/usr/bin/python3 -c "print(1e-3 * 100 * ($n // 2))")
hyperfine --warmup 1 --runs 3 --export-json "$work/h.json" \
  "$prof $work/run --from 0 --to $t_end --out $work/p.h5" \
  "$prof $work/run --from 0 --to $t_half --out $work/p_half.h5"
/usr/bin/python3 - "$work/h.json" "$n" "$np" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]; n = int(sys.argv[2])
full, half = r[0]["median"], r[1]["median"]
print(f"dns_profiles snapshots={n} particles={sys.argv[3]} cells=128*192*64 s_window={full:.3f} "
      f"s_half={half:.3f} s_per_snapshot={full / n:.4f}")
PY
