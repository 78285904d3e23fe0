#!/usr/bin/env python3
"""Writes generated seeds into fuzz/corpus/: `validate/*` (arrays in the encoding below) and
small valid OFF, STL (ascii and binary) and PLY files for the reader targets.

Encoding of the `validate` seeds (must match `decode_arrays` in fuzz/src/lib.rs): byte 0 the vertex count (<= 64),
byte 1 flags (bits 0-4 repair options, bit 5 paper scheme, bit 6 force_svd), then per
coordinate either a grid byte t < 0x80 meaning (t - 64) / 8 or 0xff and a little-endian f64,
then faces as index bytes (< 0xff, else 0xff and a little-endian u32).
"""
import math
import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def coord(x):
    t = x * 8 + 64
    if math.isfinite(t) and t == int(t) and 0 <= t < 0x80 and not (x == 0 and math.copysign(1, x) < 0):
        return bytes([int(t)])
    return b"\xff" + struct.pack("<d", x)


def index(i):
    return bytes([i]) if 0 <= i < 0xFF else b"\xff" + struct.pack("<I", i & 0xFFFFFFFF)


def encode(positions, faces, flags):
    assert len(positions) <= 64 and len(faces) <= 128
    out = bytes([len(positions), flags])
    for p in positions:
        out += b"".join(coord(c) for c in p)
    for f in faces:
        out += b"".join(index(i) for i in f)
    return out


def read_obj(path):
    v, f = [], []
    for line in path.read_text().splitlines():
        t = line.split()
        if t and t[0] == "v":
            v.append([float(x) for x in t[1:4]])
        elif t and t[0] == "f":
            c = [int(x.split("/")[0]) - 1 for x in t[1:]]
            f += [[c[0], c[k], c[k + 1]] for k in range(1, len(c) - 1)]
    return v, f


def icosahedron():
    g = (1 + 5 ** 0.5) / 2
    v = [[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0], [0, -1, g], [0, 1, g],
         [0, -1, -g], [0, 1, -g], [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    return v, f


def grid(k):
    v = [[i / 2, j / 2, ((i - k / 2) ** 2 + (j - k / 2) ** 2) / 16] for j in range(k) for i in range(k)]
    f = []
    for j in range(k - 1):
        for i in range(k - 1):
            a = j * k + i
            f += [[a, a + 1, a + k + 1], [a, a + k + 1, a + k]]
    return v, f


def normal(p, f):
    a, b, c = (p[i] for i in f)
    u = [b[k] - a[k] for k in range(3)]
    w = [c[k] - a[k] for k in range(3)]
    return [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]


def format_seeds(corpus, name, v, f):
    """Valid files of one mesh in OFF, ascii and binary STL, ascii and binary PLY."""
    files = {}
    files["read_off/" + name + ".off"] = (
        "OFF\n%d %d 0\n" % (len(v), len(f))
        + "".join("%r %r %r\n" % tuple(p) for p in v)
        + "".join("3 %d %d %d\n" % tuple(t) for t in f)
    ).encode()
    stl = "solid %s\n" % name
    for t in f:
        stl += "facet normal %r %r %r\nouter loop\n" % tuple(normal(v, t))
        stl += "".join("vertex %r %r %r\n" % tuple(v[i]) for i in t)
        stl += "endloop\nendfacet\n"
    files["read_stl/" + name + "_ascii.stl"] = (stl + "endsolid %s\n" % name).encode()
    binary = b"binary " + name.encode()
    binary = binary.ljust(80, b" ") + struct.pack("<I", len(f))
    for t in f:
        binary += struct.pack("<3f", *normal(v, t))
        binary += b"".join(struct.pack("<3f", *v[i]) for i in t) + b"\0\0"
    files["read_stl/" + name + "_binary.stl"] = binary
    header = "ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
    header += "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
    files["read_ply/" + name + "_ascii.ply"] = (
        header % ("ascii", len(v), len(f))
        + "".join("%r %r %r\n" % tuple(p) for p in v)
        + "".join("3 %d %d %d\n" % tuple(t) for t in f)
    ).encode()
    files["read_ply/" + name + "_binary.ply"] = (
        (header % ("binary_little_endian", len(v), len(f))).encode()
        + b"".join(struct.pack("<3f", *p) for p in v)
        + b"".join(struct.pack("<B3i", 3, *t) for t in f)
    )
    for rel, data in files.items():
        for path in (corpus / rel, corpus / "read_any" / Path(rel).name):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)


def main():
    corpus = Path(sys.argv[1])
    out = corpus / "validate"
    out.mkdir(parents=True, exist_ok=True)
    tet = ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    meshes = {
        "tetrahedron": tet,
        "icosahedron": icosahedron(),
        "grid5": grid(5),
        "grid8": grid(8),
        "nan": ([[0, 0, 0], [1, 0, 0], [0, float("nan"), 0]], [[0, 1, 2]]),
        "inf": ([[0, 0, 0], [float("inf"), 0, 0], [0, 1, 0]], [[0, 1, 2]]),
        "huge": ([[0, 0, 0], [1e300, 0, 0], [0, 1e300, 0], [0, 0, 1e300]], tet[1]),
        "tiny": ([[0, 0, 0], [5e-324, 0, 0], [0, 1e-310, 0], [0, 0, 1e-300]], tet[1]),
        "out_of_range": (tet[0], [[0, 1, 4]]),
        "out_of_range_u32": (tet[0], [[0, 1, 0xFFFFFFFF]]),
        "repeated": (tet[0], [[0, 1, 1]]),
    }
    for name in ["flipped_face", "mobius", "nonmanifold_edge"]:
        meshes[name] = read_obj(ROOT / "tests/data/topology" / f"{name}.obj")
    for name, (v, f) in meshes.items():
        for flags in (0x00, 0x1F, 0x20, 0x40):
            (out / f"{name}_{flags:02x}").write_bytes(encode(v, f, flags))
    for name in ["tetrahedron", "icosahedron", "grid5"]:
        format_seeds(corpus, name, *meshes[name])


if __name__ == "__main__":
    main()
