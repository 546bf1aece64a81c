"""The project's OpenCRG export loads in the ASAM reference library (pycrg) with the heights of
the CSV export of the same road: called by scripts/opencrg-check.sh with the files to compare."""
import csv
import math
import sys

import pycrg

csv_path, *crg_paths = sys.argv[1:]
rows = list(csv.DictReader(open(csv_path)))
x = [float(r["x_m"]) for r in rows]
left = [float(r["z_left_m"]) for r in rows]
right = [float(r["z_right_m"]) for r in rows]
rms = math.sqrt(sum(z * z for z in left + right) / (2 * len(rows)))
# A micrometre: the files hold heights to about seven significant digits (measured: 5e-8 m for
# LRFI text, 2e-9 m for KRBI floats); a road read out of place by one sample is off by millimetres.
tol = 1e-6
half = 0.815
failed = False
for p in crg_paths:
    with pycrg.RoadSurface.open(p) as r:
        cp = r.contact_point
        worst = 0.0
        for k in range(0, len(rows), 7):
            for v, z in ((half, left[k]), (-half, right[k])):
                worst = max(worst, abs(cp.uv_to_z(x[k], v) - z))
    ok = worst <= tol
    failed |= not ok
    print(f"{p}: loaded by the reference library; worst height difference at the wheel tracks "
          f"{worst:.2e} m (allowed {tol:.0e} m; profile RMS {rms:.4f} m)"
          + ("" if ok else "  FAILED"))
sys.exit(1 if failed else 0)
