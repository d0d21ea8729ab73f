#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into corpus/<target>/ (small valid inputs of every
variant each decoder reads). The files are committed; run this again after changing it.
Findings of fuzzing runs are added beside the seeds as corpus/<target>/regress-*."""
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# A 4 x 3 grid of points on a tilted plane, with normals and colours.
GRID = [(0.1 * i, 0.1 * j, 0.02 * i + 0.01 * j) for j in range(3) for i in range(4)]
TRIS = [(j * 4 + i, j * 4 + i + 1, (j + 1) * 4 + i) for j in range(2) for i in range(3)] + \
       [(j * 4 + i + 1, (j + 1) * 4 + i + 1, (j + 1) * 4 + i) for j in range(2) for i in range(3)]


def pcd_header(fields, sizes, types, counts, width, height, n, data):
    return ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
            f"FIELDS {' '.join(fields)}\nSIZE {' '.join(map(str, sizes))}\n"
            f"TYPE {' '.join(types)}\nCOUNT {' '.join(map(str, counts))}\n"
            f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n")


def lzf_literal(raw):
    """LZF stream of literal runs only (control byte L-1 < 32, then L bytes): valid LZF."""
    out = bytearray()
    for k in range(0, len(raw), 32):
        chunk = raw[k:k + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


def pcd_seeds():
    n = len(GRID)
    lines = "".join(f"{x} {y} {z}\n" for x, y, z in GRID)
    put("pcd", "ascii_xyz.pcd", pcd_header("x y z".split(), [4] * 3, "F" * 3, [1] * 3, n, 1, n, "ascii") + lines)
    # Organised 4 x 3 with NaN pixels and packed rgb (as PCL saves a Kinect frame).
    rgb = struct.unpack("<f", struct.pack("<I", 0x00ff8040))[0]
    rows = []
    for k, (x, y, z) in enumerate(GRID):
        rows.append("nan nan nan %r\n" % rgb if k % 5 == 2 else f"{x} {y} {z} {rgb!r}\n")
    put("pcd", "ascii_organised_nan_rgb.pcd",
        pcd_header("x y z rgb".split(), [4] * 4, "F" * 4, [1] * 4, 4, 3, n, "ascii") + "".join(rows))
    # Normals and a curvature field, binary.
    rec = b"".join(struct.pack("<7f", x, y, z, 0.0, -0.2, 1.0, 0.01) for x, y, z in GRID)
    put("pcd", "binary_normals.pcd",
        pcd_header("x y z normal_x normal_y normal_z curvature".split(), [4] * 7, "F" * 7, [1] * 7, n, 1, n,
                   "binary").encode() + rec)
    # A double-precision cloud with a field of COUNT 2 and an unsigned label.
    rec = b"".join(struct.pack("<3d2fI", x, y, z, 0.5, 0.25, k) for k, (x, y, z) in enumerate(GRID))
    put("pcd", "binary_double_count2.pcd",
        pcd_header("x y z uv label".split(), [8, 8, 8, 4, 4], "F F F F U".split(), [1, 1, 1, 2, 1], n, 1, n,
                   "binary").encode() + rec)
    # binary_compressed: fields stored one after the other (SoA), LZF compressed.
    soa = b"".join(struct.pack(f"<{n}f", *[p[c] for p in GRID]) for c in range(3))
    comp = lzf_literal(soa)
    put("pcd", "binary_compressed_xyz.pcd",
        pcd_header("x y z".split(), [4] * 3, "F" * 3, [1] * 3, n, 1, n, "binary_compressed").encode()
        + struct.pack("<II", len(comp), len(soa)) + comp)


def ply_seeds():
    n = len(GRID)
    head = lambda fmt, faces, extra="": (f"ply\nformat {fmt} 1.0\ncomment sweep fuzz seed\n"
                                         f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
                                         f"{extra}" + (f"element face {len(TRIS)}\nproperty list uchar int vertex_indices\n"
                                                       if faces else "") + "end_header\n")
    body = "".join(f"{x} {y} {z}\n" for x, y, z in GRID)
    put("ply", "ascii_points.ply", head("ascii", False) + body)
    put("ply", "ascii_mesh.ply", head("ascii", True) + body + "".join(f"3 {a} {b} {c}\n" for a, b, c in TRIS))
    extra = "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
    vb = b"".join(struct.pack("<6f3B", x, y, z, 0, 0, 1, 200, 100, 50) for x, y, z in GRID)
    fb = b"".join(struct.pack("<B3i", 3, a, b, c) for a, b, c in TRIS)
    put("ply", "binary_le_mesh_normals.ply", head("binary_little_endian", True, extra).encode() + vb + fb)
    vb = b"".join(struct.pack(">3f", x, y, z) for x, y, z in GRID)
    fb = b"".join(struct.pack(">B3i", 3, a, b, c) for a, b, c in TRIS)
    put("ply", "binary_be_mesh.ply", head("binary_big_endian", True).encode() + vb + fb)
    # An element before the vertices (a camera block), which readers must skip by its size.
    pre = "ply\nformat ascii 1.0\nelement camera 1\nproperty float view_px\nproperty float view_py\n" \
          f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0\n"
    put("ply", "ascii_element_before_vertex.ply", pre + body)


def obj_stl_seeds():
    v = "".join(f"v {x} {y} {z}\n" for x, y, z in GRID)
    put("obj", "triangles.obj", "# sweep fuzz seed\no plate\n" + v + "".join(f"f {a+1} {b+1} {c+1}\n" for a, b, c in TRIS))
    vn = "vn 0 0 1\nvt 0 0\n"
    put("obj", "quads_slashes.obj", v + vn + "f 1/1/1 2/1/1 6/1/1 5/1/1\nf 2//1 3//1 7//1 6//1\nf -1 -2 -3\n")
    def normal(a, b, c):
        ax, ay, az = [GRID[b][k] - GRID[a][k] for k in range(3)]
        bx, by, bz = [GRID[c][k] - GRID[a][k] for k in range(3)]
        nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        s = math.sqrt(nx * nx + ny * ny + nz * nz) or 1
        return nx / s, ny / s, nz / s
    asc = "solid plate\n"
    for t in TRIS:
        asc += "  facet normal %f %f %f\n    outer loop\n" % normal(*t)
        for k in t:
            asc += "      vertex %f %f %f\n" % GRID[k]
        asc += "    endloop\n  endfacet\n"
    put("stl", "ascii.stl", asc + "endsolid plate\n")
    b = bytearray(b"binary stl written by sweep's fuzz seeds".ljust(80, b" "))
    b += struct.pack("<I", len(TRIS))
    for t in TRIS:
        b += struct.pack("<3f", *normal(*t))
        for k in t:
            b += struct.pack("<3f", *GRID[k])
        b += struct.pack("<H", 0)
    put("stl", "binary.stl", bytes(b))


def png(width, height, bit_depth, colour_type, rows):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
    raw = b"".join(b"\x00" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def depth_png(w=4, h=3, mm=1000):
    return png(w, h, 16, 0, [b"".join(struct.pack(">H", (mm + 10 * (x + y)) * 5) for x in range(w)) for y in range(h)])


def colour_png(w=4, h=3):
    return png(w, h, 8, 2, [b"".join(bytes([40 * x, 60 * y, 128]) for x in range(w)) for y in range(h)])


def png_seeds():
    put("png", "depth16.png", depth_png())
    put("png", "colour_rgb8.png", colour_png())
    put("png", "gray8.png", png(3, 2, 8, 0, [b"\x10\x20\x30", b"\x40\x50\x60"]))
    put("png", "rgba8.png", png(2, 2, 8, 6, [b"\x01\x02\x03\xff\x04\x05\x06\x80", b"\x07\x08\x09\x00\x0a\x0b\x0c\xff"]))


def bundle(files):
    out = bytearray(b"SWB1") + struct.pack("<I", len(files))
    for path, data in files:
        p = path.encode()
        if isinstance(data, str):
            data = data.encode()
        out += struct.pack("<I", len(p)) + p + struct.pack("<Q", len(data)) + data
    return bytes(out)


def bundle_seeds():
    intr = json.dumps({"width": 4, "height": 3, "fx": 3.0, "fy": 3.0, "cx": 2.0, "cy": 1.5, "depth_scale": 5000})
    frames = "# DEPTH_PNG COLOR_PNG tx ty tz qx qy qz qw\n" \
             "depth/000.png color/000.png 0 0 1 0 0 0 1\ndepth/001.png - 0.1 0 1 0 0 0.0499792 0.9987503\n"
    put("bundle", "rgbd.swb", bundle([("intrinsics.json", intr), ("frames.txt", frames),
                                      ("depth/000.png", depth_png()), ("depth/001.png", depth_png(mm=1100)),
                                      ("color/000.png", colour_png())]))
    assoc = "0.0 rgb/0.png 0.0 depth/0.png\n0.5 rgb/1.png 0.5 depth/1.png\n"
    gt = "# timestamp tx ty tz qx qy qz qw\n-0.05 0 0 1 0 0 0 1\n0.05 0.02 0 1 0 0 0 1\n"
    gt += "0.46 0.18 0 1 0 0 0.0998334 0.9950042\n0.54 0.2 0 1 0 0 0.0998334 0.9950042\n"
    cam = "fx 3.0\nfy 3.0\ncx 2.0\ncy 1.5\n"
    put("bundle", "tum.swb", bundle([("associations.txt", assoc), ("groundtruth.txt", gt), ("camera_intrinsics.txt", cam),
                                     ("depth/0.png", depth_png()), ("depth/1.png", depth_png(mm=900)),
                                     ("rgb/0.png", colour_png()), ("rgb/1.png", colour_png())]))
    put("bundle", "cloud.swb", bundle([("cloud.pcd", open(os.path.join(CORPUS, "pcd", "ascii_xyz.pcd"), "rb").read())]))


def upload_seeds():
    # Op scripts for fuzz_upload.cc: op code, id slot, then the op's fields (little endian).
    begin = lambda slot, size, csize, count, crc: bytes([0, slot, 1]) + struct.pack("<IIII", size, csize, count, crc) + b"\x00"
    payload = bytes(range(256)) * 9  # 2304 bytes: three chunks of 1 KiB (the smallest allowed)
    crc = zlib.crc32(payload) & 0xffffffff
    chunk = lambda slot, idx, data: bytes([1, slot, idx]) + struct.pack("<I", len(data)) + data + b"\x01"
    commit = lambda slot, c: bytes([2, slot]) + struct.pack("<I", c)
    put("upload", "one_chunk.bin", begin(0, len(payload), 4096, 1, crc) + chunk(2, 0, payload) + commit(2, crc))
    put("upload", "two_chunks_resume.bin", begin(0, len(payload), 1024, 3, crc) + chunk(2, 2, payload[2048:])
        + chunk(2, 0, payload[:1024]) + begin(2, len(payload), 1024, 3, crc) + chunk(2, 1, payload[1024:2048])
        + commit(2, crc))
    put("upload", "abort_expire.bin", begin(0, 2000, 1024, 2, 0) + bytes([3, 2]) + bytes([4, 0]) + commit(2, 0))


def json_seeds(root):
    poly = [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]]
    put("json_mission", "transit.json", json.dumps({
        "format": "sweep.mission.v1", "start": [0, -1, 0.5], "weights": [1, 1, 1], "objective": "transit",
        "sensor_width": 0.05, "surfaces": [{"id": "w01", "polygon": poly},
                                           {"id": "w02", "polygon": [[2, 0, 0], [3, 0, 0], [3, 0, 1], [2.5, 0, 1.5], [2, 0, 1]],
                                            "holes": [[[2.4, 0, 0.4], [2.6, 0, 0.4], [2.6, 0, 0.6]]]}]}))
    put("json_mission", "total_inline_mesh.json", json.dumps({
        "format": "sweep.mission.v1", "start": [0, -1, 0.5], "objective": "total", "sensor_width": 0.1,
        "solver": {"name": "exact", "time_limit_s": 1},
        "surfaces": [{"id": "m", "mesh": {"vertices": [list(p) for p in GRID], "faces": [list(t) for t in TRIS]}}]}))
    put("json_mission_result", "result.json", json.dumps({
        "format": "sweep.mission_result.v1", "status": "optimal", "solver": "exact", "objective": "transit",
        "start": [0, -1, 0.5], "weights": [1, 1, 1], "cost": 2.0, "lower_bound": 2.0, "gap": 0.0, "seconds": 0.01,
        "sequence": [{"surface": "w01", "entry": [0, 0, 0], "exit": [1, 0, 1], "path_length": 0.0},
                     {"surface": "w02", "entry": [2, 0, 0], "exit": [3, 0, 1], "path_length": 0.0}]}))
    wps = [{"p": [0.05 + 0.1 * (k % 5), 0.0, 0.05 + 0.1 * (k // 5)], "n": [0, -1, 0]} for k in range(15)]
    put("json_path", "path.json", json.dumps({
        "format": "sweep.path.v1", "surface": "w01", "sensor_width": 0.1, "standoff": 0.0, "length": 1.4,
        "area": 0.15, "coverage": 1.0, "max_gap": 0.0, "seconds": 0.01, "waypoints": wps}))
    put("json_path", "path_short.json", json.dumps({
        "format": "sweep.path.v1", "surface": "w01", "sensor_width": 0.1, "standoff": 0.02, "length": 0.3, "area": 0.04,
        "coverage": 0.9, "max_gap": 0.01, "seconds": 0.0, "waypoints": wps[:4]}))
    put("json_perception", "empty.json", "{}")
    put("json_perception", "options.json", json.dumps({"voxel_size_m": 0.02, "truncation_m": 0.06,
                                                        "downsample_leaf_m": 0.02, "depth_max_m": 2.5}))
    # Documents written by the demo, when present (their formats are the contracts').
    demo = os.path.join(root, "demo-out")
    for src, target, name in [("scene.json", "json_scene", "demo_scene.json"),
                              ("mission.json", "json_mission_result", "demo_result.json"),
                              ("trajectory2.json", "json_trajectory", "demo_trajectory.json")]:
        p = os.path.join(demo, src)
        if os.path.exists(p):
            put(target, name, open(p, "rb").read())


def urdf_seeds(root):
    put("urdf", "two_links.urdf", """<?xml version="1.0"?>
<robot name="arm2">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision></link>
  <link name="probe_tip"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <joint name="joint_1" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="joint_2" type="continuous"><parent link="upper"/><child link="probe_tip"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit velocity="1" effort="10"/></joint>
</robot>
""")
    put("urdf", "quadruped_gen3.urdf", open(os.path.join(root, "config/robots/quadruped_gen3.urdf"), "rb").read())


def config_seeds(root):
    put("sweepd_config", "sweepd.yaml", open(os.path.join(root, "config/sweepd.yaml"), "rb").read())
    put("sweepd_config", "minimal.yaml", "robot: r1\nstore_dir: /tmp/x\nrobot_body_dofs: true\n")


if __name__ == "__main__":
    root = os.path.dirname(os.path.dirname(HERE))
    pcd_seeds()
    ply_seeds()
    obj_stl_seeds()
    png_seeds()
    bundle_seeds()
    upload_seeds()
    json_seeds(root)
    urdf_seeds(root)
    config_seeds(root)
