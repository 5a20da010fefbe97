#!/usr/bin/env python3
"""OpenCV's hand-eye on the detections `reachline calibrate --corners` reads.

For every dataset directory (each with `corners.csv`, header `pose,point,u,v`, and `poses.csv`,
header `pose,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw`), this computes each view's target pose
with `cv2.solvePnP` (SOLVEPNP_ITERATIVE, then `cv2.solvePnPRefineLM`) and the eye-in-hand
extrinsic `X_GC` (cam2gripper) with `cv2.calibrateHandEye` and each of its five methods. The
target's points come from Kalibr's AprilGrid layout computed here from the target YAML, and
the camera from a ROS camera_info YAML (plumb_bob), so neither goes through reachline's code.

Writes one JSON document: {"opencv": version, "datasets": [{"dir", "pnp": {pose: {"R", "t"}},
"methods": {name: {"R", "t"}}}]}, R row-major 3x3.
"""

import argparse
import csv
import json
import sys
from pathlib import Path

import cv2
import numpy as np
import yaml


def aprilgrid_points(path):
    """Kalibr's AprilGrid object points by id: a 2*rows x 2*cols grid, row by row from tag 0's
    bottom-left corner."""
    t = yaml.safe_load(Path(path).read_text())
    if t.get("target_type") != "aprilgrid":
        sys.exit(f"{path}: target_type must be aprilgrid")
    rows, cols, size, spacing = t["tagRows"], t["tagCols"], float(t["tagSize"]), float(t["tagSpacing"])
    pts = {}
    for r in range(2 * rows):
        for c in range(2 * cols):
            x = (c // 2) * (1 + spacing) * size + (c % 2) * size
            y = (r // 2) * (1 + spacing) * size + (r % 2) * size
            pts[r * 2 * cols + c] = (x, y, 0.0)
    return pts


def camera(path):
    c = yaml.safe_load(Path(path).read_text())
    if c.get("distortion_model") != "plumb_bob":
        sys.exit(f"{path}: distortion_model must be plumb_bob")
    K = np.array(c["camera_matrix"]["data"], dtype=np.float64).reshape(3, 3)
    d = np.array(c["distortion_coefficients"]["data"], dtype=np.float64)
    return K, d


def quat_to_R(x, y, z, w):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def dataset(d, points, K, dist):
    corners = {}
    with open(d / "corners.csv") as f:
        for row in csv.DictReader(f):
            corners.setdefault(row["pose"], []).append((int(row["point"]), float(row["u"]), float(row["v"])))
    R_g2b, t_g2b, R_t2c, t_t2c, pnp = [], [], [], [], {}
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-15)
    with open(d / "poses.csv") as f:
        for row in csv.DictReader(f):
            pose = row["pose"]
            if pose not in corners:
                continue
            obj = np.array([points[p] for p, _, _ in corners[pose]], dtype=np.float64)
            img = np.array([(u, v) for _, u, v in corners[pose]], dtype=np.float64)
            ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
            if not ok:
                sys.exit(f"{d}: solvePnP failed for pose {pose}")
            rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec, tvec, criteria=criteria)
            R, _ = cv2.Rodrigues(rvec)
            pnp[pose] = {"R": R.flatten().tolist(), "t": tvec.flatten().tolist()}
            R_t2c.append(R)
            t_t2c.append(tvec)
            q = [float(row[k]) for k in ("bg_qx", "bg_qy", "bg_qz", "bg_qw")]
            R_g2b.append(quat_to_R(*q))
            t_g2b.append(np.array([[float(row[k])] for k in ("bg_tx", "bg_ty", "bg_tz")]))
    methods = {}
    for name in ("TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"):
        R, t = cv2.calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c, method=getattr(cv2, f"CALIB_HAND_EYE_{name}"))
        methods[name] = {"R": R.flatten().tolist(), "t": t.flatten().tolist()}
    return {"dir": str(d), "pnp": pnp, "methods": methods}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", required=True, help="Kalibr AprilGrid target YAML")
    ap.add_argument("--camera", required=True, help="ROS camera_info YAML (plumb_bob)")
    ap.add_argument("--out", required=True, help="the JSON document to write")
    ap.add_argument("dirs", nargs="+", help="dataset directories")
    a = ap.parse_args()
    points = aprilgrid_points(a.target)
    K, dist = camera(a.camera)
    doc = {"opencv": cv2.__version__, "datasets": [dataset(Path(d), points, K, dist) for d in a.dirs]}
    Path(a.out).write_text(json.dumps(doc))


if __name__ == "__main__":
    main()
