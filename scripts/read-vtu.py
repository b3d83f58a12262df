#!/usr/bin/env python3
"""Reads a .vtu with meshio (an independent VTK reader) and prints a line for the points and
each point-data array: its name, its rows and columns, the sum of its values, its first and its
last value (floats in Python's round-trip form), then a line `cells N`.
Used by tests/vtk.rs to check that pidsph's snapshots read in another reader as written.
Usage: read-vtu.py FILE.vtu"""
import sys

import meshio

mesh = meshio.read(sys.argv[1])
arrays = {"Points": mesh.points}
arrays.update(mesh.point_data)
for name, values in arrays.items():
    flat = values.reshape(-1)
    rows = values.shape[0]
    columns = values.shape[1] if values.ndim > 1 else 1
    total = float(flat.astype("float64").sum())
    print(name, rows, columns, repr(total), repr(float(flat[0])), repr(float(flat[-1])))
print("cells", sum(len(block.data) for block in mesh.cells))
