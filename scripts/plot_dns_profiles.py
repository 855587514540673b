#!/usr/bin/python3
"""The paper's figures fig:bed_flow, fig:bed_momx_fluid and fig:bed_momy_particle for one window of a DNS
run (called by dns-profiles --plots DIR).

usage: plot_dns_profiles.py DIR
Reads DIR/depth_profiles.csv (the full-depth Profile with every balance term, written by dns-profiles)
and writes, each as PNG (dpi 150) and PDF:
  DIR/fig_bed_flow       (a) phi (point coarse graining) and phi_slice, (b) u_f and u_p, against y/y_ref;
  DIR/fig_bed_momx       the x-balance over sigma_ref: external stress, hydrodynamic (viscous + lubrication),
                         contact, the other terms and the closure residual;
  DIR/fig_bed_momy       the y-balance over sigma_ref: p_p (bed weight), contact, hydrodynamic and
                         lubrication integrals, residual (the particles' acceleration).
The interface h_p and the excluded region y < 0.68 y_ref are marked. The data behind the figures is the
CSV itself. Outputs are written atomically (temporary file in DIR, then os.replace). Exit 2 with one line
on stderr if the input is missing or malformed, 1 on any other failure.
"""
import math
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PROG = "plot_dns_profiles"
REQUIRED = ["y_m", "phi", "phi_slice", "u_p_m_s", "u_f_m_s", "tau_pa", "tau_hydro_pa", "tau_contact_pa",
            "tau_residual_pa", "p_p_pa", "p_contact_pa", "p_hydro_pa", "p_lubrication_pa", "p_residual_pa"]


class InputError(Exception):
    pass


def read(path):
    scalars, units, header, rows = {}, None, None, []
    try:
        with open(path) as f:
            for line in f:
                line = line.rstrip("\n")
                if line.startswith("# scalar "):
                    k, _, v = line[len("# scalar "):].partition("=")
                    try:
                        scalars[k] = float(v)
                    except ValueError:
                        pass
                elif line.startswith("#"):
                    continue
                elif header is None:
                    header = line.split(",")
                else:
                    rows.append([float(x) if x not in ("", "nan", "NaN") else math.nan for x in line.split(",")])
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    if header is None or not rows:
        raise InputError(f"{path}: expected a Profile CSV with rows")
    for c in REQUIRED:
        if c not in header:
            raise InputError(f"{path}: column '{c}': expected in the full-depth profile of dns-profiles")
    data = np.array(rows)
    return {c: data[:, i] for i, c in enumerate(header)}, scalars


def save(directory, name, fig):
    for ext in ("png", "pdf"):
        fd, tmp = tempfile.mkstemp(dir=directory, prefix="." + name + ".", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                fig.savefig(f, format=ext, dpi=150)
            os.chmod(tmp, 0o644)  # mkstemp makes it 0600; the figures are for everyone
            os.replace(tmp, os.path.join(directory, f"{name}.{ext}"))
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


def marks(ax, s, y_ref):
    hp = s.get("h_p_m", math.nan)
    if math.isfinite(hp):
        ax.axhline(hp / y_ref, ls="--", c="k", lw=0.8, label="$h_p$")
    cut = s.get("y_min_m", 0.68 * y_ref)
    ax.axhspan(0, cut / y_ref, color="0.9", zorder=0)


def main(directory):
    c, s = read(os.path.join(directory, "depth_profiles.csv"))
    y_ref = s.get("y_ref_m", 1.0)
    sig = s.get("sigma_ref_pa", math.nan)
    if not (math.isfinite(sig) and sig > 0):
        sig = max(np.nanmax(np.abs(c["p_p_pa"])), 1e-300)
        unit = "p_p(0)"
    else:
        unit = r"\sigma_{ref}"
    y = c["y_m"] / y_ref

    fig, ax = plt.subplots(1, 2, figsize=(8, 5), sharey=True)
    ax[0].plot(c["phi"], y, label=r"$\langle\phi\rangle$ (point)")
    ax[0].plot(c["phi_slice"], y, ":", label=r"$\langle\phi\rangle$ (slices)")
    ax[0].set_xlabel(r"$\overline{\langle\phi\rangle}$")
    ax[0].set_ylabel(r"$y/y_{ref}$")
    ax[1].plot(c["u_f_m_s"], y, label=r"$u_f$")
    ax[1].plot(c["u_p_m_s"], y, "o", ms=2, label=r"$u_p$")
    ax[1].set_xlabel(r"$\overline{\langle u\rangle}$ [m/s]")
    for a in ax:
        marks(a, s, y_ref)
        a.legend(fontsize=8)
    save(directory, "fig_bed_flow", fig)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(c["tau_pa"] / sig, y, "k", label="external")
    ax.plot(c["tau_hydro_pa"] / sig, y, "b", label="hydrodynamic")
    ax.plot(c["tau_contact_pa"] / sig, y, "r", label="contact")
    for name, style in (("tau_viscous_interior_pa", "c:"), ("tau_fluid_acceleration_pa", "g--"),
                        ("tau_particle_acceleration_pa", "m:"), ("tau_fixed_hydro_pa", "y:"), ("tau_hydro_moments_pa", "b:"),
                        ("tau_convective_pa", "g:")):
        if name in c:
            ax.plot(c[name] / sig, y, style, label=name[len("tau_"):-len("_pa")].replace("_", " "))
    ax.plot(c["tau_residual_pa"] / sig, y, "0.5", label="residual")
    ax.set_xlabel(rf"$\sigma_x/{unit}$")
    ax.set_ylabel(r"$y/y_{ref}$")
    marks(ax, s, y_ref)
    ax.legend(fontsize=7)
    save(directory, "fig_bed_momx", fig)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(c["p_p_pa"] / sig, y, "k", label="bed weight $p_p$")
    ax.plot(c["p_contact_pa"] / sig, y, "r", label="contact")
    ax.plot(c["p_hydro_pa"] / sig, y, "b", label="hydrodynamic")
    ax.plot(c["p_lubrication_pa"] / sig, y, "c", label="lubrication")
    ax.plot(c["p_residual_pa"] / sig, y, "0.5", label="residual")
    ax.set_xlabel(rf"$\sigma_y/{unit}$")
    ax.set_ylabel(r"$y/y_{ref}$")
    marks(ax, s, y_ref)
    ax.legend(fontsize=7)
    save(directory, "fig_bed_momy", fig)
    plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(f"{PROG}: usage: plot_dns_profiles.py DIR", file=sys.stderr)
        sys.exit(2)
    try:
        main(sys.argv[1])
    except InputError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        sys.exit(2)
