#!/usr/bin/env python3
"""Detects tag36h11 tags in 8-bit PGM images with pupil-apriltags and prints them as JSON.

    apriltag_detect.py [--decimate F] [--sigma S] [--no-refine] [--sharpening S] IMAGE.pgm...

One JSON line per image: {"image": path, "tags": [{"id", "hamming", "margin", "corners":
[[u, v] x 4]}]}. The corners are as the library gives them (the top-left pixel's centre at
0.5, 0.5), in its order. Images are read here (binary PGM, maxval 255) so nothing but numpy
is needed besides the detector.
"""
import argparse
import json
import sys

import numpy as np
from pupil_apriltags import Detector


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    fields = []
    pos = 0
    # Four header fields (magic, width, height, maxval), comments skipped, one whitespace after.
    while len(fields) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end : end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    pos += 1
    if fields[0] != b"P5" or int(fields[3]) != 255:
        sys.exit(f"{path}: not an 8-bit binary PGM (magic {fields[0]!r}, maxval {fields[3]!r})")
    w, h = int(fields[1]), int(fields[2])
    pixels = np.frombuffer(data, dtype=np.uint8, count=w * h, offset=pos)
    return pixels.reshape(h, w)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decimate", type=float, default=1.0)
    ap.add_argument("--sigma", type=float, default=0.0)
    ap.add_argument("--no-refine", action="store_true")
    ap.add_argument("--sharpening", type=float, default=0.25)
    ap.add_argument("images", nargs="+")
    a = ap.parse_args()
    det = Detector(
        families="tag36h11",
        nthreads=1,
        quad_decimate=a.decimate,
        quad_sigma=a.sigma,
        refine_edges=0 if a.no_refine else 1,
        decode_sharpening=a.sharpening,
    )
    for path in a.images:
        tags = [
            {
                "id": int(d.tag_id),
                "hamming": int(d.hamming),
                "margin": float(d.decision_margin),
                "corners": [[float(u), float(v)] for u, v in d.corners],
            }
            for d in det.detect(read_pgm(path))
        ]
        print(json.dumps({"image": path, "tags": tags}))


if __name__ == "__main__":
    main()
