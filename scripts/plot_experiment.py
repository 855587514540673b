#!/usr/bin/python3
"""The paper's figure exp for one run of the laser-sheet channel experiment (called by
reconstruct-images --plots DIR).

usage: plot_experiment.py DIR RUN.h5
Reads DIR/mean_image.png, DIR/grey_profile.csv (both written by reconstruct-images) and the Profile RUN.h5,
and writes
  DIR/fig_exp.png (dpi 150), DIR/fig_exp.pdf
      (a) the averaged image in mm (height above the channel bottom), the grey-level profile P_I(y), the
          linear clear-fluid fit of the laser decay and h_p;
      (b) U/U_max, phi/phi_c and the reconstructed fluid velocity u_f/U_max against (y - h_p)/d_p, with
          u_p,in, phi_in, the interface and h_c marked.
  DIR/fig_exp_data.csv   the profile data plotted in (b).
Outputs are written atomically (temporary file in DIR, then os.replace). Exit 2 with one line on stderr
if an input is missing or malformed, 1 on any other failure.
"""
import math
import os
import re
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PROG = "plot_experiment"
GREY_COLUMNS = ["row", "y_m", "P_I", "P_I_smoothed", "clear_fluid_line", "A"]
GREY_KEYS = ["h_p_m", "h_c_m", "y_zero_row", "mm_per_pixel", "d_p_m", "phi_c"]
DATASETS = ["y_m", "phi", "u_p_m_s", "u_f_m_s"]  # required; phi_std is drawn when present
ATTRS = ["h_p_m", "h_c_m", "u_p_in_m_s", "phi_in", "dpdx_pa_m", "tau_f_hp_pa", "d_p_m", "phi_c",
         "h_p_stderr_m", "measured_fluid_profile"]
P_I_SCALE = 0.9  # P_I is drawn at x = P_I / max(P_I) * P_I_SCALE * image width


class InputError(Exception):
    """A missing or malformed input (exit status 2)."""


def read_grey_profile(path):
    """grey_profile.csv -> (dict of the '# key=value' scalars, dict of columns)."""
    if not os.path.isfile(path):
        raise InputError("%s: missing (written by reconstruct-images --plots)" % path)
    with open(path) as f:
        lines = f.read().splitlines()
    if len(lines) < 3 or not lines[0].startswith("# "):
        raise InputError("%s: expected a '# key=value ...' line, a header and data rows" % path)
    meta = {}
    for item in lines[0][2:].split():
        key, sep, value = item.partition("=")
        if not sep:
            raise InputError("%s line 1: expected key=value, got '%s'" % (path, item))
        try:
            meta[key] = float(value)
        except ValueError:
            raise InputError("%s line 1: %s is not a number ('%s')" % (path, key, value)) from None
    for key in GREY_KEYS:
        if key not in meta:
            raise InputError("%s line 1: missing %s=" % (path, key))
        if not math.isfinite(meta[key]):
            raise InputError("%s line 1: %s is not finite" % (path, key))
    if meta["mm_per_pixel"] <= 0 or meta["d_p_m"] <= 0 or meta["phi_c"] <= 0:
        raise InputError("%s line 1: mm_per_pixel, d_p_m and phi_c must be positive" % path)
    header = [h.strip() for h in lines[1].split(",")]
    missing = [c for c in GREY_COLUMNS if c not in header]
    if missing:
        raise InputError("%s line 2: header lacks column(s) %s" % (path, ", ".join(missing)))
    rows = []
    for n, line in enumerate(lines[2:], start=3):
        if not line.strip():
            continue
        fields = line.split(",")
        if len(fields) != len(header):
            raise InputError("%s line %d: %d fields, expected %d" % (path, n, len(fields), len(header)))
        try:
            rows.append([float(x) for x in fields])
        except ValueError:
            raise InputError("%s line %d: a field is not a number" % (path, n)) from None
    if not rows:
        raise InputError("%s: no data rows" % path)
    data = np.array(rows)
    cols = {c: data[:, header.index(c)] for c in GREY_COLUMNS}
    if not np.isfinite(cols["P_I"]).any():
        raise InputError("%s: column P_I has no finite value" % path)
    return meta, cols


def read_image(path, n_rows):
    if not os.path.isfile(path):
        raise InputError("%s: missing (written by reconstruct-images --plots)" % path)
    try:
        img = plt.imread(path)
    except Exception as e:  # noqa: BLE001 - any decoder failure is a malformed input
        raise InputError("%s: cannot read the image (%s)" % (path, e)) from None
    if img.ndim == 3:  # grey stored as RGB(A): take the luminance of the colour channels
        img = img[:, :, :3].mean(axis=2) if img.shape[2] >= 3 else img[:, :, 0]
    if img.ndim != 2 or img.size == 0:
        raise InputError("%s: expected a 2-D grey image, got shape %s" % (path, img.shape))
    if img.shape[0] != n_rows:
        raise InputError("%s: %d rows but grey_profile.csv has %d (different runs?)"
                         % (path, img.shape[0], n_rows))
    return img


