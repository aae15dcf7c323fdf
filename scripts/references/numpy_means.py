#!/usr/bin/env python3
"""The mean colours of tests/tests/io_fixtures.rs (`PCD_FIXTURES`, `PLY_FIXTURES`),
computed by a reader independent of lense: NumPy over the raw bytes of each PCD (ascii,
binary, binary_compressed with LZF) and binary little-endian PLY fixture.

Prints one line per file: name, point count, mean r g b (4 decimals, as in the tests), and
for PLY the face count. Usage: numpy_means.py SHARED_FOLDER (see README.md)."""
import sys
from pathlib import Path

import numpy as np

SIZES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4",
         ("U", 8): "u8", ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8"}


def lzf_decompress(data: bytes, size: int) -> bytes:
    out = bytearray()
    i = 0
    while i < len(data):
        ctrl = data[i]
        i += 1
        if ctrl < 32:
            out += data[i:i + ctrl + 1]
            i += ctrl + 1
        else:
            length = ctrl >> 5
            if length == 7:
                length += data[i]
                i += 1
            ref = len(out) - ((ctrl & 0x1F) << 8) - data[i] - 1
            i += 1
            for k in range(length + 2):
                out.append(out[ref + k])
    assert len(out) == size, (len(out), size)
    return bytes(out)


def read_pcd(path: Path):
    raw = path.read_bytes()
    header, pos = {}, 0
    while True:
        end = raw.index(b"\n", pos) + 1
        line = raw[pos:end].decode().split()
        pos = end
        if not line or line[0].startswith("#"):
            continue
        header[line[0]] = line[1:]
        if line[0] == "DATA":
            break
    names = header["FIELDS"]
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(names))]
    types = header.get("TYPE", ["F"] * len(names))
    dtype = np.dtype([(n, SIZES[(t, int(s))], (c,)) if c > 1 else (n, SIZES[(t, int(s))])
                      for n, t, s, c in zip(names, types, header["SIZE"], counts)])
    n = int(header["POINTS"][0]) if "POINTS" in header else int(header["WIDTH"][0])
    encoding = header["DATA"][0]
    if encoding == "ascii":
        text = np.loadtxt(raw[pos:].decode().splitlines(), dtype=np.float64, ndmin=2)
        cloud = {name: text[:, i] for i, name in enumerate(names)}
        for colour in ("rgb", "rgba"):
            if colour in cloud:
                # Float-packed colour: the float's bits are the 0x00RRGGBB word.
                cloud[colour] = cloud[colour].astype(np.float32).view(np.uint32)
    elif encoding == "binary":
        records = np.frombuffer(raw, dtype=dtype, count=n, offset=pos)
        cloud = {name: records[name] for name in names}
    else:  # binary_compressed: two u32 sizes, then LZF of the field-major arrays
        compressed, size = np.frombuffer(raw, dtype="<u4", count=2, offset=pos)
        data = lzf_decompress(raw[pos + 8:pos + 8 + int(compressed)], int(size))
        cloud, at = {}, 0
        for name in names:
            field = np.dtype(dtype[name].base)
            cloud[name] = np.frombuffer(data, dtype=field, count=n, offset=at)
            at += field.itemsize * n
    for colour in ("rgb", "rgba"):
        if colour in cloud:
            word = np.ascontiguousarray(cloud[colour]).view(np.uint32)
            rgb = np.stack([(word >> 16) & 255, (word >> 8) & 255, word & 255], axis=1)
            return n, rgb.astype(np.float64), None
    return n, None, None


def read_ply(path: Path):
    raw = path.read_bytes()
    end = raw.index(b"end_header\n") + len(b"end_header\n")
    elements = []
    for line in raw[:end].decode().splitlines():
        words = line.split()
        if words[0] == "format":
            assert words[1] == "binary_little_endian", "only binary little-endian fixtures"
        elif words[0] == "element":
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            elements[-1][2].append(words[1:])
    types = {"float": "<f4", "uchar": "u1", "int": "<i4", "uint": "<u4", "double": "<f8"}
    vertex_name, vertices, props = elements[0]
    dtype = np.dtype([(p[-1], types[p[0]]) for p in props])
    records = np.frombuffer(raw, dtype=dtype, count=vertices, offset=end)
    rgb = np.stack([records["red"], records["green"], records["blue"]], axis=1)
    faces = elements[1][1] if len(elements) > 1 else 0
    return vertices, rgb.astype(np.float64), faces


def main() -> None:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared") / "fixtures/clouds"
    files = sorted(root.glob("*.pcd")) + sorted(root.glob("kinect_samples/*.pcd"))
    files += sorted(root.glob("*.ply"))
    for path in files:
        name = path.relative_to(root).as_posix()
        if path.suffix == ".pcd":
            n, rgb, faces = read_pcd(path)
        else:
            n, rgb, faces = read_ply(path)
        mean = "no colour" if rgb is None else " ".join(f"{m:.4f}" for m in rgb.mean(axis=0))
        extra = f" faces {faces}" if faces is not None else ""
        print(f"{name} points {n} mean_rgb {mean}{extra}")


if __name__ == "__main__":
    main()
