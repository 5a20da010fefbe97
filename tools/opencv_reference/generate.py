#!/usr/bin/env python3
"""Write OpenCV reference values for the camera models in config/cameras/.

For every camera this writes two CSV files into --out:

  <name>_unproject.csv  u,v,depth,x,y,z  pixel grid (every 40 px, plus the last
                        column and row) at depths 0.5, 2.0, 7.25 m; (x, y, z) is
                        OpenCV's undistorted normalised point times depth, so z
                        is the depth along the optical axis. Only rows whose
                        re-projection lands within 1e-6 px of (u, v) are kept.
  <name>_project.csv    x,y,z,u,v  ~300 random camera-frame points (seed 7)
                        projected with cv2.projectPoints / cv2.fisheye.projectPoints.

Every number is written with repr(float), which round-trips exactly.
"""

import argparse
import csv
import math
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[2]
CAMERA_DIR = REPO / "config" / "cameras"

# name -> model OpenCV should use. The fisheye file says plumb_bob, but its
# four coefficients are the equidistant (Kannala-Brandt) k1..k4.
CAMERAS = {
    "tum_fr1_rgb": "pinhole",
    "tum_fr2_rgb_opencv": "pinhole",
    "realsense_d435i_ir_left": "pinhole",
    "rational_polynomial_example": "pinhole",
    "fisheye_image_pipeline_ost": "fisheye",
}

STEP = 40
DEPTHS = (0.5, 2.0, 7.25)
N_PROJECT = 300
SEED = 7
TOL_PX = 1e-6
CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 1000, 1e-15)


def read_matrix(fs, key):
    """A matrix from an OpenCV FileStorage node: !!opencv-matrix or ROS {rows, cols, data}."""
    node = fs.getNode(key)
    if "dt" in node.keys():
        return np.asarray(node.mat(), dtype=np.float64)
    rows, cols = int(node.getNode("rows").real()), int(node.getNode("cols").real())
    data = node.getNode("data")
    return np.array([data.at(i).real() for i in range(data.size())], dtype=np.float64).reshape(rows, cols)


def load_camera(name):
    fs = cv2.FileStorage(str(CAMERA_DIR / f"{name}.yaml"), cv2.FILE_STORAGE_READ)
    width = int(fs.getNode("image_width").real())
    height = int(fs.getNode("image_height").real())
    K = read_matrix(fs, "camera_matrix")
    D = read_matrix(fs, "distortion_coefficients").ravel()
    fs.release()
    return width, height, K, D


def undistort(model, uv, K, D):
    """Pixels (N, 2) -> normalised undistorted (N, 2); R = identity, P = None."""
    src = uv.reshape(-1, 1, 2).astype(np.float64)
    if model == "fisheye":
        out = cv2.fisheye.undistortPoints(src, K, D, R=np.eye(3), P=None, criteria=CRITERIA)
    elif hasattr(cv2, "undistortPointsIter"):  # OpenCV 4.x
        out = cv2.undistortPointsIter(src, K, D, np.eye(3), None, CRITERIA)
    else:  # OpenCV 5.x: undistortPointsIter is gone, undistortPoints takes criteria
        out = cv2.undistortPoints(src, K, D, R=np.eye(3), P=None, criteria=CRITERIA)
    return out.reshape(-1, 2)


def project(model, xyz, K, D):
    """Camera-frame points (N, 3) -> pixels (N, 2); rvec = tvec = 0."""
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    zero = np.zeros(3)
    if model == "fisheye":
        uv, _ = cv2.fisheye.projectPoints(xyz.reshape(-1, 1, 3), zero, zero, K, D)
    else:
        uv, _ = cv2.projectPoints(xyz.reshape(-1, 3), zero, zero, K, D)
    return uv.reshape(-1, 2)


def axis_values(size):
    values = list(range(0, size, STEP))
    if values[-1] != size - 1:
        values.append(size - 1)
    return values


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for row in rows:
            w.writerow([repr(float(x)) for x in row])


