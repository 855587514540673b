#!/usr/bin/python3
"""Gondret's sphere-wall rebound: simulated trajectories against the measurement and Biegert et al.'s simulation.

usage: plot_gondret.py OUT.png REFERENCE_DIR CASE=SIM.csv [CASE=SIM.csv ...] [--label TEXT]
  CASE: St27 or St152; SIM.csv: `ibm-sphere-wall --case CASE ... --out SIM.csv` (t_s from the first contact,
  gap_over_d, u_m_s). REFERENCE_DIR holds gondret2002_rebound_trajectories.csv (measured: case, t [s], gap [m])
  and biegert2017_gondret_simulated_trajectories.csv (simulated: case, t/t_ref, gap/D), both with t = 0 at the
  first contact (datasets/reference/README.md).
Writes OUT.png, OUT.pdf and OUT.csv (the curves as plotted: source, case, t_s, gap_over_d), one panel per case:
gap/D against t, the first rebound's peaks in the legend. The scales are the reference files' (their headers:
PARTIES' plot.p): D = 6 mm, t_ref = 0.024731 s for St27; D = 3 mm, t_ref = 0.017487424 s for St152.
"""
import csv
import io
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_experiment import write_atomically  # noqa: E402  (this directory's; temporary file, then rename)

SCALES = {"St27": (6e-3, 0.024731), "St152": (3e-3, 0.017487424)}


def read(path, case, t_scale, gap_scale):
    rows = []
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#") or line.startswith("case"):
                continue
            c, t, g = line.strip().split(",")[:3]
            if c == case:
                rows.append((float(t) * t_scale, float(g) * gap_scale))
    if not rows:
        sys.exit(f"plot_gondret.py: {path}: no rows of case {case}")
    return rows


def first_peak(curve):  # the highest gap after t = 0 until it falls back to zero (ibm-sphere-wall's rule)
    peak, rising = 0.0, False
    for t, g in curve:
        if t < 0:
            continue
        rising = rising or g > 0.02
        if rising and g <= 0:
            break
        peak = max(peak, g)
    return peak


def main():
    args = sys.argv[1:]
    label = "rheobed"
    if "--label" in args:
        i = args.index("--label")
        label = args[i + 1]
        del args[i : i + 2]
    if len(args) < 3:
        sys.exit(__doc__)
    out, ref, sims = args[0], args[1], args[2:]
    fig, axes = plt.subplots(1, len(sims), figsize=(5.5 * len(sims), 4), squeeze=False)
    table = []
    for ax, item in zip(axes[0], sims):
        case, path = item.split("=", 1)
        if case not in SCALES:
            sys.exit(f"plot_gondret.py: unknown case '{case}' (St27 or St152)")
        d, t_ref = SCALES[case]
        measured = read(os.path.join(ref, "gondret2002_rebound_trajectories.csv"), case, 1.0, 1.0 / d)
        biegert = read(os.path.join(ref, "biegert2017_gondret_simulated_trajectories.csv"), case, t_ref, 1.0)
        sim = []
        with open(path) as f:
            for row in csv.DictReader(f):
                sim.append((float(row["t_s"]), float(row["gap_over_d"])))
        if not sim:
            sys.exit(f"plot_gondret.py: {path}: no rows")
        t_max = 1.2 * max(t for t, _ in measured)
        for name, curve, style in (
            ("Gondret et al. 2002 (measured)", measured, dict(ls="none", marker="o", ms=4, color="k")),
            ("Biegert et al. 2017 (simulated)", biegert, dict(ls="--", color="tab:gray")),
            (label, sim, dict(ls="-", color="tab:blue")),
        ):
            shown = [(t, g) for t, g in curve if -0.3 * t_max <= t <= t_max]
            ax.plot([t for t, _ in shown], [g for _, g in shown], label=f"{name}: peak {first_peak(curve):.3f} D",
                    **style)
            table += [(name, case, t, g) for t, g in shown]
        ax.set_title(case)
        ax.set_xlabel("t from the first contact [s]")
        ax.set_ylabel("gap / D")
        ax.set_ylim(bottom=-0.05)
        ax.legend(fontsize=8)
    fig.tight_layout()
    stem = out[:-4] if out.endswith(".png") else out
    directory, name = os.path.split(os.path.abspath(stem))
    for ext in ("png", "pdf"):
        write_atomically(directory, f"{name}.{ext}", lambda f, ext=ext: fig.savefig(f, format=ext, dpi=150))
    text = io.StringIO()
    w = csv.writer(text)
    w.writerow(["source", "case", "t_s", "gap_over_d"])
    w.writerows(table)
    write_atomically(directory, f"{name}.csv", lambda f: f.write(text.getvalue().encode()))

if __name__ == "__main__":
    main()
