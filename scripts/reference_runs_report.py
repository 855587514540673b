#!/usr/bin/python3
"""The tables of docs/reference-runs.md "What the runs give", from bundled chains and their fits.

usage: reference_runs_report.py OUT.md CHAIN_LABEL=BUNDLE_DIR ... -- FIT_LABEL=fit.json ...

Per run of each chain (BUNDLE_DIR/<run>/profile.h5): Re_ref, Sh_ref, h_p/y_ref, the x-balance residual's
maximum over the closure range (y > 0.68 y_ref) in sigma_ref, and p_p's largest deviation from a straight
line over [0.68 y_ref, h_p - 3 d_p] (inside the bed) relative to p_p's range there. Per fit (fit-rheology's
JSON): mu_c and phi_c with their 95 % intervals, the points, J range, the jamming exponent beta, Einstein's
rms deviation below phi = 0.3 and the hydrodynamic/contact crossover.
"""
import json
import os
import sys

import h5py
import numpy as np


def run_rows(label, bundle):
    rows = []
    for run in ("Re17", "Re33", "Re8", "Re8_140"):
        path = os.path.join(bundle, run, "profile.h5")
        if not os.path.exists(path):
            continue
        with h5py.File(path, "r") as f:
            a, g = f.attrs, f["profile"]
            y, pp, res = g["y_m"][:], g["p_p_pa"][:], g["tau_residual_pa"][:]
            lo, hi = a["closure_y_min_m"], a["closure_y_max_m"]
            m = (y >= lo) & (y <= hi)
            res_max = np.nanmax(np.abs(res[m])) / a["sigma_ref_pa"]
            inside = (y >= 0.68 * a["y_ref_m"]) & (y <= a["h_p_m"] - 3 * a["d_p_m"])
            c = np.polyfit(y[inside], pp[inside], 1)
            dev = np.max(np.abs(pp[inside] - np.polyval(c, y[inside]))) / (pp[inside].max() - pp[inside].min())
            rows.append("| %s | %s | %.2f | %.3f | %.3f | %d | %.1f %% | %.2f %% |" % (
                label, run, a["Re_ref"], a["Sh_ref"], a["h_p_m"] / a["y_ref_m"], a["snapshots"], 100 * res_max,
                100 * dev))
    return rows


def fit_row(label, path):
    with open(path) as f:
        j = json.load(f)
    if "error" in j:
        return "| %s | no fit: %s | | | | | | |" % (label, j["error"].split(": ", 1)[-1])
    def val(q):
        ci = j[q].get("ci95") or [float("nan")] * 2
        return "%.3f [%.3f, %.3f]" % (j[q]["value"], ci[0], ci[1])
    beta = (j.get("jamming_exponent") or {}).get("beta") or {}
    hc = j.get("hydro_contact") or {}
    b = beta.get("value")
    e = hc.get("einstein_rms_relative_deviation")
    x = hc.get("crossover_phi")
    return "| %s | %s | %s | %d | %.1e–%.1e | %s | %s | %s |" % (
        label, val("mu_c"), val("phi_c"), j["n_points"], j["j_range"][0], j["j_range"][1],
        "%.2f ± %.2f" % (b, beta.get("stderr") or float("nan")) if b is not None else "—",
        "%.1f %% (%d points)" % (100 * e, hc.get("n_below", 0)) if e is not None else "—",
        "%.2f" % x if x is not None else "—")


def main(argv):
    out, rest = argv[0], argv[1:]
    split = rest.index("--")
    chains, fits = rest[:split], rest[split + 1:]
    lines = ["| chain | run | Re_ref | Sh_ref | h_p/y_ref | snapshots | x-balance residual (max/σ_ref) | "
             "p_p off a line inside the bed |", "|---|---|---|---|---|---|---|---|"]
    for c in chains:
        label, bundle = c.split("=", 1)
        lines += run_rows(label, bundle)
    lines += ["", "| fit | μ_c [95 %] | φ_c [95 %] | points | J | β (η_n ∝ (1 − φ/φ_c)^β) | Einstein below φ = 0.3 "
              "(rms) | hydro/contact crossover φ |", "|---|---|---|---|---|---|---|---|"]
    for f in fits:
        label, path = f.split("=", 1)
        lines.append(fit_row(label, path))
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) < 4 or "--" not in sys.argv:
        sys.exit(__doc__)
    main(sys.argv[1:])
