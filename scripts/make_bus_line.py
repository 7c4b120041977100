#!/usr/bin/env python3
"""Writes data/bus_line.csv: an invented urban bus line in evroute's section-table format
(id, x_ini_m, radius_m, z_m). Not a surveyed road: a plausible town route of straights between
junctions, 90-degree turns of 12-25 m radius, a few gentle bends, and a 35 m climb at up to 6 %,
made to exercise stops, comfort limits and a posted speed (examples/bus_line.toml)."""
import math

# (kind, value): ("line", length_m) or ("turn", radius_m signed, angle_deg)
plan = [
    ("line", 420), ("turn", 18, 90), ("line", 310), ("turn", -150, 35), ("line", 540),
    ("turn", -20, 90), ("line", 260), ("turn", 25, 90), ("line", 680), ("turn", 300, 25),
    ("line", 450), ("turn", -15, 90), ("line", 380), ("turn", 12, 90), ("line", 220),
    ("turn", -200, 40), ("line", 610), ("turn", 22, 90), ("line", 500), ("turn", -18, 90),
    ("line", 330), ("turn", 120, 45), ("line", 470), ("turn", -25, 90), ("line", 560),
]
# elevation: grade (%) by chainage band, a climb in the middle of the line
grades = [(0, 0.5), (1200, 2.0), (2400, 6.0), (2900, 4.5), (3500, -1.0), (4800, -3.0), (6000, 0.8)]


def grade_at(s):
    g = grades[0][1]
    for start, value in grades:
        if s >= start:
            g = value
    return g / 100.0


def z_at(s, z0=112.0, step=1.0):
    z, t = z0, 0.0
    while t + step <= s:
        z += grade_at(t) * step
        t += step
    return z + grade_at(t) * (s - t)


rows, s = [], 0.0
for kind, *v in plan:
    if kind == "line":
        length, radius = v[0], math.inf
    else:
        radius, angle = v
        length = abs(radius) * math.radians(angle)
    rows.append((s, radius))
    s += length
with open("data/bus_line.csv", "w") as f:
    f.write("id,x_ini_m,radius_m,z_m\n")
    for k, (start, radius) in enumerate(rows, 1):
        r = "inf" if math.isinf(radius) else f"{radius:g}"
        f.write(f"{k},{start:.3f},{r},{z_at(start):.4f}\n")
print(f"{len(rows)} sections, {s:.1f} m, finish z {z_at(s):.3f} m")
