#!/usr/bin/env python3
"""Calibrate from a recording held in numpy arrays and export for 3D Slicer (docs/python.md).

Usage: solve_recorded.py RECORDING.npz [ImageToTool.tfm]
RECORDING.npz holds `poses`, (N, 4, 4) tooltip poses in the robot/tracker base [mm], and
`points`, (N, 2) where the fiducial (AE, pointer tip or cross-wire) appears in the image,
(column x, depth z) in pixels from the probe-face centre.
"""
import sys

import numpy as np

import aecal

rec = np.load(sys.argv[1])
data = aecal.Dataset(rec["poses"], rec["points"], unit="px")
result = aecal.solve(data, scale=True)  # --scale: pixel spacing [mm/px] estimated with X
print(result.observability.message or result.observability.verdict)
if not result.usable:
    sys.exit(f"no calibration: {result.summary.termination}")
print("X = ImageToTool [mm]:\n", np.array2string(result.X, precision=4, suppress_small=True))
print("pixel spacing [mm/px]:", result.scale, " corner sigma [mm]:", result.corner_sigma_mm)
out = sys.argv[2] if len(sys.argv) > 2 else "ImageToTool.tfm"
aecal.export(result, "tfm", out)  # Slicer: Data > Add Data, loads as a linear transform
print("wrote", out)
