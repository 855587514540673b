#!/usr/bin/env bash
# The closed loop (scripts/closed_loop.sh; docs/closed-loop.md) on the bundled reduced sheared bed, whose base
# is static: frames rendered from 8 of its 11 DNS snapshots (the demo's), reconstruct-images on them, against
# the DNS's own coarse-grained profile of the same snapshots. The truth is the DNS's: its φ is the spheres' exact volume
# under the kernel and its fluid the resolved field, neither of which the image method's grey levels, PIV or
# Couette–Poiseuille reconstruction share.
# usage: closed_loop_test.sh BUILD_DIR SOURCE_DIR
set -u
build=$1 src=$2
source "$src/tests/cli_lib.sh"

RHEOBED_BIN=$build run bash "$src/scripts/closed_loop.sh" "$tmp/cl" --bursts 8 \
  reduced="$src/datasets/dns/sheared_bed_reduced/reduced"
check "closed_loop.sh: exit 0" rc 0
rc 0 || cat "$tmp/err"
for f in rows.csv bias_vs_J.csv bias_vs_J.md bias_vs_J.png measured_fluid/bias_vs_J.csv fit_image_vs_dns.csv \
         fit_dns_particle_rate.json fit_image_drag_coupled.json drag_coupled/bias_vs_J.csv \
         reduced/image.json reduced/measured_fluid.csv; do
  check "closed_loop.sh: writes $f" test -s "$tmp/cl/$f"
done
/usr/bin/python3 - "$tmp/cl" <<'PY' >"$tmp/py.out" 2>&1
import csv, json, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/rows.csv")))
J = [float(r["J_dns"]) for r in rows]
# The static base reaches the quasi-static limit: rows from below 1e-4 to above 1e-1 (the narrowed bed's
# runs, which creep to the floor, reach 1.6e-3 only).
assert min(J) < 1e-4 and max(J) > 1e-1, (min(J), max(J))
# With a static base, A_c is the grey level where phi = phi_c holds, and phi is right in the dense rows
# (J < 1e-2; measured medians -0.025, +0.036, +0.005). Above, phi falls from 0.6 to 0 over 1.5 d_p and the
# DNS's kernel (1.5 d_p half width) against the image's 0.5 d_p bins differ by +-0.1 row by row: not checked.
# Mutation tried: phi_c in the rendered experiment.toml raised by 15 % (closed_loop.sh): this fails.
for r in csv.DictReader(open(d + "/bias_vs_J.csv")):
    if float(r["J_to"]) <= 1e-2:
        assert abs(float(r["phi_median"])) < 0.06, ("phi", r["J_from"], r["phi_median"])
# Given the DNS's fluid as the measured fluid, the mixture stress is the DNS's within 1 % in every decade
# (measured: +0.1 %). Mutation tried: the measured profile with the rows within a kernel half width of h_p
# and of the top wall kept (closed_loop.sh given dns_with_fluid.csv): -9.2 %, this fails.
for r in csv.DictReader(open(d + "/measured_fluid/bias_vs_J.csv")):
    assert abs(float(r["tau_median"])) < 0.01, ("tau, measured fluid", r["J_from"], r["tau_median"])
# ... and G is the run's driving force (F = 675 N/m^3).
g = json.load(open(d + "/reduced/image_measured_fluid.json"))["dpdx_pa_m"]
assert abs(g + 675) < 0.01 * 675, g
# Without it, the Couette-Poiseuille fluid from Q_f with u_f(h_p) = u_p,in (the top beads' velocity, slower
# than the fluid at h_p) over-predicts tau: the method's known bias, measured +26 ... +29 %.
for r in csv.DictReader(open(d + "/bias_vs_J.csv")):
    assert 0.1 < float(r["tau_median"]) < 0.5, ("tau", r["J_from"], r["tau_median"])
# The drag-coupled fluid (processing.fluid_model = "drag-coupled"; rheology/drag_coupled.hpp) from the same
# frames and Q_f, without the DNS's fluid: Brinkman's equation with van der Hoef et al.'s published drag of the
# image's phi and u_p lets the fluid stream through the top layer, and tau is the DNS's within 2 % in every
# decade (measured -0.3 ... -0.1 %), G within 2 % of F (measured -678.7), u_f(h_p) within 10 % of the DNS
# fluid's at the image's h_p (measured 14.94 against 15.03 mm/s, -0.6 %; with the interface detector before
# 2026-12-25, whose h_p sat 0.26 mm lower on its window's edge, 10.5 against 11.8: -11 %, this fails).
# Mutation tried: fluid_model left at the paper's (closed_loop.sh without the variant's key): tau +26 %,
# this fails.
for r in csv.DictReader(open(d + "/drag_coupled/bias_vs_J.csv")):
    assert abs(float(r["tau_median"])) < 0.02, ("tau, drag-coupled", r["J_from"], r["tau_median"])
