"""Reads a Rerun recording with the Python reader of the rerun-sdk wheel and
prints, as JSON, `entities`: for each entity path the rows of its recording
store, the `sim_time` of the row in nanoseconds (-1 for static data) and the
number of instances of each component in it; and `views`: the class and
origin of each view of its blueprint. Used by tests/viz_recording.rs.

Usage: python read_recording.py FILE.rrd
"""

import json
import sys

import rerun.experimental as rx


def views(reader):
    out = []
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            if "ViewBlueprint:class_identifier" in batch.schema.names:
                kinds = batch.column("ViewBlueprint:class_identifier").to_pylist()
                origins = batch.column("ViewBlueprint:space_origin").to_pylist()
                out += [[k[0], o[0]] for k, o in zip(kinds, origins)]
    return sorted(out)


def main(path):
    reader = rx.RrdReader(path)
    rows = {}
    for chunk in reader.stream().to_chunks():
        if chunk.entity_path.startswith("/__"):
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "sim_time" in names:
            times = batch.column("sim_time").cast("int64").to_pylist()
        else:
            times = [-1] * batch.num_rows
        components = [n for n in names if batch.schema.field(n).metadata.get(b"rerun:kind") == b"data"]
        lengths = {n: batch.column(n).value_lengths().to_pylist() for n in components}
        out = rows.setdefault(chunk.entity_path, [])
        for i, t in enumerate(times):
            out.append([t, {n: lengths[n][i] or 0 for n in components if lengths[n][i] is not None}])
    json.dump({"entities": rows, "views": views(reader)}, sys.stdout, sort_keys=True)


if __name__ == "__main__":
    main(sys.argv[1])
