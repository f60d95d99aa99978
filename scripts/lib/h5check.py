#!/usr/bin/python3
"""Structural checks of granosim HDF5 outputs with h5py (used by tests/test_output.cpp).

  h5check.py fields DIR/fields.h5 N M SNAPSHOTS   exit 0 if the layout matches
  h5check.py sample FILE.h5 N B                   exit 0 if the sample layout matches
Exit 3 if h5py is not available, 1 with a message on the first mismatch, 2 for bad
arguments or a file that cannot be read.
"""
import os
import sys

try:
    import h5py
    import numpy as np
except ImportError:
    sys.exit(3)


def fail(msg):
    print("h5check:", msg, file=sys.stderr)
    sys.exit(1)


def expect(cond, msg):
    if not cond:
        fail(msg)


def expect_units(d, units, where):
    """Every floating-point dataset says its units."""
    expect(d.attrs.get("units") == units,
           f"{where}: units attribute {d.attrs.get('units')!r}, expected {units!r}")


def check_fields(path, n, m, nsnap):
    with h5py.File(path, "r") as f:
        meta = f["meta"].attrs
        for key in ("deck", "version", "seed"):
            expect(key in meta, f"/meta has no attribute {key}")
        expect(isinstance(meta["deck"], str), "/meta deck is not a string")
        snaps = list(f["snapshots"].keys())
        expect(len(snaps) == nsnap, f"{len(snaps)} snapshots, expected {nsnap}")
        steps = [int(f["snapshots"][s].attrs["step"]) for s in snaps]
        expect(steps == sorted(steps), "snapshot steps not increasing")
        shapes = {"position": (n, 3), "radius": (n,), "velocity": (n, 3),
                  "orientation": (n, 4), "id": (n,), "mean_stress": (n,), "critical": (n,),
                  "critical_step": (n,), "beams": (m, 2), "intact": (m,),
                  "broken_step": (m,)}
        for s in snaps:
            g = f["snapshots"][s]
            expect(g.attrs["step"] == int(s), f"{s}: step attribute {g.attrs['step']}")
            for name, shape in shapes.items():
                expect(name in g, f"{s}: no dataset {name}")
                expect(g[name].shape == shape, f"{s}/{name}: shape {g[name].shape} != {shape}")
            expect(g["critical"].dtype == np.uint8, f"{s}/critical dtype {g['critical'].dtype}")
            expect(g["beams"].dtype == np.int32, f"{s}/beams dtype {g['beams'].dtype}")
            expect(g["id"].dtype == np.int64, f"{s}/id dtype {g['id'].dtype}")
            q = g["orientation"][...]
            expect(np.allclose(np.linalg.norm(q, axis=1), 1.0), f"{s}: orientations not unit")
            b = g["beams"][...]
            expect(b.size == 0 or (b.min() >= 0 and b.max() < n), f"{s}: beam index range")
            for name, units in (("position", "m"), ("radius", "m"), ("velocity", "m/s"),
                                ("orientation", "1"), ("mean_stress", "Pa")):
                expect_units(g[name], units, f"{s}/{name}")


def check_sample(path, n, nb):
    with h5py.File(path, "r") as f:
        expect(f.attrs["format"] == "granosim-sample", "format attribute")
        expect(f["position"].shape == (n, 3), "position shape")
        expect(f["radius"].shape == (n,), "radius shape")
        expect(f["orientation"].shape == (n, 4), "orientation shape")
        expect(f["bonds"].shape == (nb, 2), "bonds shape")
        for name in ("dir1", "dir2", "perp1", "perp2"):
            expect(f["beam_ref"][name].shape == (nb, 3), f"beam_ref/{name} shape")
        expect(f["beam_ref"]["length0"].shape == (nb,), "beam_ref/length0 shape")
        for name, units in (("position", "m"), ("radius", "m"), ("orientation", "1"),
                            ("beam_ref/length0", "m"), ("beam_ref/radius", "m"),
                            ("beam_ref/dir1", "1"), ("report/fabric", "1")):
            expect_units(f[name], units, name)


def main(argv):
    usage = "usage: h5check.py fields FILE N M SNAPSHOTS | sample FILE N B"
    if len(argv) == 2 and argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0
    kind = argv[1] if len(argv) > 1 else ""
    if not ((kind == "fields" and len(argv) == 6) or (kind == "sample" and len(argv) == 5)):
        print("h5check:", usage, file=sys.stderr)
        return 2
    try:
        counts = [int(v) for v in argv[3:]]
    except ValueError:
        print(f"h5check: expected whole numbers after the file, found {argv[3:]}",
              file=sys.stderr)
        return 2
    if not (os.path.isfile(argv[2]) and h5py.is_hdf5(argv[2])):
        print(f"h5check: {argv[2]}: not a readable HDF5 file", file=sys.stderr)
        return 2
    if kind == "fields":
        check_fields(argv[2], *counts)
    else:
        check_sample(argv[2], *counts)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
