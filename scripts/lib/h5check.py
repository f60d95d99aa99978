#!/usr/bin/python3
"""Structural checks of granosim HDF5 outputs with h5py (used by tests/test_output.cpp).

  h5check.py fields DIR/fields.h5 N M SNAPSHOTS   exit 0 if the layout matches
  h5check.py sample FILE.h5 N B                   exit 0 if the sample layout matches
Exit 3 if h5py is not available, 1 with a message on the first mismatch.
"""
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


def main(argv):
    if len(argv) >= 6 and argv[1] == "fields":
        check_fields(argv[2], int(argv[3]), int(argv[4]), int(argv[5]))
    elif len(argv) >= 5 and argv[1] == "sample":
        check_sample(argv[2], int(argv[3]), int(argv[4]))
    else:
        fail("usage: h5check.py fields FILE N M SNAPSHOTS | sample FILE N B")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