def unproject_table(model, width, height, K, D):
    grid = np.array([(u, v) for v in axis_values(height) for u in axis_values(width)], dtype=np.float64)
    xy = undistort(model, grid, K, D)
    rows = np.array([(u, v, d, x * d, y * d, d) for (u, v), (x, y) in zip(grid, xy) for d in DEPTHS])
    err = np.hypot(*(project(model, rows[:, 3:6], K, D) - rows[:, 0:2]).T)
    keep = err <= TOL_PX  # NaN fails too
    return rows, err, keep


def normalised_range(model, width, height, K, D):
    """x/z and y/z ranges that stay (roughly) inside the image, shrunk by 10%.

    Pinhole: unproject the four corners and take the inner bound on each side.
    Fisheye: the corners of this lens lie beyond 90 degrees from the axis (no
    z > 0 point reaches them), so use the angles of the four edge midpoints
    through the principal point, capped at 90 degrees, and shrink the angle.
    """
    def unproject_ok(uv):
        uv = np.asarray(uv, dtype=np.float64)
        xy = undistort(model, uv, K, D)
        xyz = np.column_stack([xy, np.ones(len(xy))])
        ok = np.hypot(*(project(model, xyz, K, D) - uv).T) <= TOL_PX
        return xy, ok

    w1, h1 = width - 1.0, height - 1.0
    if model != "fisheye":
        xy, ok = unproject_ok([(0, 0), (w1, 0), (0, h1), (w1, h1)])
        assert ok.all(), "a corner did not unproject"
        (x0, y0), (x1, y1), (x2, y2), (x3, y3) = xy
        lo = np.array([max(x0, x2), max(y0, y1)])
        hi = np.array([min(x1, x3), min(y2, y3)])
        return 0.9 * lo, 0.9 * hi
    cx, cy = K[0, 2], K[1, 2]
    xy, ok = unproject_ok([(0, cy), (w1, cy), (cx, 0), (cx, h1)])
    comp = np.array([xy[0, 0], xy[1, 0], xy[2, 1], xy[3, 1]])
    angle = np.where(ok, np.arctan(np.abs(comp)), math.pi / 2)
    bound = np.tan(0.9 * angle)
    return np.array([-bound[0], -bound[2]]), np.array([bound[1], bound[3]])


def project_table(model, width, height, K, D):
    rng = np.random.default_rng(SEED)
    lo, hi = normalised_range(model, width, height, K, D)
    z = rng.uniform(0.3, 8.0, N_PROJECT)
    x = rng.uniform(lo[0], hi[0], N_PROJECT) * z
    y = rng.uniform(lo[1], hi[1], N_PROJECT) * z
    xyz = np.column_stack([x, y, z])
    uv = project(model, xyz, K, D)
    inside = ((uv[:, 0] >= 0) & (uv[:, 0] <= width - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= height - 1)).sum()
    return np.column_stack([xyz, uv]), lo, hi, inside


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "tests" / "data" / "opencv")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"numpy {np.__version__}, OpenCV {cv2.__version__}")

    for name, model in CAMERAS.items():
        width, height, K, D = load_camera(name)

        rows, err, keep = unproject_table(model, width, height, K, D)
        write_csv(args.out / f"{name}_unproject.csv", ["u", "v", "depth", "x", "y", "z"], rows[keep])
        kept_err = err[keep].max() if keep.any() else float("nan")
        print(f"{name} ({model}, {width}x{height}): unproject kept {keep.sum()} dropped {(~keep).sum()} "
              f"of {keep.size} rows; max reprojection error of kept rows {float(kept_err)!r} px")
        dropped = sorted({(u, v) for u, v in rows[~keep, 0:2]})
        if dropped:
            print(f"  dropped {len(dropped)} pixels: " + " ".join(f"({u:g},{v:g})" for u, v in dropped))

        table, lo, hi, inside = project_table(model, width, height, K, D)
        write_csv(args.out / f"{name}_project.csv", ["x", "y", "z", "u", "v"], table)
        print(f"  project: {len(table)} points, x/z in [{lo[0]:.4f}, {hi[0]:.4f}], "
              f"y/z in [{lo[1]:.4f}, {hi[1]:.4f}], {inside} land inside the image")


if __name__ == "__main__":
    main()
