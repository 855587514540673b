#!/usr/bin/python3
"""Rewrites reduced snapshots (dns-profiles --reduced-run) for a bundle: every dataset deflated (gzip 6,
shuffle), and /contacts left out unless --keep-contacts (they serve only the branch-vector cross-check,
tau_contact_branch_pa, and are half of a reduced snapshot). dns-profiles reads the result as it is.

usage: bundle_snapshots.py [--keep-contacts] SNAPSHOT.h5 ...   (each rewritten in place, atomically)
"""
import os
import sys

import h5py


def rewrite(src, keep):
    tmp = src + ".tmp"
    with h5py.File(src, "r") as a, h5py.File(tmp, "w") as b:
        for k, v in a.attrs.items():
            b.attrs[k] = v

        def copy(name, obj):
            if isinstance(obj, h5py.Group):
                g = b.require_group(name)
                for k, v in obj.attrs.items():
                    g.attrs[k] = v
            else:
                d = b.create_dataset(name, data=obj[()], compression="gzip", compression_opts=6, shuffle=True)
                for k, v in obj.attrs.items():
                    d.attrs[k] = v

        for top in a:
            if top == "contacts" and not keep:
                continue
            obj = a[top]
            copy(top, obj)
            if isinstance(obj, h5py.Group):
                obj.visititems(lambda n, o, top=top: copy(top + "/" + n, o))
    os.replace(tmp, src)


def main(args):
    keep = "--keep-contacts" in args
    files = [a for a in args if a != "--keep-contacts"]
    if not files:
        sys.exit(__doc__)
    for f in files:
        rewrite(f, keep)


if __name__ == "__main__":
    main(sys.argv[1:])
