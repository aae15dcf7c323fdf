#!/usr/bin/env python3
"""Extracts the real object views the firmware example embeds.

Reads views straight from the Restaurant dataset archives (../shared/datasets/restaurant,
SIMULATED, binary PCD with fields x y z rgb) and writes each as a flat little-endian blob of
points: x, y, z as f32 (metres) followed by r, g, b as u8 (15 bytes a point), to
data/<name>.bin. A view of n > DEVICE_POINTS points is decimated to exactly DEVICE_POINTS,
point i of the result being point floor(i * n / DEVICE_POINTS), as a sensor driver
decimates: the board's RAM holds the surface scratch of DEVICE_POINTS points (main.rs,
MAX_POINTS).
Run from firmware-example/:  python3 tools/extract_views.py [SHARED_DIR]
"""
import struct
import sys
import tarfile
from pathlib import Path

# Views per category, the first of each with 1000 to 2600 points in dataset order: the
# firmware teaches the first four and holds out the other three.
VIEWS = {"bowl": 7, "milk": 7, "mug": 7}
MIN_POINTS, MAX_POINTS = 1000, 2600
DEVICE_POINTS = 1500


def parse_pcd(data: bytes, name: str):
    header_end = data.index(b"DATA binary\n") + len(b"DATA binary\n")
    header = data[:header_end].decode("ascii").splitlines()
    fields = {}
    for line in header:
        key, *values = line.split()
        fields[key] = values
    if fields["FIELDS"] != ["x", "y", "z", "rgb"] or fields["SIZE"] != ["4"] * 4:
        raise ValueError(f"{name}: unexpected layout {fields['FIELDS']}")
    n = int(fields["POINTS"][0])
    body = data[header_end:header_end + 16 * n]
    if len(body) != 16 * n:
        raise ValueError(f"{name}: truncated")
    points = []
    for x, y, z, rgb in struct.iter_unpack("<fffI", body):
        if all(v == v for v in (x, y, z)):  # drop NaN points
            points.append((x, y, z, (rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255))
    return points


def decimate(points, most):
    """At most `most` points, evenly spread over the cloud's order."""
    n = len(points)
    if n <= most:
        return points
    return [points[i * n // most] for i in range(most)]


def main():
    shared = Path(sys.argv[1] if len(sys.argv) > 1 else "../../shared")
    out = Path("data")
    out.mkdir(exist_ok=True)
    for category, count in VIEWS.items():
        with tarfile.open(shared / "datasets" / "restaurant" / f"{category}.tar.xz") as tar:
            members = {Path(m.name).name: m for m in tar.getmembers() if m.isfile()}
            chosen = 0
            for i in range(1, 61):
                name = f"{category}_{i}.pcd"
                data = tar.extractfile(members[name]).read()
                points = parse_pcd(data, name)
                if not MIN_POINTS <= len(points) <= MAX_POINTS:
                    continue
                kept = decimate(points, DEVICE_POINTS)
                blob = b"".join(struct.pack("<fffBBB", *p) for p in kept)
                (out / f"{category}_{chosen}.bin").write_bytes(blob)
                print(f"{name}: {len(points)} points, kept {len(kept)} -> data/{category}_{chosen}.bin")
                chosen += 1
                if chosen == count:
                    break


if __name__ == "__main__":
    main()
