#!/usr/bin/env python3
"""Writes tests/data/proj_reference.csv: reference coordinates computed by PROJ
(through pyproj) for the CRS transforms evroute's tests check to 1 mm.

    pip install pyproj && python3 scripts/make_proj_reference.py

and tests/data/mvk_thin_reference.csv (PDAL mvk-thin.las in US survey feet).
"""
import csv
import os

from pyproj import Transformer, proj_version_str

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = {
    # Spain (UTM 30N, ETRS89): the paper's PNOA data.
    ("EPSG:4326", "EPSG:25830"): [(-3.7038, 40.4168), (-5.9845, 37.3891), (-0.3763, 39.4699),
                                  (-2.9350, 43.2630), (-4.4214, 36.7213), (-1.6432, 42.8125),
                                  (-3.0000, 40.0000), (-5.6635, 43.5453), (-0.8773, 41.6488),
                                  (-4.0226, 39.8628), (-2.4637, 36.8340), (-5.8447, 43.3614)],
    # Portugal / Galicia (UTM 29N, WGS 84).
    ("EPSG:4326", "EPSG:32629"): [(-8.6291, 41.1579), (-9.1393, 38.7223), (-8.5448, 42.8782),
                                  (-7.8637, 42.3358), (-8.0000, 40.0000), (-6.7617, 41.8057),
                                  (-8.4115, 43.3623), (-7.9304, 37.0194), (-9.4, 39.3),
                                  (-6.2, 38.9), (-8.9, 40.6), (-7.1, 42.0)],
    # Back again.
    ("EPSG:25830", "EPSG:4326"): [(440290.458, 4474257.382), (500000.0, 4000000.0),
                                  (300000.0, 4700000.0), (700000.0, 4300000.0)],
    # US survey feet (New Mexico Central, NAD83(HARN)) to its own geographic CRS, as in PDAL test1_4.las.
    ("EPSG:2903", "EPSG:4152"): [(1500000.0, 1500000.0), (1700000.0, 1200000.0)],
}


def main():
    path = os.path.join(ROOT, "tests", "data", "proj_reference.csv")
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["src", "dst", "x_in", "y_in", "x_out", "y_out"])
        for (src, dst), pts in CASES.items():
            t = Transformer.from_crs(src, dst, always_xy=True)
            for x, y in pts:
                xo, yo = t.transform(x, y)
                w.writerow([src, dst, repr(x), repr(y), repr(xo), repr(yo)])
    print(f"wrote {path} with PROJ {proj_version_str}")




def mvk_thin():
    """tests/data/mvk_thin_reference.csv: the first points of PDAL's mvk-thin.las
    (ProjectedCSType 26995, ProjLinearUnits and VerticalUnits 9003 = US survey
    foot) as file numbers and as NAD83 lon/lat computed by PROJ from EPSG:26995
    after converting the feet to metres (1200/3937 m per US survey foot)."""
    import struct
    las = os.path.join(ROOT, "tests", "data", "real-las", "PDAL__mvk-thin.las")
    b = open(las, "rb").read()
    off, = struct.unpack_from("<I", b, 96)
    rl, = struct.unpack_from("<H", b, 105)
    sc = struct.unpack_from("<3d", b, 131)
    of = struct.unpack_from("<3d", b, 155)
    t = Transformer.from_crs("EPSG:26995", "EPSG:4269", always_xy=True)
    ft = 1200.0 / 3937.0
    path = os.path.join(ROOT, "tests", "data", "mvk_thin_reference.csv")
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", "x_file", "y_file", "z_file", "lon", "lat", "z_m"])
        for i in range(0, 6280, 628):
            x, y, z = struct.unpack_from("<3i", b, off + i * rl)
            x, y, z = x * sc[0] + of[0], y * sc[1] + of[1], z * sc[2] + of[2]
            lon, lat = t.transform(x * ft, y * ft)
            w.writerow([i, repr(x), repr(y), repr(z), repr(lon), repr(lat), repr(z * ft)])
    print(f"wrote {path} with PROJ {proj_version_str}")


if __name__ == "__main__":
    main()
    mvk_thin()
