#!/usr/bin/python3
"""The paper's §5 figures for one fit-rheology run (called by fit-rheology --plots DIR).

usage: plot_fits.py DIR
Reads DIR/points.csv, DIR/curves_vs_J.csv, DIR/curves_vs_phi.csv, DIR/fit.json (written by fit-rheology) and
datasets/reference/boyer2011_mu_vs_J_fig2b_digitized.csv (copied into DIR), and writes, as PNG and PDF:
  mu_phi_vs_J       mu and phi vs J with the sqrt(J) regressions (paper fig. muphivsJ_expsim)
  scaled_vs_J       mu/mu_c and phi/phi_c vs J with the Boyer and Morris & Boulay curves and the
                    digitised Boyer 2011 points (fig. muphivsJ)
  eta_vs_phi        eta_s and eta_n vs phi/phi_c with log-log insets near jamming (fig. etavsphi)
  residuals         residuals of the sqrt(J) regression and log residuals against the fitted Boyer law
  eta_s_hydro_contact  hydrodynamic and contact parts of eta_s (fig. eta_s_hydro_contact), when available
DIR/figures.txt lists which data files each figure is drawn from.
"""
import json
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REFERENCE = os.path.join(HERE, "..", "datasets", "reference", "boyer2011_mu_vs_J_fig2b_digitized.csv")
MARKERS = "o^sDv<>pP*X"


def save(fig, directory, name):
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(directory, name + "." + ext), dpi=110)
    plt.close(fig)


