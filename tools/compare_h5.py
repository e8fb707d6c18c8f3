#!/usr/bin/python3
"""Compares two bdem HDF5 files (snapshots or checkpoints) dataset by dataset, bit for bit.

Usage: compare_h5.py A.h5 B.h5 [--ignore-attr NAME ...]
Every dataset and every attribute (except those ignored, e.g. `ranks`) must be present in both
with the same shape, type and bytes. Exit 0 when equal, 1 with one line per difference.
"""
import sys

import h5py
import numpy as np


def walk(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj))
    return out


def main(argv):
    args = argv[1:]
    ignore = set()
    while "--ignore-attr" in args:
        i = args.index("--ignore-attr")
        ignore.add(args[i + 1])
        del args[i:i + 2]
    a_path, b_path = args
    problems = []
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        for name in sorted(set(a.attrs) | set(b.attrs)):
            if name in ignore:
                continue
            if name not in a.attrs or name not in b.attrs:
                problems.append(f"attribute {name}: in one file only")
            elif np.asarray(a.attrs[name]).tobytes() != np.asarray(b.attrs[name]).tobytes():
                problems.append(f"attribute {name}: {a.attrs[name]!r} != {b.attrs[name]!r}")
        oa, ob = walk(a), walk(b)
        for name in sorted(set(oa) | set(ob)):
            if name not in oa or name not in ob:
                problems.append(f"{name}: in one file only")
                continue
            x, y = oa[name], ob[name]
            if isinstance(x, h5py.Dataset) != isinstance(y, h5py.Dataset):
                problems.append(f"{name}: a dataset in one file, a group in the other")
            elif isinstance(x, h5py.Dataset):
                if x.shape != y.shape or x.dtype != y.dtype:
                    problems.append(f"{name}: shape/type {x.shape} {x.dtype} != {y.shape} {y.dtype}")
                elif x[()].tobytes() != y[()].tobytes():
                    problems.append(f"{name}: values differ")
    for p in problems:
        print(f"{a_path} vs {b_path}: {p}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
