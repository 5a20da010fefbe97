#!/usr/bin/env python3
"""An outside detector for a running pipeline: the colour-blob baseline in NumPy.

The example of docs/detectors.md: it joins pipeline `--instance` through
`reachline_detector.run` (the contract: which boundaries, the trail hop, joining and leaving)
and answers each frame with one detection per class of a `reachline-detect` colour-blob file
(config/detectors/colour_blobs.toml): the centroid and box of the class's sampled pixels,
classified as the Rust detector classifies them (the chroma floor, then the nearest reference
chromaticity within `tolerance`). Unlike the Rust detector it does not split a class into
connected components, so two objects of one colour come out as one. A neural detector replaces
`ColourBlobs.__call__`; everything else stays.

    python3 tools/python/colour_detector.py --instance default [--config FILE]

Run it beside `reachline run pipelines/external_detector.toml` (which has no detect stage and
opens `detections` to outside producers). Exit status: 0 at the end of the stream, 1 when no
pipeline appeared within --timeout, 2 when it could not join.
"""

import argparse
import os
import re
import sys
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reachline_detector  # noqa: E402


class ColourBlobs:
    """One blob per class: the classes, stride and thresholds of a colour-blob file."""

    def __init__(self, path):
        with open(path, "rb") as f:
            spec = tomllib.load(f)
        self.classes = spec.get("class", [])
        if not self.classes:
            raise ValueError(f"{path}: no [[class]] entries")
        rgb = np.array([c["rgb"] for c in self.classes], dtype=np.float32)
        self.refs = rgb / rgb.sum(axis=1, keepdims=True)  # chromaticities, class order
        self.ids = [int(c["id"]) for c in self.classes]
        self.tolerance = float(spec["tolerance"])
        self.min_chroma = int(spec["min_chroma"])
        self.min_pixels = int(spec.get("min_pixels", 1))
        self.samples_across = spec.get("samples_across")
        self.fixed_stride = int(spec.get("stride", 1))

    def stride(self, width):
        """As `ColourBlobsSpec::stride_for`."""
        if self.samples_across is None:
            return self.fixed_stride
        return max(width // max(int(self.samples_across), 1), 1)

    def __call__(self, rgb, header):
        s = self.stride(rgb.shape[1])
        grid = rgb[::s, ::s]  # the sampled grid, still a view of shared memory
        r, g, b = grid[..., 0], grid[..., 1], grid[..., 2]
        # Channel by channel: a reduction over the last axis of a strided view is ten times slower.
        chroma = np.maximum(np.maximum(r, g), b) - np.minimum(np.minimum(r, g), b)
        # The chroma floor first: it leaves the few coloured samples, the only ones worth the
        # distances (the background is grey).
        rows, cols = np.nonzero(chroma >= self.min_chroma)
        px = grid[rows, cols].astype(np.float32)  # (n, 3), copied
        total = px.sum(axis=1, keepdims=True)
        # |p - S q|^2 per class, S = r + g + b: the Rust classifier's distances, no division.
        d2 = ((px[:, None, :] - total[:, None, :] * self.refs[None]) ** 2).sum(axis=2)
        best = d2.argmin(axis=1)
        ok = d2.min(axis=1) <= (self.tolerance * total[:, 0]) ** 2
        found = []
        for k, class_id in enumerate(self.ids):
            mine = ok & (best == k)
            if np.count_nonzero(mine) < self.min_pixels:
                continue
            u, v = cols[mine] * s, rows[mine] * s
            mean = px[mine].sum(axis=0)
            d = np.sqrt(((mean / mean.sum() - self.refs[k]) ** 2).sum())
            score = float(np.clip(1.0 - d / self.tolerance, 0.0, 1.0))
            found.append((u.mean(), v.mean(), u.min(), v.min(), u.max(), v.max(), score, class_id))
        return found


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instance", default="default", help="the pipeline instance (default: default)")
    parser.add_argument("--name", default="colour_detector", help="this detector's node name, [a-z0-9_-]")
    parser.add_argument("--config", default=os.path.join(here, "../../config/detectors/colour_blobs.toml"),
                        help="a colour-blob detector file")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the pipeline")
    parser.add_argument("--delay-ms", type=float, default=0.0, help="sleep this long per frame (a slow model)")
    parser.add_argument("--die-after", type=int, help="SIGKILL itself after answering this many frames")
    args = parser.parse_args()
    for key, value in [("instance", args.instance), ("name", args.name)]:
        if not re.fullmatch(r"[a-z0-9_-]{1,32}", value):
            parser.error(f"--{key} {value!r}: expected 1 to 32 characters of [a-z0-9_-]")
    if not args.timeout > 0 or not args.delay_ms >= 0 or (args.die_after is not None and args.die_after < 1):
        parser.error("--timeout must be > 0, --delay-ms >= 0 and --die-after >= 1")
    try:
        detector = ColourBlobs(args.config)
    except (OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as e:
        parser.error(f"--config {args.config}: {e!r}")
    return reachline_detector.run(detector, instance=args.instance, name=args.name, timeout_s=args.timeout,
                                  delay_s=args.delay_ms / 1e3, die_after=args.die_after)


if __name__ == "__main__":
    sys.exit(main())
