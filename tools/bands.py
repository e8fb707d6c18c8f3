#!/usr/bin/python3
"""Void ratios of horizontal bands of a specimen, with and without the layers along the walls.

    tools/bands.py RUN/final.csv [--bands 5] [--trim 0.018]

Reads the disks (columns x, y, r) of a `final.csv` (or any CSV with those columns), takes the box
as the disks' extent (the walls touch the outermost disks) and prints, for `--bands` horizontal
bands of equal height, the planar void ratio e = (A - A_s) / A_s of

- the whole band (as `specimen.csv` does after the generation), and
- the band's interior: the box shrunk by `--trim` metres on every side (default 0.018 m, two of
  the study's largest diameters) before it is cut into bands.

A flat wall packs disks worse than disks do, so the bands at the top and bottom walls read looser
than the material inside (by 0.01-0.02 at 5,000 disks); the interior bands compare the material
alone. Solid areas are exact circle segments in y; a disk that crosses a vertical cut is
integrated over x (64 slices, each with its exact chord).
"""
import argparse
import csv
import math
import sys


def below(t, r):
    """Area of a disk of radius r below the line t above its centre."""
    t = max(-r, min(r, t))
    return r * r * math.asin(t / r) + t * math.sqrt(r * r - t * t) + 0.5 * math.pi * r * r


def disk_in_box(x, y, r, x0, x1, y0, y1):
    """Area of the disk (x, y, r) inside the rectangle [x0, x1] x [y0, y1]."""
    if x + r <= x0 or x - r >= x1 or y + r <= y0 or y - r >= y1:
        return 0.0
    if x - r >= x0 and x + r <= x1:
        return below(y1 - y, r) - below(y0 - y, r)
    lo, hi = max(x - r, x0), min(x + r, x1)
    n = 64
    h = (hi - lo) / n
    s = 0.0
    for k in range(n):
        u = lo + (k + 0.5) * h - x
        c = math.sqrt(max(0.0, r * r - u * u))
        s += max(0.0, min(y + c, y1) - max(y - c, y0)) * h
    return s


def band_void_ratios(disks, bands, x0, x1, y0, y1):
    h = (y1 - y0) / bands
    out = []
    for b in range(bands):
        a, c = y0 + b * h, y0 + (b + 1) * h
        solid = sum(disk_in_box(x, y, r, x0, x1, a, c) for x, y, r in disks)
        out.append((x1 - x0) * h / solid - 1.0)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv", help="final.csv of a run (columns x, y, r)")
    ap.add_argument("--bands", type=int, default=5, help="number of horizontal bands (default 5)")
    ap.add_argument("--trim", type=float, default=0.018, help="wall layer left out, m (default 0.018)")
    a = ap.parse_args(argv)
    with open(a.csv) as f:
        disks = [(float(d["x"]), float(d["y"]), float(d["r"])) for d in csv.DictReader(f)]
    if not disks:
        sys.exit(f"bands.py: no disks in {a.csv}")
    x0 = min(x - r for x, y, r in disks)
    x1 = max(x + r for x, y, r in disks)
    y0 = min(y - r for x, y, r in disks)
    y1 = max(y + r for x, y, r in disks)
    if a.bands < 1 or 2 * a.trim >= min(x1 - x0, y1 - y0):
        sys.exit("bands.py: --bands must be >= 1 and --trim less than half the box")
    whole = band_void_ratios(disks, a.bands, x0, x1, y0, y1)
    inner = band_void_ratios(disks, a.bands, x0 + a.trim, x1 - a.trim, y0 + a.trim, y1 - a.trim)
    solid = sum(math.pi * r * r for x, y, r in disks)
    print(f"e = {(x1 - x0) * (y1 - y0) / solid - 1:.4f} over the box {x1 - x0:.4f} x {y1 - y0:.4f} m")
    print("band (bottom to top), e of the whole band, e inside (trim %g m)" % a.trim)
    for b, (w, i) in enumerate(zip(whole, inner), start=1):
        print(f"{b}  {w:.4f}  {i:.4f}")
    print(f"spread  {max(whole) - min(whole):.4f}  {max(inner) - min(inner):.4f}")


if __name__ == "__main__":
    main()
