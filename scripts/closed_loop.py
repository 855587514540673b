#!/usr/bin/python3
"""The closed loop's comparison (issue 16; docs/closed-loop.md): the image method's profile of frames rendered
from DNS snapshots against the DNS's own coarse-grained profile of the same snapshots.

usage: closed_loop.py OUT_DIR LABEL=DNS_PROFILE.h5,IMAGE_PROFILE.h5 [LABEL=...]

Both profiles are rheobed Profiles (HDF5: /profile/<column>). The DNS columns are interpolated linearly onto
the image method's rows (its y_m); rows outside the DNS profile's range, rows the image method flags as the
static bed, and rows where either side is not finite are left out. Writes, in OUT_DIR:
  rows.csv        one line per compared row: run, y_m, J_dns, and each quantity from both sides
  bias_vs_J.csv   per decade of the DNS's J (1e-6 ... 1): rows, and the median and the 16-84 % range of
                  the image method's relative bias X_img/X_dns - 1 for tau, p_p, mu, J, gamma_dot, u_p, and of
                  the difference phi_img - phi_dns; gamma_dot_p compares the image's rate (du_p/dy) with the
                  DNS particles' (gamma_dot_p_1_s), where the DNS's gamma_dot and J are its fluid's
  bias_vs_J.md    the same as a Markdown table (docs/closed-loop.md quotes it)
  bias_vs_J.png/.pdf  the relative biases against J_dns
"""
import csv
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

RELATIVE = ["tau_pa", "p_p_pa", "mu", "J", "gamma_dot_1_s", "gamma_dot_p_1_s", "u_p_m_s"]
LABELS = {"tau_pa": "tau", "p_p_pa": "p_p", "mu": "mu", "J": "J", "gamma_dot_1_s": "gamma_dot",
          "gamma_dot_p_1_s": "gamma_dot_p", "u_p_m_s": "u_p", "phi": "phi"}
# The image method measures the particles' rate only (gamma_dot = du_p/dy); the DNS's rheology columns use its
# fluid's (the paper's choice), and it writes the particles' beside them. gamma_dot_p sets the image's rate
# against the DNS particles': below the fluid's pore flow (IBM leakage, docs/closed-loop.md) the two DNS rates
# part, and only this comparison measures the image method.
IMAGE_COLUMN = {"gamma_dot_p_1_s": "gamma_dot_1_s"}


def read(path):
    with h5py.File(path, "r") as f:
        g = f["profile"]
        return {k: np.asarray(g[k][:], dtype=float) for k in g.keys()}


def main(out, pairs):
    os.makedirs(out, exist_ok=True)
    rows = []
    for pair in pairs:
        label, files = pair.split("=", 1)
        dns_path, img_path = files.split(",")
        dns, img = read(dns_path), read(img_path)
        if "gamma_dot_p_1_s" not in dns:
            sys.exit("closed_loop.py: %s: no column gamma_dot_p_1_s (a dns-profiles profile of 2026-12-24 or "
                     "later)" % dns_path)
        y = img["y_m"]
        keep = (y >= dns["y_m"].min()) & (y <= dns["y_m"].max())
        if "static_bed" in img:
            keep &= img["static_bed"] == 0
        for k in RELATIVE + ["phi"]:
            img["dns_" + k] = np.interp(y, dns["y_m"], dns[k])
        for j in np.nonzero(keep)[0]:
            r = {"run": label, "y_m": y[j], "J_dns": img["dns_J"][j]}
            ok = np.isfinite(r["J_dns"]) and r["J_dns"] > 0
            for k in RELATIVE + ["phi"]:
                r[k + "_dns"], r[k + "_img"] = img["dns_" + k][j], img[IMAGE_COLUMN.get(k, k)][j]
                ok = ok and np.isfinite(r[k + "_dns"]) and np.isfinite(r[k + "_img"])
            if ok:
                rows.append(r)
    if not rows:
        sys.exit("closed_loop.py: no row is defined on both sides")
    with open(os.path.join(out, "rows.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    J = np.array([r["J_dns"] for r in rows])
    bias = {k: np.array([r[k + "_img"] / r[k + "_dns"] - 1 if r[k + "_dns"] != 0 else np.nan for r in rows])
            for k in RELATIVE}
    bias["phi"] = np.array([r["phi_img"] - r["phi_dns"] for r in rows])
    decades = np.arange(-6, 1)
    table = []
    for lo in decades:
        m = (J >= 10.0 ** lo) & (J < 10.0 ** (lo + 1))
        if not m.any():
            continue
        row = {"J_from": 10.0 ** lo, "J_to": 10.0 ** (lo + 1), "rows": int(m.sum()),
               "runs": " ".join(sorted({rows[i]["run"] for i in np.nonzero(m)[0]}))}
        for k, b in bias.items():
            v = b[m][np.isfinite(b[m])]
            row[LABELS[k] + "_median"] = np.median(v) if v.size else np.nan
            row[LABELS[k] + "_p16"] = np.percentile(v, 16) if v.size else np.nan
            row[LABELS[k] + "_p84"] = np.percentile(v, 84) if v.size else np.nan
        table.append(row)
    with open(os.path.join(out, "bias_vs_J.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)
    with open(os.path.join(out, "bias_vs_J.md"), "w") as f:
        names = [LABELS[k] for k in RELATIVE] + ["phi"]
        f.write("| J (DNS) | rows | runs | " + " | ".join(
            (n + " (img - dns)" if n == "phi" else n + " (img/dns - 1)") for n in names) + " |\n")
        f.write("|---|---|---|" + "---|" * len(names) + "\n")
        for r in table:
            cells = ["%+.3f [%+.3f, %+.3f]" % (r[n + "_median"], r[n + "_p16"], r[n + "_p84"]) for n in names]
            f.write("| %.0e–%.0e | %d | %s | %s |\n" % (r["J_from"], r["J_to"], r["rows"], r["runs"],
                                                       " | ".join(cells)))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for k in RELATIVE:
        axes[0].semilogx(J, bias[k], ".", ms=3, label=LABELS[k])
    axes[0].axhline(0, color="k", lw=0.6)
    axes[0].set_xlabel("J (DNS)")
    axes[0].set_ylabel("image / DNS - 1")
    axes[0].set_ylim(-1, 1)
    axes[0].legend(fontsize=8, ncol=2)
    axes[1].semilogx(J, bias["phi"], ".", ms=3, color="C6")
    axes[1].axhline(0, color="k", lw=0.6)
    axes[1].set_xlabel("J (DNS)")
    axes[1].set_ylabel("phi image - phi DNS")
    fig.suptitle("closed loop: the image method on frames rendered from the DNS")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, "bias_vs_J." + ext), dpi=110)
    print("closed_loop.py: %d rows, J %.2g to %.2g -> %s" % (len(rows), J.min(), J.max(), out))


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
