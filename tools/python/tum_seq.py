"""A TUM RGB-D folder (as `reachline export-tum` writes it) read as a RealSense-style driver and a
robot would publish it: shared by tools/python/write_rosbag.py (into a ROS 2 bag) and
tools/python/ros2_publish.py (live over DDS). No ROS or DDS package is imported here.

    rgb.txt, depth.txt      `stamp filename` per frame, paired one to one
    groundtruth.txt         `stamp tx ty tz qx qy qz qw`: X_WC, the colour camera's optical frame in the world

With the mount X_BC (the optical frame in base_link) the body's pose is X_WB = X_WC * X_BC^-1.
Stamps are parsed from their decimal digits (not through a float) to (sec, nanosec). Depth:
TUM's 5000 units per metre become mm (rounded, 16UC1) or metres (32FC1, NaN = no depth).
Quaternions are (x, y, z, w).
"""

import bisect
import json
import math
from pathlib import Path

import numpy as np
import png

WORLD, BODY, OPTICAL = 'world', 'base_link', 'camera_color_optical_frame'
COLOR_TOPIC = '/camera/color/image_raw'
DEPTH_TOPIC = '/camera/aligned_depth_to_color/image_raw'
INFO_TOPIC = '/camera/color/camera_info'
TF_TOPIC, TF_STATIC_TOPIC, ODOM_TOPIC = '/tf', '/tf_static', '/odom'
TUM_UNITS_PER_M = 5000


class InputError(Exception):
    """A problem with the input, reported as one line naming the file."""


# ---- TUM folder ---------------------------------------------------------------------------

def parse_stamp(text, where):
    """`1700000000.033333` -> (sec, nanosec), exactly."""
    whole, _, frac = text.partition('.')
    if not whole.isdigit() or (frac and not frac.isdigit()) or len(frac) > 9:
        raise InputError(f'{where}: {text!r} is not a timestamp in decimal seconds')
    return int(whole), int(frac.ljust(9, '0') or 0)


def ns(stamp):
    return stamp[0] * 1_000_000_000 + stamp[1]


def stamp_of(t_ns):
    """ns -> (sec, nanosec)."""
    return t_ns // 1_000_000_000, t_ns % 1_000_000_000


def read_list(path, fields):
    """The non-comment lines of a TUM list, split, each with `fields` fields and a stamp first."""
    if not path.is_file():
        raise InputError(f'{path}: missing (not a TUM RGB-D folder?)')
    rows = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        parts = line.split()
        if len(parts) != fields:
            raise InputError(f'{path}:{n}: expected {fields} fields, found {len(parts)}: {line!r}')
        rows.append((parse_stamp(parts[0], f'{path}:{n}'), parts[1:]))
    return rows


def read_folder(seq):
    """(rgb, depth, poses): the folder's three lists, checked (frames paired, poses present)."""
    rgb = read_list(seq / 'rgb.txt', 2)
    depth = read_list(seq / 'depth.txt', 2)
    poses = read_list(seq / 'groundtruth.txt', 8)
    if len(rgb) != len(depth):
        raise InputError(f'{seq}: rgb.txt lists {len(rgb)} frames, depth.txt {len(depth)}: they must pair one to one')
    if not rgb:
        raise InputError(f'{seq}/rgb.txt: no frames')
    if not poses:
        raise InputError(f'{seq}/groundtruth.txt: no poses (needed for /tf)')
    return rgb, depth, poses


def read_png(path, planes, bitdepth):
    if not path.is_file():
        raise InputError(f'{path}: missing')
    try:
        width, height, rows, info = png.Reader(filename=str(path)).asDirect()
        array = np.vstack([np.asarray(r, dtype=np.uint16 if bitdepth == 16 else np.uint8) for r in rows])
    except png.Error as e:
        raise InputError(f'{path}: not a readable PNG: {e}') from e
    have = info['planes']
    if info['bitdepth'] != bitdepth or have not in (planes, planes + 1):
        raise InputError(f'{path}: {info["bitdepth"]}-bit with {have} channels, expected {bitdepth}-bit with {planes}')
    array = array.reshape(height, width, have)[:, :, :planes]  # an alpha channel is dropped
    return width, height, array


def read_color(path, cam, encoding):
    """The colour PNG as `encoding`'s bytes: (data, step)."""
    w, h = cam['width'], cam['height']
    width, height, pixels = read_png(path, 3, 8)
    if (width, height) != (w, h):
        raise InputError(f'{path}: {width}x{height}, the camera is {w}x{h}')
    data, bpp = color_bytes(pixels, encoding)
    return data, w * bpp


def read_depth(path, cam, encoding):
    """The TUM depth PNG as `encoding`'s bytes: (data, step)."""
    w, h = cam['width'], cam['height']
    width, height, tum = read_png(path, 1, 16)
    if (width, height) != (w, h):
        raise InputError(f'{path}: {width}x{height}, the camera is {w}x{h}')
    data, bpp = depth_bytes(tum, encoding)
    return data, w * bpp