def read_profile(path):
    if not os.path.isfile(path):
        raise InputError("%s: missing" % path)
    try:
        import h5py
    except ImportError:
        raise InputError("h5py is not available (needs Debian's python3-h5py)") from None
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise InputError("%s: not a readable HDF5 file (%s)" % (path, e)) from None
    with f:
        if "profile" not in f or not isinstance(f["profile"], h5py.Group):
            raise InputError("%s: no group /profile (not a Profile?)" % path)
        g = f["profile"]
        cols = {}
        for name in DATASETS + ["phi_std"]:
            if name not in g:
                if name == "phi_std":
                    continue
                raise InputError("%s: missing dataset /profile/%s" % (path, name))
            a = np.asarray(g[name][()], dtype=float)
            if a.ndim != 1:
                raise InputError("%s: /profile/%s is not 1-D" % (path, name))
            cols[name] = a
        n = len(cols["y_m"])
        for name, a in cols.items():
            if len(a) != n:
                raise InputError("%s: /profile/%s has %d values, y_m has %d" % (path, name, len(a), n))
        if n == 0 or not np.isfinite(cols["y_m"]).all():
            raise InputError("%s: /profile/y_m is empty or not finite" % path)
        attrs = {}
        for name in ATTRS:
            if name not in f.attrs:
                raise InputError("%s: missing root attribute %s" % (path, name))
            try:
                attrs[name] = float(np.asarray(f.attrs[name]).reshape(()))
            except (TypeError, ValueError):
                raise InputError("%s: root attribute %s is not a scalar number" % (path, name)) from None
        for name in ("h_p_m", "h_c_m", "d_p_m", "phi_c"):
            if not math.isfinite(attrs[name]):
                raise InputError("%s: root attribute %s is not finite" % (path, name))
        if attrs["d_p_m"] <= 0 or attrs["phi_c"] <= 0:
            raise InputError("%s: d_p_m and phi_c must be positive" % path)
        config = f.attrs.get("configuration", b"")
        config = config.decode() if isinstance(config, bytes) else str(config)
        found = re.search(r"^\s*h_c_fraction\s*=\s*([0-9.eE+-]+)\s*$", config, re.M)
        try:  # only for the h_c label
            attrs["h_c_fraction"] = float(found.group(1)) if found else None
        except ValueError:
            attrs["h_c_fraction"] = None
        program = f.attrs.get("program", b"")
        attrs["program"] = program.decode() if isinstance(program, bytes) else str(program)
    return cols, attrs


def check_same_run(meta, attrs, grey_path, h5_path):
    for key in ("h_p_m", "h_c_m", "d_p_m", "phi_c"):
        a, b = meta[key], attrs[key]
        if abs(a - b) > 1e-6 * max(abs(a), abs(b), 1e-12):
            raise InputError("%s: %s=%.9g but %s has %.9g (different runs?)" % (grey_path, key, a, h5_path, b))


def fmt(x, spec):
    """x formatted with spec, with a typographic minus; 'n/a' when not finite."""
    return (spec % x).replace("-", "\u2212") if math.isfinite(x) else "n/a"


