"""Reads a frame series written by `shatter impact --frames-every` back with
meshio (the ParaView side: frames.pvd and its .vtu files) and with a plain
reader of extended XYZ (the OVITO side), and prints what it found as JSON
for host/tests/frames_series.rs to check.

Usage: python read_frames.py FRAMES_DIR
"""

import json
import os
import re
import sys
import xml.etree.ElementTree as ET

import meshio

d = sys.argv[1]
out = {"pvd": [], "xyz": []}
for ds in ET.parse(os.path.join(d, "frames.pvd")).getroot().iter("DataSet"):
    m = meshio.read(os.path.join(d, ds.get("file")))
    cells = {c.type: len(c.data) for c in m.cells}
    out["pvd"].append({
        "file": ds.get("file"),
        "time": float(ds.get("timestep")),
        "points": int(m.points.shape[0]),
        "vertices": cells.get("vertex", 0),
        "lines": cells.get("line", 0),
        "fragment": [int(x) for x in m.point_data["fragment"].reshape(-1)],
        "broken_beams": int(m.point_data["broken_beams"].sum()),
        "velocity_components": int(m.point_data["velocity"].shape[1]),
    })

with open(os.path.join(d, "frames.xyz")) as f:
    lines = f.read().splitlines()
i = 0
while i < len(lines):
    n = int(lines[i])
    comment = lines[i + 1]
    props = re.search(r"Properties=(\S+)", comment).group(1).split(":")
    names = props[0::3]
    widths = [int(w) for w in props[2::3]]
    col = sum(widths[: names.index("fragment")])
    rows = [lines[i + 2 + k].split() for k in range(n)]
    out["xyz"].append({
        "time": float(re.search(r"Time=(\S+)", comment).group(1)),
        "points": n,
        "fragment": [int(r[col]) for r in rows],
    })
    i += n + 2
print(json.dumps(out))
