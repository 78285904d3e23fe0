#!/usr/bin/env python3
"""Regenerates the binary and malformed mesh fixtures in tests/data (run from anywhere).

The expected errors for the files in bad/ are asserted in crates/mesh/tests/io_malformed.rs;
bad/README.md lists what each file is.
"""
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "bad")


def write(path, data):
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def stl_record(a, b, c):
    return struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *p) for p in (a, b, c)) + b"\0\0"


# igea-style big-endian PLY with a tristrips element (a 3x2 grid; two strips, the second
# with degenerate parity-changing triangles).
grid = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0)]
strip = [3, 0, 4, 1, 5, 2, -1, 0, 1, 4, 4, 5]
header = (
    "ply\nformat binary_big_endian 1.0\ncomment igea-style tristrips\n"
    f"element vertex {len(grid)}\nproperty float x\nproperty float y\nproperty float z\n"
    "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
)
body = b"".join(struct.pack(">3f", *p) for p in grid)
body += struct.pack(">i", len(strip)) + b"".join(struct.pack(">i", i) for i in strip)
write(os.path.join(HERE, "tristrips_be.ply"), header.encode() + body)

# --- malformed inputs ---------------------------------------------------------------------
quad_v = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
ply_header = (
    "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
    "property float y\nproperty float z\nelement face 2\n"
    "property list uchar int vertex_indices\nend_header\n"
).encode()
ply_body = b"".join(struct.pack("<3f", *p) for p in quad_v)
ply_body += b"\x03" + struct.pack("<3i", 0, 1, 2) + b"\x03" + struct.pack("<3i", 0, 2, 3)
# Cut inside the second face: 48 bytes of vertices, 13 of face 0, then 7 of face 1.
write(os.path.join(BAD, "truncated_binary.ply"), ply_header + ply_body[: 48 + 13 + 7])

stl = b"solid but actually binary".ljust(80, b" ") + struct.pack("<I", 4)
stl += b"".join(stl_record(*t) for t in [quad_v[:3], [quad_v[0], quad_v[2], quad_v[3]]] * 2)
write(os.path.join(BAD, "truncated_binary.stl"), stl[: 84 + 2 * 50 + 30])

huge_stl = b"binary stl".ljust(80, b"\0") + struct.pack("<I", 1_000_000_000)
write(os.path.join(BAD, "huge_count.stl"), huge_stl + stl_record(*quad_v[:3]))

write(
    os.path.join(BAD, "huge_count.ply"),
    "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
    "property float y\nproperty float z\nelement face 0\n"
    "property list uchar int vertex_indices\nend_header\n" + "\0" * 64,
)

write(
    os.path.join(BAD, "wrong_counts.off"),
    "OFF\n# 4 vertices, claims 3 faces but has 2\n4 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
)
write(
    os.path.join(BAD, "wrong_counts.ply"),
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 3\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
)
write(os.path.join(BAD, "non_numeric.obj"), "v 0 0 0\nv 1 0 0\nv 1 zero 0\nf 1 2 3\n")
write(os.path.join(BAD, "non_numeric.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 two\n")
write(os.path.join(BAD, "index_out_of_range.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 9\n")
write(os.path.join(BAD, "index_out_of_range.off"), "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 5\n")
write(
    os.path.join(BAD, "index_out_of_range.ply"),
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
)
neg = (
    "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
    "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
).encode()
neg += b"".join(struct.pack(">3d", *p) for p in quad_v[:3]) + b"\x03" + struct.pack(">3i", 0, 1, -2)
write(os.path.join(BAD, "negative_index.ply"), neg)
write(os.path.join(BAD, "nan_coordinate.obj"), "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n")
write(os.path.join(BAD, "zero_index.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
write(os.path.join(BAD, "two_corner_face.obj"), "v 0 0 0\nv 1 0 0\nf 1 2\n")
write(
    os.path.join(BAD, "unterminated_header.ply"),
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
)
write(os.path.join(BAD, "empty.obj"), "")
rng = random.Random(20240613)
garbage = bytes([0x7F, 0x00, 0xFF, 0x13]) + bytes(rng.randrange(256) for _ in range(996))
write(os.path.join(BAD, "garbage.bin"), garbage)
print("stl count in garbage:", struct.unpack("<I", garbage[80:84])[0])