s = json.load(open(d + "/reduced/image_drag_coupled.json"))
assert s["fluid_drag_coupled"] == 1 and abs(s["dpdx_pa_m"] + 675) < 0.02 * 675, s["dpdx_pa_m"]
fl = [l for l in open(d + "/reduced/dns_with_fluid.csv") if not l.startswith("#")]
fr = list(csv.DictReader(fl))
ys, uf = [float(r["y_m"]) for r in fr], [float(r["u_f_m_s"]) for r in fr]
i = next(k for k in range(1, len(ys)) if ys[k] >= s["h_p_m"])
u_dns = uf[i - 1] + (s["h_p_m"] - ys[i - 1]) / (ys[i] - ys[i - 1]) * (uf[i] - uf[i - 1])
assert abs(s["u_f_in_m_s"] / u_dns - 1) < 0.1 and s["u_p_in_m_s"] < 2e-3, (s["u_f_in_m_s"], u_dns, s["u_p_in_m_s"])
# The image method finds no static bin in the creeping base with 8 bursts: h_s_m is null, not a bin's
# height (mutation tried: the lowest bin reported, as before 2026-12-24: this fails).
s = json.load(open(d + "/reduced/image.json"))
assert s["a_c_static_bed"] == 0 and s["h_s_m"] is None, (s["a_c_static_bed"], s["h_s_m"])
# The particles' rate is compared (the image method measures only it).
assert "gamma_dot_p_1_s_dns" in rows[0] and "gamma_dot_p_median" in open(d + "/bias_vs_J.csv").readline()
print("ok")
PY
check "closed loop: static-base bed (python checks)" grep -q '^ok$' "$tmp/py.out"
grep -q '^ok$' "$tmp/py.out" || cat "$tmp/py.out"
# The static criterion as a strain over the observation (processing.observation_s; dns-profiles' criterion):
# the same 8 bursts' frames with the window's 0.45 s given find the static base that the displacement per
# frame misses (the base creeps at 0.01-0.06 px per frame): h_s within 1 d_p of the DNS's (measured 5.64
# against 5.95 mm), A_c from the static bed. Mutations tried: observation_s ignored by the analysis (the
# displacement criterion): h_s null, this fails; the search starting at the floor's bin (0.64 mm, which
# reads the wall's rows: 0.047 px per frame) instead of above the layer on the floor: h_s null, this fails.
run "$build/reconstruct/render-frames" --preset dns --snapshot "$tmp"/cl/reduced/selected/snapshots/snap_*.h5 \
  --bursts 8 --out "$tmp/strain_frames"
check "render-frames --preset dns (8 bursts): exit 0" rc 0
run "$build/reconstruct/reconstruct-images" --frames "$tmp/strain_frames" \
  --meta "$tmp/strain_frames/experiment.toml" --set processing.observation_s=0.45 \
  --out "$tmp/strain.h5" --summary "$tmp/strain.json"
check "reconstruct-images with processing.observation_s: exit 0" rc 0
check "the strain criterion finds the static base within 1 d_p of the DNS's" /usr/bin/python3 -c "
import json, sys
s = json.load(open('$tmp/strain.json'))
h = [float(l.split('=')[1]) for l in open('$tmp/cl/reduced/dns.csv') if l.startswith('# scalar h_s_m=')][0]
sys.exit(0 if s['h_s_m'] is not None and abs(s['h_s_m'] - h) < 1e-3 and s['a_c_static_bed'] == 1 else 1)"
# With 4 bursts the floor's bin reads static and A_c's window below it is cut by the floor: the rule of
# reconstruct's analysis.cpp takes A_c from below h_c instead, and phi stays right. Mutation tried: the rule
# removed (A_c from the cut window, 0.81): phi is 0.86-0.97 high, fit-rheology finds no point below
# J = 0.01 and closed_loop.sh exits 2: this fails.
RHEOBED_BIN=$build run bash "$src/scripts/closed_loop.sh" "$tmp/cl4" --bursts 4 \
  reduced="$src/datasets/dns/sheared_bed_reduced/reduced"