def main(directory):
    pts = np.genfromtxt(os.path.join(directory, "points.csv"), delimiter=",", names=True)
    pts = np.atleast_1d(pts)
    cj = np.genfromtxt(os.path.join(directory, "curves_vs_J.csv"), delimiter=",", names=True)
    cp = np.genfromtxt(os.path.join(directory, "curves_vs_phi.csv"), delimiter=",", names=True)
    with open(os.path.join(directory, "fit.json")) as f:
        fit = json.load(f)
    ref_copy = os.path.join(directory, os.path.basename(REFERENCE))
    shutil.copyfile(REFERENCE, ref_copy)
    with open(ref_copy) as f:
        n_comments = sum(1 for line in f if line.startswith("#"))
    ref = np.genfromtxt(ref_copy, delimiter=",", names=True, skip_header=n_comments)
    runs = [os.path.basename(r["file"]) for r in fit["inputs"]]
    mu_c = fit["mu_c"]["value"]
    phi_c = fit["phi_c"]["value"]
    norm = fit["morris_fit"].get("normalisation", "")
    good = pts["J"] > 0

    # 1. mu and phi vs J with the sqrt(J) regressions.
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for k, name in enumerate(runs):
        sel = good & (pts["run"] == k)
        ax[0].loglog(pts["J"][sel], pts["mu"][sel], MARKERS[k % len(MARKERS)], ms=3, mfc="none", label=name)
        ax[1].semilogx(pts["J"][sel], pts["phi"][sel], MARKERS[k % len(MARKERS)], ms=3, mfc="none", label=name)
    ax[0].loglog(cj["J"], cj["sqrt_j_mu"], "b-", label=r"$\mu_c + a\sqrt{J}$, $\mu_c$ = %.3g" % mu_c)
    ax[1].semilogx(cj["J"], cj["sqrt_j_phi"], "b-", label=r"$\phi_c + b\sqrt{J}$, $\phi_c$ = %.3g" % phi_c)
    for a, lab in zip(ax, (r"$\mu$", r"$\phi$")):
        a.axvline(fit["j_max"], color="grey", ls=":", lw=1)
        a.set_xlabel("$J$")
        a.set_ylabel(lab)
        a.legend(fontsize=7)
    save(fig, directory, "mu_phi_vs_J")

    # 2. scaled by the critical values, with the correlations and Boyer 2011's points.
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for k, name in enumerate(runs):
        sel = good & (pts["run"] == k)
        ax[0].loglog(pts["J"][sel], pts["mu"][sel] / mu_c, MARKERS[k % len(MARKERS)], ms=3, mfc="none", label=name)
        ax[1].semilogx(pts["J"][sel], pts["phi"][sel] / phi_c, MARKERS[k % len(MARKERS)], ms=3, mfc="none", label=name)
    ax[0].loglog(cj["J"], cj["boyer_mu"] / 0.32, "k-", label="Boyer 2011")
    mu_c_mb = cj["morris_mu"][0]
    ax[0].loglog(cj["J"], cj["morris_mu"] / mu_c_mb, "k-.", label="Morris & Boulay 1999 (%s)" % norm.split(" (")[0])
    ax[0].loglog(ref["J"], ref["mu"] / 0.32, "r<", ms=4, label="Boyer 2011 data (digitised)")
    ax[1].semilogx(cj["J"], cj["boyer_phi"] / 0.585, "k-", label="Boyer 2011")
    ax[1].semilogx(cj["J"], cj["morris_phi"] / 0.68, "k-.", label="Morris & Boulay 1999")
    ax[0].set_ylabel(r"$\mu/\mu_c$")
    ax[1].set_ylabel(r"$\phi/\phi_c$")
    for a in ax:
        a.set_xlabel("$J$")
        a.legend(fontsize=7)
    save(fig, directory, "scaled_vs_J")

    # 3. viscosities vs phi/phi_c, with log-log insets near jamming.
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    r = pts["phi"] / phi_c
    for k, name in enumerate(runs):
        sel = good & (pts["run"] == k)
        eta_s = pts["mu"][sel] / pts["J"][sel]
        ax[0].semilogy(r[sel], eta_s, MARKERS[k % len(MARKERS)], ms=3, mfc="none", label=name)
        ax[1].semilogy(r[sel], 1.0 / pts["J"][sel], MARKERS[k % len(MARKERS)], ms=3, mfc="none", label=name)
    ax[0].semilogy(cp["phi_over_phi_c"], cp["boyer_eta_s"], "k-", label="Boyer 2011")
    ax[0].semilogy(cp["phi_over_phi_c"], cp["morris_eta_s"], "k-.", label="Morris & Boulay 1999")
    ax[1].semilogy(cp["phi_over_phi_c"], cp["boyer_eta_n"], "k-", label="Boyer 2011")
    ax[1].semilogy(cp["phi_over_phi_c"], cp["morris_eta_n"], "k-.", label="Morris & Boulay 1999")
    for a, lab, col in ((ax[0], r"$\eta_s$", "s"), (ax[1], r"$\eta_n$", "n")):
        a.set_xlabel(r"$\phi/\phi_c$")
        a.set_ylabel(lab)
        a.legend(fontsize=7, loc="upper left")
        ins = a.inset_axes([0.58, 0.1, 0.38, 0.38])
        near = good & (r < 1) & (r > 0.5)
        y = (pts["mu"][near] / pts["J"][near]) if col == "s" else 1.0 / pts["J"][near]
        ins.loglog(1 - r[near], y, ".", ms=2)
        eps = 1 - cp["phi_over_phi_c"]
        ins.loglog(eps, cp["boyer_eta_" + col], "k-", lw=0.8)
        ins.loglog(eps, 0.3 * eps ** -2.0, "r:", lw=0.8)
        ins.set_xlabel(r"$1-\phi/\phi_c$", fontsize=6)
        ins.tick_params(labelsize=5)
    beta = fit["jamming_exponent"]["beta"]["value"]
    if beta is not None:
        ax[1].set_title(r"$\eta_n \propto (1-\phi/\phi_c)^{\beta}$, $\beta$ = %.2f" % beta, fontsize=9)
    save(fig, directory, "eta_vs_phi")

    # 4. residuals.
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    used = pts["used_in_sqrt_j"] > 0
    a_mu = fit["slopes"]["mu_a"]["value"]
    b_phi = fit["slopes"]["phi_b"]["value"]
    s = np.sqrt(pts["J"][used])
    ax[0].semilogx(pts["J"][used], pts["mu"][used] - (mu_c + a_mu * s), "o", ms=3, mfc="none", label=r"$\mu$")
    ax[0].semilogx(pts["J"][used], pts["phi"][used] - (phi_c + b_phi * s), "s", ms=3, mfc="none", label=r"$\phi$")
    ax[0].axhline(0, color="k", lw=0.8)
    ax[0].set_xlabel("$J$")
    ax[0].set_ylabel(r"residual of the $\sqrt{J}$ fit")
    ax[0].legend(fontsize=7)
    bf = fit["boyer_fit"]["parameters"]
    m1, m2, i0, pc = (bf[k]["value"] for k in ("mu1", "mu2", "i0", "phi_c")) if "mu1" in bf else (0.32, 0.7, 0.005, 0.585)
    J = pts["J"][good]
    mu_b = m1 + (m2 - m1) / (1 + i0 / J) + J + 2.5 * pc * np.sqrt(J)
    phi_b = pc / (1 + np.sqrt(J))
    ax[1].semilogx(J, np.log(pts["mu"][good] / mu_b), "o", ms=3, mfc="none", label=r"$\ln(\mu/\mu_B)$")
    pos = pts["phi"][good] > 0  # a DNS row above the bed can have phi = 0: no log there
    ax[1].semilogx(J[pos], np.log(pts["phi"][good][pos] / phi_b[pos]), "s", ms=3, mfc="none",
                   label=r"$\ln(\phi/\phi_B)$")
    ax[1].axhline(0, color="k", lw=0.8)
    ax[1].set_xlabel("$J$")
    ax[1].set_ylabel("log residual, fitted Boyer law")
    ax[1].legend(fontsize=7)
    save(fig, directory, "residuals")

    lines = [
        "mu_phi_vs_J: points.csv, curves_vs_J.csv (sqrt_j_*), fit.json",
        "scaled_vs_J: points.csv, curves_vs_J.csv (boyer_*, morris_*), fit.json, " + os.path.basename(REFERENCE),
        "eta_vs_phi: points.csv, curves_vs_phi.csv, fit.json",
        "residuals: points.csv, fit.json",
    ]
    # 5. hydrodynamic / contact split.
    hf = pts["tau_hydro_fraction"]
    if np.isfinite(hf).any():
        sel = np.isfinite(hf) & np.isfinite(pts["eta_s"])
        fig, ax = plt.subplots(figsize=(6, 4.5))
        ax.semilogy(pts["phi"][sel], pts["eta_s"][sel] * hf[sel], "bo", ms=3, mfc="none", label="hydrodynamic")
        ax.semilogy(pts["phi"][sel], pts["eta_s"][sel] * (1 - hf[sel]), "rs", ms=3, mfc="none", label="contact")
        grid = np.linspace(0, 0.55, 100)
        ax.semilogy(grid, 1 + 2.5 * grid, "k--", label="Einstein")
        if fit["hydro_contact"] and fit["hydro_contact"]["crossover_phi"] is not None:
            ax.axvline(fit["hydro_contact"]["crossover_phi"], color="grey", ls=":")
        ax.set_xlabel(r"$\phi$")
        ax.set_ylabel(r"$\eta_s$ parts")
        ax.legend(fontsize=7)
        save(fig, directory, "eta_s_hydro_contact")
        lines.append("eta_s_hydro_contact: points.csv (eta_s, tau_hydro_fraction), fit.json")
    with open(os.path.join(directory, "figures.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("plot_fits: figures in", directory)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_fits.py DIR")
    main(sys.argv[1])