def write_atomically(directory, name, write):
    """write(file object) into a temporary file in directory, then os.replace it onto directory/name."""
    fd, tmp = tempfile.mkstemp(dir=directory, prefix="." + name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, os.path.join(directory, name))
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(directory, run):
    if not os.path.isdir(directory):
        raise InputError("%s: not a directory" % directory)
    grey_path = os.path.join(directory, "grey_profile.csv")
    meta, grey = read_grey_profile(grey_path)
    img = read_image(os.path.join(directory, "mean_image.png"), len(grey["row"]))
    prof, at = read_profile(run)
    check_same_run(meta, at, grey_path, run)

    d_p, phi_c, h_p, h_c = at["d_p_m"], at["phi_c"], at["h_p_m"], at["h_c_m"]
    mm = meta["mm_per_pixel"]
    y0_row = meta["y_zero_row"]
    n_rows, n_cols = img.shape

    # ---- profile data, normalised ----
    y = prof["y_m"]
    u_p, u_f, phi = prof["u_p_m_s"], prof["u_f_m_s"], prof["phi"]
    finite_u = np.concatenate([u_p[np.isfinite(u_p)], u_f[np.isfinite(u_f)]])
    if finite_u.size == 0 or not np.nanmax(finite_u) > 0:
        raise InputError("%s: no positive finite u_p or u_f value to normalise by" % run)
    u_max = float(finite_u.max())
    eta = (y - h_p) / d_p  # vertical coordinate of (b): interface at 0
    tol = 1e-9 * max(d_p, 1.0)
    fluid = (y >= h_p - tol) & np.isfinite(u_f)  # u_f(h_p) = u_p,in, then the reconstruction above h_p
    U = u_p / u_max
    Phi = phi / phi_c
    Uf = np.where(fluid, u_f / u_max, np.nan)
    phi_std = prof.get("phi_std")
    has_err = phi_std is not None and np.isfinite(phi_std).any()
    Phi_err = phi_std / phi_c if has_err else np.full_like(y, np.nan)
    measured = at["measured_fluid_profile"] == 1.0
    fluid_label = "measured $u_f$" if measured else "Couette–Poiseuille (eq. fluid_exp)"

    # ---- figure ----
    width_mm = n_cols * mm
    top_mm = (y0_row + 0.5) * mm  # pixel edges: row r spans (y0_row - r -+ 0.5) mm_per_pixel
    bottom_mm = (y0_row - n_rows + 0.5) * mm
    img_ratio = width_mm / (top_mm - bottom_mm)
    fig = plt.figure(figsize=(11, 6.4), layout="constrained")
    gs = fig.add_gridspec(1, 2, width_ratios=[max(img_ratio, 0.35) * 1.25 + 0.25, 1.6])
    ax_a = fig.add_subplot(gs[0])
    ax_b = fig.add_subplot(gs[1])

    # (a) averaged image, grey-level profile, clear-fluid fit, h_p
    ax_a.imshow(img, cmap="gray", vmin=0.0, vmax=1.0, extent=(0.0, width_mm, bottom_mm, top_mm),
                origin="upper", aspect="equal", interpolation="antialiased")
    y_mm = grey["y_m"] * 1e3
    p_i = grey["P_I"]
    scale = P_I_SCALE * width_mm / np.nanmax(p_i)
    above = (grey["y_m"] >= h_p) & np.isfinite(grey["clear_fluid_line"]) & np.isfinite(p_i)
    if above.any():  # under the P_I curve, which follows it in the clear fluid
        ax_a.plot(grey["clear_fluid_line"][above] * scale, y_mm[above], "-", color="yellow", lw=3.5,
                  solid_capstyle="butt", label=r"clear-fluid fit $a + b\,y$ (same scale), $y > h_p$")
    ax_a.plot(p_i * scale, y_mm, "-", color="lime", lw=1.2,
              label=r"$P_I(y)$ at $x = P_I/\max P_I \times %.1f\,$width" % P_I_SCALE)
    ax_a.axhline(h_p * 1e3, color="white", ls="--", lw=1.5, label=r"$h_p$ = %.2f mm" % (h_p * 1e3))
    ax_a.set_xlim(0.0, width_mm)
    ax_a.set_ylim(bottom_mm, top_mm)
    ax_a.set_xlabel(r"$x$ (mm)")
    ax_a.set_ylabel(r"$y$ above the channel bottom (mm)")
    ax_a.set_title("(a) averaged image, grey-level profile, fit", fontsize=10)
    ax_a.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), framealpha=0.9, facecolor="0.85")

    # (b) profiles against (y - h_p)/d_p
    bed = np.isfinite(U)
    ax_b.plot(U[bed], eta[bed], "o", color="red", ms=5, mfc="none", label=r"$U/U_{max}$ ($U = u_p$)")
    ok = np.isfinite(Phi)
    if has_err:
        ax_b.errorbar(Phi[ok], eta[ok], xerr=np.where(np.isfinite(Phi_err[ok]), Phi_err[ok], 0.0), fmt="s",
                      color="blue", ms=4, mfc="none", elinewidth=0.7, capsize=2,
                      label=r"$\phi/\phi_c$ ($\pm$ s.e. between bursts)")
    else:
        ax_b.plot(Phi[ok], eta[ok], "s", color="blue", ms=4, mfc="none", label=r"$\phi/\phi_c$")
    if np.isfinite(Uf).sum() >= 1:
        ax_b.plot(Uf[np.isfinite(Uf)], eta[np.isfinite(Uf)], "k-", lw=1.5, label=fluid_label + r", $u_f/U_{max}$")
    ax_b.axhline(0.0, color="grey", ls="--", lw=1, label=r"interface $y = h_p$")
    eta_c = (h_c - h_p) / d_p
    frac = at.get("h_c_fraction")
    ax_b.axhline(eta_c, color="k", ls=":", lw=1,
                 label=r"$h_c$%s, $(h_c - h_p)/d_p$ = %s"
                 % ((r" ($u_p$ = %.3g %% of $u_{p,in}$)" % (100 * frac)) if frac else "", fmt(eta_c, "%.2f")))
    if math.isfinite(at["u_p_in_m_s"]):
        ax_b.plot(at["u_p_in_m_s"] / u_max, 0.0, "x", color="red", ms=9, mew=2,
                  label=r"$u_{p,in}/U_{max}$ = %.3g" % (at["u_p_in_m_s"] / u_max))
    if math.isfinite(at["phi_in"]):
        ax_b.plot(at["phi_in"] / phi_c, 0.0, "+", color="blue", ms=11, mew=2,
                  label=r"$\phi_{in}/\phi_c$ = %.3g" % (at["phi_in"] / phi_c))
    lo = eta_c - 3.0
    hi = float(np.max(eta))
    if not hi > lo:
        hi = lo + 1.0
    pad = 0.02 * (hi - lo)
    ax_b.set_ylim(lo - pad, hi + pad)
    ax_b.set_xlabel(r"$U/U_{max}$, $\phi/\phi_c$   ($U_{max}$ = %.3g mm/s, $\phi_c$ = %.3g)" % (u_max * 1e3, phi_c))
    ax_b.set_ylabel(r"$(y - h_p)/d_p$   (interface at 0, $d_p$ = %.3g mm)" % (d_p * 1e3))
    ax_b.set_title(r"(b) $U/U_{max}$ and $\phi/\phi_c$", fontsize=10)
    ax_b.grid(True, color="0.9", lw=0.5)
    handles, labels = ax_b.get_legend_handles_labels()  # errorbar containers come last: restore plot order
    k = next((i for i, lb in enumerate(labels) if lb.startswith(r"$\phi/\phi_c$")), None)
    if k is not None:
        handles.insert(1, handles.pop(k))
        labels.insert(1, labels.pop(k))
    ax_b.legend(handles, labels, fontsize=7, loc="upper center",
                bbox_to_anchor=(0.5, -0.12), ncol=2, framealpha=0.9)

    stderr = at["h_p_stderr_m"]
    hp_txt = r"$h_p$ = %.2f%s mm" % (h_p * 1e3, (r" $\pm$ %.2f" % (stderr * 1e3)) if math.isfinite(stderr) else "")
    fig.suptitle("%s%s: %s,  $G$ = %s Pa/m,  $\\tau_f(h_p)$ = %s Pa"
                 % (os.path.basename(run), (" (%s)" % at["program"]) if at["program"] else "", hp_txt,
                    fmt(at["dpdx_pa_m"], "%.4g"), fmt(at["tau_f_hp_pa"], "%.3g")), fontsize=11)

    # ---- outputs ----
    write_atomically(directory, "fig_exp.png", lambda f: fig.savefig(f, format="png", dpi=150))
    write_atomically(directory, "fig_exp.pdf", lambda f: fig.savefig(f, format="pdf"))
    plt.close(fig)

    def csv_bytes(f):
        out = ["# fig_exp (b) data from %s; y_over_d_p = (y - h_p)/d_p, h_p_m=%r d_p_m=%r U_max_m_s=%r phi_c=%r; "
               "U = u_p; u_f_over_U_max only where plotted (y >= h_p)" % (os.path.basename(run), h_p, d_p, u_max, phi_c),
               "y_m,y_over_d_p,U_over_U_max,phi_over_phi_c,phi_std_over_phi_c,u_f_over_U_max"]
        for row in zip(y, eta, U, Phi, Phi_err, Uf):
            out.append(",".join(repr(float(v)) if math.isfinite(v) else "nan" for v in row))
        f.write(("\n".join(out) + "\n").encode())

    write_atomically(directory, "fig_exp_data.csv", csv_bytes)
    print("%s: fig_exp.png, fig_exp.pdf, fig_exp_data.csv in %s" % (PROG, directory))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.stderr.write("usage: plot_experiment.py DIR RUN.h5\n")
        sys.exit(2)
    try:
        main(sys.argv[1], sys.argv[2])
    except InputError as e:
        sys.stderr.write("%s: %s\n" % (PROG, " ".join(str(e).split())))
        sys.exit(2)
    except Exception as e:  # noqa: BLE001 - one line, not a traceback
        sys.stderr.write("%s: error: %s: %s\n" % (PROG, type(e).__name__, " ".join(str(e).split())))
        sys.exit(1)
