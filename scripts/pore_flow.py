#!/usr/bin/python3
"""The fluid inside a DNS bed, per slab: pore fluid, fluid inside the spheres, and the spheres themselves
(docs/closed-loop.md "The pore flow"). Reads one run-dns snapshot with its full fluid (/fluid/u).

usage: pore_flow.py SNAPSHOT.h5 [Y_FROM_M Y_TO_M]

Per slab of 4 cells: the fluid fraction (cell faces outside every sphere), the mean streamwise velocity of the
u-faces outside the spheres (the pore fluid) and inside them, and the spheres' mean u_x. With a y range, the
same over that range, and the Darcy flow a packing of that volume fraction would have under the run's body
force: q = K F/eta_f with the Carman-Kozeny permeability K = d_p^2 (1 - phi)^3 / (180 phi^2), the pore
velocity q/(1 - phi). The sphere test is exact at the u-face positions (x on faces, y and z at centres).
"""
import sys

import h5py
import numpy as np


def main(path, y_range):
    with h5py.File(path, "r") as f:
        if "fluid/u" not in f:
            sys.exit("pore_flow.py: %s: no /fluid/u (a snapshot with its full fluid; reduced runs keep plane "
                     "averages only)" % path)
        u = f["fluid/u"][:]
        nx, ny, nz = (int(c) for c in f.attrs["cells"])
        lx, ly, lz = (float(v) for v in f.attrs["domain_m"])
        force, eta = float(f.attrs["body_force_x"]), float(f.attrs["fluid_viscosity"])
        xc, rad, up = f["particles/x"][:], f["particles/radius"][:], f["particles/u"][:]
        time = float(f.attrs["time_s"])
    hx, hy, hz = lx / nx, ly / ny, lz / nz
    X, Y, Z = np.arange(nx) * hx, (np.arange(ny) + 0.5) * hy, (np.arange(nz) + 0.5) * hz
    inside = np.zeros(u.shape, bool)  # u is stored (z, y, x)
    for c, r in zip(xc, rad):
        jlo, jhi = max(int((c[1] - r) / hy) - 1, 0), min(int((c[1] + r) / hy) + 2, ny)
        dx = (X - c[0] + lx / 2) % lx - lx / 2
        dz = (Z - c[2] + lz / 2) % lz - lz / 2
        dy = Y[jlo:jhi] - c[1]
        inside[:, jlo:jhi, :] |= dz[:, None, None] ** 2 + dy[None, :, None] ** 2 + dx[None, None, :] ** 2 < r * r

    def slab(j0, j1):
        s, m = u[:, j0:j1, :], inside[:, j0:j1, :]
        sel = (xc[:, 1] >= j0 * hy) & (xc[:, 1] < j1 * hy)
        return (1 - m.mean(), s[~m].mean() if (~m).any() else np.nan, s[m].mean() if m.any() else np.nan,
                up[sel, 0].mean() if sel.any() else np.nan)

    print("# %s, t = %.4g s; velocities in mm/s" % (path, time))
    print("y_mm fluid_fraction u_pore u_inside_spheres u_spheres")
    for j in range(0, ny, 4):
        eps, pore, ins, sph = slab(j, min(j + 4, ny))
        print("%.3f %.3f %.4f %.4f %.4f" % ((j + 2) * hy * 1e3, eps, pore * 1e3, ins * 1e3, sph * 1e3))
    if y_range:
        j0, j1 = int(round(y_range[0] / hy)), int(round(y_range[1] / hy))
        eps, pore, ins, sph = slab(j0, j1)
        phi, d_p = 1 - eps, 2 * float(np.median(rad))
        k = d_p ** 2 * (1 - phi) ** 3 / (180 * phi ** 2)
        darcy = k * abs(force) / eta / (1 - phi)
        print("# y in [%.4g, %.4g] m: phi %.3f, pore fluid %.4f mm/s, inside the spheres %.4f, spheres %.4f; "
              "Carman-Kozeny pore velocity %.4f mm/s (K = %.3g m^2), pore fluid / Carman-Kozeny %.1f"
              % (j0 * hy, j1 * hy, phi, pore * 1e3, ins * 1e3, sph * 1e3, darcy * 1e3, k, pore / darcy))


if __name__ == "__main__":
    if len(sys.argv) not in (2, 4):
        sys.exit(__doc__)
    main(sys.argv[1], [float(sys.argv[2]), float(sys.argv[3])] if len(sys.argv) == 4 else None)