def color_bytes(rgb, encoding):
    if encoding == 'rgb8':
        return rgb.tobytes(), 3
    if encoding == 'bgr8':
        return rgb[:, :, ::-1].tobytes(), 3
    # mono8: Rec. 601 luma, rounded.
    r, g, b = (rgb[:, :, i].astype(np.uint32) for i in range(3))
    return ((299 * r + 587 * g + 114 * b + 500) // 1000).astype(np.uint8).tobytes(), 1


def depth_bytes(tum, encoding):
    tum = tum[:, :, 0].astype(np.uint32)
    if encoding == '16UC1':
        return ((tum + 2) // 5).astype('<u2').tobytes(), 2  # 5000 per metre -> mm, rounded
    metres = tum.astype(np.float64) / TUM_UNITS_PER_M
    metres[tum == 0] = np.nan  # REP 118: NaN is no depth
    return metres.astype('<f4').tobytes(), 4


# ---- Poses ---------------------------------------------------------------------------------

def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def qconj(q):
    return (-q[0], -q[1], -q[2], q[3])


def rotate(q, v):
    x, y, z, _ = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), qconj(q))
    return (x, y, z)


def unit(q, where):
    norm = math.sqrt(sum(c * c for c in q))
    if not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
        raise InputError(f'{where}: quaternion {q} (x, y, z, w) has norm {norm}, not 1')
    return tuple(c / norm for c in q)


def slerp(a, b, s):
    """The rotation `s` (0 to 1) of the way from unit quaternion a to b, by the shorter arc."""
    dot = sum(x * y for x, y in zip(a, b))
    if dot < 0.0:
        b, dot = tuple(-c for c in b), -dot
    if dot > 0.9995:  # nearly equal: a normalised lerp is exact to rounding
        q = tuple(x + s * (y - x) for x, y in zip(a, b))
    else:
        theta = math.acos(dot)
        wa, wb = math.sin((1.0 - s) * theta) / math.sin(theta), math.sin(s * theta) / math.sin(theta)
        q = tuple(wa * x + wb * y for x, y in zip(a, b))
    norm = math.sqrt(sum(c * c for c in q))
    return tuple(c / norm for c in q)


def X_WB(t_WC, q_WC, t_BC, q_BC):
    """X_WC * X_BC^-1 as (translation, quaternion xyzw)."""
    q = qmul(q_WC, qconj(q_BC))
    r = rotate(q, t_BC)
    return (t_WC[0] - r[0], t_WC[1] - r[1], t_WC[2] - r[2]), unit(q, 'X_WB')


def groundtruth_pose(seq, n, values):
    """groundtruth.txt's pose `n` (1-based, for messages): X_WC as (translation, unit quaternion)."""
    try:
        tx, ty, tz, qx, qy, qz, qw = map(float, values)
    except ValueError as e:
        raise InputError(f'{seq}/groundtruth.txt: pose {n}: {e}') from e
    return (tx, ty, tz), unit((qx, qy, qz, qw), f'{seq}/groundtruth.txt: pose {n}')


class Trajectory:
    """groundtruth.txt's X_WC, interpolated at any time within it (translation linearly, rotation
    by slerp, between the poses either side)."""

    def __init__(self, seq, poses):
        self.seq = seq
        rows = sorted(((ns(stamp), n, values) for n, (stamp, values) in enumerate(poses, 1)), key=lambda r: r[0])
        self.times = [t for t, _, _ in rows]
        self.poses = [groundtruth_pose(seq, n, values) for _, n, values in rows]

    def X_WC(self, t_ns):
        times = self.times
        if not times[0] <= t_ns <= times[-1]:
            raise InputError(f'{self.seq}/groundtruth.txt: no pose at or either side of {t_ns} ns '
                             f'(its poses span {times[0]} to {times[-1]} ns)')
        i = bisect.bisect_left(times, t_ns)
        if times[i] == t_ns:
            return self.poses[i]
        (ta, qa), (tb, qb) = self.poses[i - 1], self.poses[i]
        s = (t_ns - times[i - 1]) / (times[i] - times[i - 1])
        return tuple(x + s * (y - x) for x, y in zip(ta, tb)), slerp(qa, qb, s)


# ---- Camera --------------------------------------------------------------------------------

def load_camera(path):
    try:
        cam = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise InputError(f'{path}: {e}') from e
    missing = [k for k in ('width', 'height', 'fx', 'fy', 'cx', 'cy', 'distortion_model', 'd') if k not in cam]
    if missing:
        raise InputError(f'{path}: missing {", ".join(missing)}')
    if cam['distortion_model'] == 'none':
        if any(cam['d']):
            raise InputError(f'{path}: distortion_model "none" with nonzero coefficients {cam["d"]}')
        cam['distortion_model'], cam['d'] = '', []
    return cam


def camera_matrices(cam, k=None):
    """(k, r, p) of CameraInfo for the camera: K (or `k`), identity R, P = [K | 0]."""
    fx, fy, cx, cy = cam['fx'], cam['fy'], cam['cx'], cam['cy']
    return (list(k or [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]),
            [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0])
