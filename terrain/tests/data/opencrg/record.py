"""Record the ASAM OpenCRG reference library's heights for the test files (see NOTICE.md).

Writes reference_{lrfi,ldfi,krbi,kdbi}.crg with the reference writer and reference_heights.csv
(file, u, v, z) from the reference loader and evaluator, at points spread over each file's u
and v ranges (between cross sections and long sections as well as on them).
"""
import csv
import math
import os

import numpy as np
import pycrg

HERE = os.path.dirname(os.path.abspath(__file__))


def reference_writer_files():
    nu, du = 2401, 0.05
    u = np.arange(nu) * du
    # two long sections at the Honker's wheel tracks, a smooth road with a bump and a dip
    right = 0.02 * np.sin(2 * np.pi * u / 3.1) + 0.01 * np.sin(2 * np.pi * u / 0.7)
    left = 0.015 * np.sin(2 * np.pi * u / 2.3 + 1.0) - 0.03 * np.exp(-((u - 12.0) / 0.4) ** 2)
    z = np.stack([right, left], axis=1)
    for fmt in ["LRFI", "LDFI", "KRBI", "KDBI"]:
        pycrg.write(os.path.join(HERE, f"reference_{fmt.lower()}.crg"), z, du, [-0.815, 0.815],
                    fmt=fmt, comment=[f"written by pycrg.write, format {fmt}"])


def points(path):
    with pycrg.RoadSurface.open(path) as r:
        u0, u1 = r.dataset.u_range()
        v0, v1 = r.dataset.v_range()
        out = []
        for a in [0.0, 0.137, 0.31, 0.5, 0.713, 0.9, 1.0]:
            for b in [0.0, 0.21, 0.5, 0.77, 1.0]:
                u = u0 + a * (u1 - u0)
                v = v0 + b * (v1 - v0)
                z = r.contact_point.uv_to_z(u, v)
                if z is not None and math.isfinite(z):
                    out.append((u, v, z))
        return out


def main():
    reference_writer_files()
    rows = []
    for f in sorted(os.listdir(HERE)):
        # belgian_block.crg is damaged in the repository (see NOTICE.md): not recorded
        if f.endswith(".crg") and f != "belgian_block.crg":
            for u, v, z in points(os.path.join(HERE, f)):
                rows.append((f, f"{u:.9f}", f"{v:.9f}", f"{z:.9e}"))
    with open(os.path.join(HERE, "reference_heights.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["file", "u_m", "v_m", "z_m"])
        w.writerows(rows)
    print(f"{len(rows)} points")


if __name__ == "__main__":
    main()
