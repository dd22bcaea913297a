#!/usr/bin/env python3
"""Prints the YAML boxes of a wall whose only opening is a band around a profile curve.

Used to write deploy/scenarios/plate-u-hole.yaml (paper §5.1, Fig. 6): the profile is the
paper-steel-plate bent to d = 0.38 m (deformctl solve --object deploy/objects/paper-steel-plate.yaml
--constraint 0.38 prints its samples), placed with its first held edge at (x, z) = FOOT. Each
column of the wall, COLUMN wide, leaves free every z within BAND of the profile; the same rule as
tests/planner/roadmap/u_hole_world.h.
usage: u_hole_wall.py PROFILE_FILE   (lines "x z" in the plate's frame O)
"""
import math
import sys

FOOT = (-0.19, 0.03)
BAND = 0.03
COLUMN = 0.01
X0, X1, Z0, Z1 = -0.35, 0.35, 0.0, 0.2
Y0, Y1 = -0.01, 0.01


def distance(profile, x, z):
    best = 1e9
    for (ax, az), (bx, bz) in zip(profile, profile[1:]):
        dx, dz = bx - ax, bz - az
        t = max(0.0, min(1.0, ((x - ax) * dx + (z - az) * dz) / (dx * dx + dz * dz)))
        best = min(best, math.hypot(ax + t * dx - x, az + t * dz - z))
    return best


def main():
    profile = []
    for line in open(sys.argv[1]):
        x, z = map(float, line.split())
        profile.append((FOOT[0] + x, FOOT[1] + z))
    x0 = X0
    while x0 < X1 - 1e-9:
        x1 = min(x0 + COLUMN, X1)
        lo, hi = 1e9, -1e9
        for i in range(5):
            x = x0 + (x1 - x0) * i / 4.0
            z = Z0
            while z <= Z1 + 1e-9:
                if distance(profile, x, z) <= BAND:
                    lo, hi = min(lo, z), max(hi, z)
                z += 0.001
        spans = [(Z0, Z1)] if lo > hi else [(Z0, lo), (hi, Z1)]
        for a, b in spans:
            if b - a > 1e-9:
                print(f"    - {{name: wall, min: [{x0:.3f}, {Y0}, {a:.3f}], max: [{x1:.3f}, {Y1}, {b:.3f}]}}")
        x0 = x1


main()
