#!/usr/bin/python3
"""h5_same.py A.h5 B.h5: exit 0 if every dataset holds the same values to the bit and every
attribute but the run record (`manifest` or `run`: the command line, the wall time) and
`git_revision` is the same."""
import sys

import h5py
import numpy as np


def same(a, b, path=""):
    ok = set(a.keys()) == set(b.keys()) and set(a.attrs.keys()) == set(b.attrs.keys())
    for k, v in a.attrs.items():
        if k not in ("manifest", "run", "git_revision") and str(b.attrs.get(k)) != str(v):
            print(f"attribute {path}@{k} differs")
            ok = False
    for k in a:
        if k not in b:
            continue
        if isinstance(a[k], h5py.Dataset):
            x, y = a[k][()], b[k][()]
            if isinstance(x, np.ndarray) and x.dtype != object:
                equal = x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
            else:
                equal = np.asarray(x).tolist() == np.asarray(y).tolist()
            if not equal:
                print(f"dataset {path}/{k} differs")
                ok = False
        else:
            ok = same(a[k], b[k], f"{path}/{k}") and ok
    return ok


with h5py.File(sys.argv[1], "r") as a, h5py.File(sys.argv[2], "r") as b:
    sys.exit(0 if same(a, b) else 1)
