#!/usr/bin/python3
"""Runs scripts/plot_indentation's port of measure_cone on a point set, for
tests/test_indenter.cpp to compare with core/measure/indentation.cpp.

  cone_port.py POINTS.csv AXIS_X AXIS_Z TOP CONTACT_RADIUS ELEMENT_RADIUS SECTORS

POINTS.csv: x, y, z per line (m, no header). Prints "NAME = VALUE" lines (%.17g).
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_checks import load  # noqa: E402

pi = load("plot_indentation")

points = np.loadtxt(sys.argv[1], delimiter=",", ndmin=2)
ax, az, top, cr, er = (float(a) for a in sys.argv[2:7])
g = pi.measure_cone(points, ax, az, top, cr, er, sectors=int(sys.argv[7]))
for k in ("angle_deg", "angle_spread_deg", "length", "length_spread", "surface_diameter",
          "surface_diameter_spread", "sectors_used", "points_used"):
    print(f"{k} = {g[k]:.17g}")
