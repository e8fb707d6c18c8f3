#!/usr/bin/env python3
"""Writes a triangular lattice of touching disks as a bdem packing CSV (id,x,y,r).

Usage: tools/make_lattice.py NX NY RADIUS OUT.csv [--jitter FRACTION --seed S]

Rows are offset by half a spacing; neighbours overlap by --overlap (default 1e-4 of a diameter), so that
`bond.all_contacts` bonds every lattice neighbour.
With --jitter the radii shrink by a random fraction up to FRACTION (polydisperse,
slightly loose).
"""
import argparse
import math
import random

ap = argparse.ArgumentParser()
ap.add_argument("nx", type=int)
ap.add_argument("ny", type=int)
ap.add_argument("radius", type=float)
ap.add_argument("out")
ap.add_argument("--jitter", type=float, default=0.0)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--overlap", type=float, default=1e-4, help="overlap of neighbours, fraction of 2 r")
a = ap.parse_args()
rng = random.Random(a.seed)
d = 2.0 * a.radius * (1.0 - a.overlap)
h = d * math.sqrt(3.0) / 2.0
with open(a.out, "w") as f:
    f.write("id,x,y,r\n")
    k = 1
    for j in range(a.ny):
        for i in range(a.nx):
            x = a.radius + i * d + (a.radius if j % 2 else 0.0)
            y = a.radius + j * h
            r = a.radius * (1.0 - a.jitter * rng.random())
            f.write(f"{k},{x!r},{y!r},{r!r}\n")
            k += 1