check "closed_loop.sh, 4 bursts: exit 0" rc 0
/usr/bin/python3 - "$tmp/cl4" <<'PY' >"$tmp/py4.out" 2>&1
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/reduced/image.json"))
assert s["a_c_static_bed"] == 0 and s["a_c_bottom_m"] > 2e-3, (s["a_c_static_bed"], s["a_c_bottom_m"])
for r in csv.DictReader(open(d + "/bias_vs_J.csv")):
    if float(r["J_to"]) <= 1e-2:
        assert abs(float(r["phi_median"])) < 0.06, ("phi", r["J_from"], r["phi_median"])
print("ok")
PY
check "closed loop, 4 bursts: A_c from below h_c, phi right" grep -q '^ok$' "$tmp/py4.out"
grep -q '^ok$' "$tmp/py4.out" || cat "$tmp/py4.out"
# The narrowed bed's Re8 (bundled reduced run; its particles carry ~15 % of the flow): the rendered
# experiment's Q_f is the fluid's flux (render-frames --preset dns takes the spheres' volume flux off the
# cells' mean u), so the drag-coupled fluid finds G within 3 % of F = 1494 N/m^3 (measured -1510.1) and
# the Couette-Poiseuille one stays 10-25 % above (measured -1744). Mutation tried: the mixture's flux as
# Q_f (render.cpp as before 2026-12-24): drag-coupled G -1848 (+24 %), this fails.
RHEOBED_BIN=$build run bash "$src/scripts/closed_loop.sh" "$tmp/re8" --bursts 8 \
  Re8="$src/datasets/dns/paper_narrow/match_re/Re8/reduced" Re33="$src/datasets/dns/paper_narrow/match_re/Re33/reduced"
check "closed_loop.sh, narrowed Re8 and Re33: exit 0" rc 0
/usr/bin/python3 - "$tmp/re8" <<'PY' >"$tmp/py8.out" 2>&1
import json, sys
d = sys.argv[1]
def body_force(run):  # the DNS's driving force F [N/m^3], from its profile
    for line in open(d + "/" + run + "/dns.csv"):
        if line.startswith("# scalar body_force_x_n_m3="):
            return float(line.split("=")[1])
F = body_force("Re8")
g = json.load(open(d + "/Re8/image_drag_coupled.json"))["dpdx_pa_m"]
assert abs(-g / F - 1) < 0.03, ("drag-coupled G", g)
g = json.load(open(d + "/Re8/image.json"))["dpdx_pa_m"]
assert 0.10 < -g / F - 1 < 0.25, ("Couette-Poiseuille G", g)
# Re33 creeps to the floor with h_c at 2.3 mm: A_c's window below h_c starts 1.5 d_p above the wall (its
# layer of fixed spheres is not the bed), and phi is right above J = 0.01 (median of Re33's rows there,
# measured +0.01; G drag-coupled -5843 against F = 5977). Mutation tried: the window left at [h_c - 2 d_p,
# h_c] = [0.3, 2.3] mm: phi +0.13, G -6621 (+11 %): this fails.
import csv, statistics
s33 = json.load(open(d + "/Re33/image.json"))
assert s33["a_c_bottom_m"] >= 1.5e-3 - 1e-4, s33["a_c_bottom_m"]
dphi = [float(r["phi_img"]) - float(r["phi_dns"]) for r in csv.DictReader(open(d + "/rows.csv"))
        if r["run"] == "Re33" and 1e-2 <= float(r["J_dns"]) < 1e-1]
assert len(dphi) >= 3 and abs(statistics.median(dphi)) < 0.05, dphi
g = json.load(open(d + "/Re33/image_drag_coupled.json"))["dpdx_pa_m"]
assert abs(-g / body_force("Re33") - 1) < 0.06, ("Re33 drag-coupled G", g)
print("ok")
PY
check "closed loop, narrowed Re8, Re33: Q_f the fluid's, G within 3 and 6 % of F, A_c clear of the wall" grep -q '^ok$' "$tmp/py8.out"
grep -q '^ok$' "$tmp/py8.out" || cat "$tmp/py8.out"
finish closed_loop
