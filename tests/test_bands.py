#!/usr/bin/python3
"""tools/bands.py on a square lattice of touching disks, whose area fraction is pi/4 in any
window of whole lattice periods, wherever the window starts: every interior band (the box
trimmed by 3 r, a cut through a column of centres, so that half disks are integrated over x)
must read e = 4/pi - 1, and the whole box too. Exits non-zero on a mismatch."""
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import bands  # noqa: E402

r, n = 0.004, 13
disks = [((2 * i + 1) * r, (2 * j + 1) * r, r) for i in range(n) for j in range(n)]
side = 2 * r * n
exact = 4 / math.pi - 1
fails = []
whole = bands.band_void_ratios(disks, 1, 0.0, side, 0.0, side)[0]
if abs(whole - exact) > 1e-12:
    fails.append(f"whole box: e = {whole!r}, expected {exact!r}")
# 10 periods inside, 5 bands of 2 periods each; the cuts pass through disk centres.
inner = bands.band_void_ratios(disks, 5, 3 * r, side - 3 * r, 3 * r, side - 3 * r)
for b, e in enumerate(inner, start=1):
    if abs(e - exact) > 2e-4:
        fails.append(f"interior band {b}: e = {e!r}, expected {exact!r}")
# A band that is one row of disks cut at mid-height reads the same (exact segments in y).
half = bands.band_void_ratios(disks, 1, 0.0, side, 0.0, 2 * r)[0]
if abs(half - exact) > 1e-12:
    fails.append(f"one row: e = {half!r}, expected {exact!r}")
for f in fails:
    print("FAIL", f)
print("ok" if not fails else f"{len(fails)} failures", "(interior:", ", ".join("%.6f" % e for e in inner), ")")
sys.exit(1 if fails else 0)
