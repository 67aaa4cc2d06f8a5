#!/usr/bin/python3
"""h5_same.py A.h5 B.h5: exit 0 if every dataset holds the same values to the bit and every
attribute but the run record (`manifest` or `run`: the command line, the wall time) and
`git_revision` is the same. Attributes are compared by value (the `experiment` attribute, a
float before 0.5, is an integer now); the descriptive attributes that 0.5 added (DESCRIPTIVE,
io/h5_describe.hpp) may be on one side only, so that a file of a release before them compares."""
import sys

import h5py
import numpy as np


DESCRIPTIVE = {"description", "columns", "units", "rows", "codes", "cell_order", "row_order", "cell_x", "cell_y",
               "n_place", "n_action"}


def attrs_same(a, b, path):
    ok = (set(a.attrs.keys()) ^ set(b.attrs.keys())) <= DESCRIPTIVE
    for k, v in a.attrs.items():
        if k in ("manifest", "run", "git_revision") or k not in b.attrs:
            continue
        w = b.attrs[k]
        numeric = all(isinstance(x, (int, float, np.number)) for x in (v, w))
        if not (v == w if numeric else str(v) == str(w)):
            print(f"attribute {path}@{k} differs")
            ok = False
    return ok


def same(a, b, path=""):
    ok = set(a.keys()) == set(b.keys()) and attrs_same(a, b, path)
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
            ok = attrs_same(a[k], b[k], f"{path}/{k}") and ok
        else:
            ok = same(a[k], b[k], f"{path}/{k}") and ok
    return ok


with h5py.File(sys.argv[1], "r") as a, h5py.File(sys.argv[2], "r") as b:
    sys.exit(0 if same(a, b) else 1)
