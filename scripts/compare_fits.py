#!/usr/bin/env python3
"""Prints fit-rheology results side by side and writes them as CSV.

Usage: compare_fits.py OUT.csv LABEL=fit.json [LABEL=fit.json ...]

One row per fit: mu_c and phi_c of the sqrt(J) regression with their 95 % intervals and the points used,
the full Boyer fit's mu1 and phi_c; for time-block replicates (--scheme replicates) the interval of the
blocks' own fits' mean and fit-rheology's stationarity warning (1: the blocks spread more than the interval
allows, marked * in the printed table; empty for other schemes). The demo uses it to put the image method's
fit of the bundled frames beside the fit of the exact profiles of the beds they were rendered from
(datasets/frames/*/exact_profile.csv).
"""
import csv
import json
import sys


def main(argv):
    if len(argv) < 3 or any("=" not in a for a in argv[2:]):
        sys.exit("usage: compare_fits.py OUT.csv LABEL=fit.json [LABEL=fit.json ...]")
    rows = []
    for arg in argv[2:]:
        label, path = arg.split("=", 1)
        with open(path) as f:
            j = json.load(f)
        params = (j.get("boyer_fit") or {}).get("parameters") or {}
        nan = float("nan")
        per = (j.get("uncertainty") or {}).get("per_replicate") or {}
        rows.append({
            "fit": label,
            "mu_c": j["mu_c"]["value"],
            "mu_c_lo": (j["mu_c"].get("ci95") or [nan, nan])[0],
            "mu_c_hi": (j["mu_c"].get("ci95") or [nan, nan])[1],
            "phi_c": j["phi_c"]["value"],
            "phi_c_lo": (j["phi_c"].get("ci95") or [nan, nan])[0],
            "phi_c_hi": (j["phi_c"].get("ci95") or [nan, nan])[1],
            "points": j["n_points"],
            "boyer_mu1": (params.get("mu1") or {}).get("value", nan),
            "boyer_phi_c": (params.get("phi_c") or {}).get("value", nan),
            "mu_c_per_replicate_lo": (per.get("mu_c_mean_ci95") or [nan, nan])[0],
            "mu_c_per_replicate_hi": (per.get("mu_c_mean_ci95") or [nan, nan])[1],
            "stationarity_warning": int(per["stationarity_warning"]) if "stationarity_warning" in per else "",
        })
    with open(argv[1], "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(f"{'fit':<34} {'mu_c':>7} {'95 % interval':>17} {'phi_c':>7} {'95 % interval':>17} {'points':>6} "
          f"{'Boyer mu1':>9} {'Boyer phi_c':>11}")
    for r in rows:
        print(f"{r['fit']:<34} {r['mu_c']:7.3f} [{r['mu_c_lo']:6.3f}, {r['mu_c_hi']:6.3f}] {r['phi_c']:7.3f} "
              f"[{r['phi_c_lo']:6.3f}, {r['phi_c_hi']:6.3f}] {r['points']:6d} {r['boyer_mu1']:9.3f} "
              f"{r['boyer_phi_c']:11.3f}{' *' if r['stationarity_warning'] == 1 else ''}")
    if any(r["stationarity_warning"] == 1 for r in rows):
        print("* the time blocks fitted one by one spread more than the interval allows (not one steady state?): "
              "mu_c_per_replicate_lo/hi in the CSV")


if __name__ == "__main__":
    main(sys.argv)
