#!/usr/bin/python3
"""Plots the correlation tables written by rheology-correlations (the demo's first figure).

usage: plot_correlations.py DIR    (reads DIR/correlations_vs_J.csv, DIR/correlations_vs_phi.csv,
                                    writes DIR/correlations.png and DIR/correlations.pdf)
The Morris & Boulay curves use the gradient-direction normalisation (lambda_2 = 0.8, mu_c = 0.167) unless
labelled "plain" (mu_c = 0.133); see rheology/include/rheobed/rheology/correlations.hpp.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return data


def main(directory):
    vj = load(os.path.join(directory, "correlations_vs_J.csv"))
    vp = load(os.path.join(directory, "correlations_vs_phi.csv"))
    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    a = ax[0, 0]
    a.loglog(vj["J"], vj["boyer_mu"], "k-", label="Boyer 2011")
    a.loglog(vj["J"], vj["boyer_mu_contact"], "r--", label="Boyer, contact part")
    a.loglog(vj["J"], vj["boyer_mu_hydro"], "b--", label="Boyer, hydrodynamic part")
    a.loglog(vj["J"], vj["morris_mu"], "k-.", label=r"Morris & Boulay ($\lambda_2\eta_n$)")
    a.loglog(vj["J"], vj["morris_plain_mu"], "k:", label="Morris & Boulay (plain)")
    a.set_xlabel("$J$")
    a.set_ylabel(r"$\mu$")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.semilogx(vj["J"], vj["boyer_phi"], "k-", label="Boyer 2011")
    a.semilogx(vj["J"], vj["morris_phi"], "k-.", label=r"Morris & Boulay ($\lambda_2\eta_n$)")
    a.semilogx(vj["J"], vj["morris_plain_phi"], "k:", label="Morris & Boulay (plain)")
    a.set_xlabel("$J$")
    a.set_ylabel(r"$\phi$")
    a.legend(fontsize=8)
    a = ax[1, 0]
    r = vp["phi_over_phi_c"]
    a.semilogy(r, vp["boyer_eta_s"], "k-", label="Boyer 2011")
    a.semilogy(r, vp["boyer_eta_s_hydro"], "b--", label="Boyer, hydrodynamic")
    a.semilogy(r, vp["boyer_eta_s_contact"], "r--", label="Boyer, contact")
    a.semilogy(r, vp["morris_eta_s"], "k-.", label="Morris & Boulay")
    a.semilogy(r, vp["einstein_eta_s"], "g:", label="Einstein")
    a.set_xlabel(r"$\phi/\phi_c$")
    a.set_ylabel(r"$\eta_s$")
    a.legend(fontsize=8)
    a = ax[1, 1]
    a.semilogy(r, vp["boyer_eta_n"], "k-", label="Boyer 2011")
    a.semilogy(r, vp["morris_eta_n"], "k-.", label=r"Morris & Boulay ($\lambda_2\eta_n$)")
    a.semilogy(r, vp["morris_plain_eta_n"], "k:", label="Morris & Boulay (plain)")
    a.set_xlabel(r"$\phi/\phi_c$")
    a.set_ylabel(r"$\eta_n$")
    a.legend(fontsize=8)
    fig.suptitle("Correlations (each at its own $\\phi_c$: Boyer 0.585, Morris & Boulay $\\phi_m$ = 0.68)")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(directory, "correlations." + ext), dpi=120)
    print("plot_correlations: wrote", os.path.join(directory, "correlations.png"), "and .pdf")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_correlations.py DIR")
    main(sys.argv[1])
