#!/usr/bin/env python3
"""Convert a TUM RGB-D folder (as `reachline export-tum` writes it) into a ROS 2 bag (MCAP).

The bag is what a RealSense-style driver and a robot publish, written by rosbags, a ROS 2
implementation independent of reachline's:

    /camera/color/image_raw                   sensor_msgs/msg/Image  rgb8 | bgr8 | mono8
    /camera/aligned_depth_to_color/image_raw  sensor_msgs/msg/Image  16UC1 (mm) | 32FC1 (m, NaN = none)
    /camera/color/camera_info                 sensor_msgs/msg/CameraInfo, one per colour frame
    /tf                                       tf2_msgs/msg/TFMessage world -> base_link, per groundtruth pose
    /tf_static                                tf2_msgs/msg/TFMessage base_link -> camera_color_optical_frame, once
    /odom                                     nav_msgs/msg/Odometry world -> base_link, per groundtruth pose (--odometry)

groundtruth.txt holds X_WC, the colour camera's optical frame in the world; with the mount X_BC
(the optical frame in base_link, `--mount`) the body's pose is X_WB = X_WC * X_BC^-1. Header
stamps are the TUM timestamps, parsed from their decimal digits (not through a float), and each
message's log time is its stamp in ns. Messages are written in time order across topics; at one
time: /tf_static, camera_info, /tf, colour, depth, so a frame's calibration and pose are in the
bag before its images. Depth: TUM's 5000 units per metre become mm (rounded) or metres.

`--faults` adds, 1 to 6 ms after the third frame (or the last, for fewer), one message each that
a careful reader must refuse: a yuv422 colour image, a colour image whose step is one byte short
of a row, a depth image with half its data, a CameraInfo with NaN in K, a CameraInfo with
distortion model "foo", and a /tf whose rotation is (0, 0, 0, 2).

Prints one JSON line on stdout: {"frames": N, "faults": {"<refusal label>": count, ...}}.

    python3 -m venv /tmp/venv-rosbags
    /tmp/venv-rosbags/bin/pip install -r tools/python/requirements-rosbag.txt
    /tmp/venv-rosbags/bin/python tools/python/write_rosbag.py SEQ_DIR OUT_BAG_DIR \\
        --camera-json CAMERA.json --mount TX TY TZ QX QY QZ QW [--faults]

CAMERA.json: {"width", "height", "fx", "fy", "cx", "cy", "distortion_model", "d"}; a model
"none" is written as ROS's empty model with no coefficients.
"""

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from tum_seq import (BODY, COLOR_TOPIC, DEPTH_TOPIC, INFO_TOPIC, OPTICAL, WORLD, X_WB, InputError, camera_matrices,
                     groundtruth_pose, load_camera, ns, read_color, read_depth, read_folder, unit)

# Order at equal times (see the module docstring).
TF_STATIC, INFO, TF, COLOR, DEPTH = range(5)


# ---- Messages ------------------------------------------------------------------------------

class Messages:
    """Builds the messages with rosbags' types."""

    def __init__(self):
        self.ts = get_typestore(Stores.ROS2_HUMBLE)
        t = self.ts.types
        self.Time, self.Header = t['builtin_interfaces/msg/Time'], t['std_msgs/msg/Header']
        self.Image, self.CameraInfo = t['sensor_msgs/msg/Image'], t['sensor_msgs/msg/CameraInfo']
        self.Roi = t['sensor_msgs/msg/RegionOfInterest']
        self.TFMessage, self.TransformStamped = t['tf2_msgs/msg/TFMessage'], t['geometry_msgs/msg/TransformStamped']
        self.Transform, self.Vector3 = t['geometry_msgs/msg/Transform'], t['geometry_msgs/msg/Vector3']
        self.Quaternion = t['geometry_msgs/msg/Quaternion']
        self.Odometry, self.Point = t['nav_msgs/msg/Odometry'], t['geometry_msgs/msg/Point']
        self.Pose, self.PoseCov = t['geometry_msgs/msg/Pose'], t['geometry_msgs/msg/PoseWithCovariance']
        self.Twist, self.TwistCov = t['geometry_msgs/msg/Twist'], t['geometry_msgs/msg/TwistWithCovariance']

    def header(self, stamp, frame_id):
        return self.Header(stamp=self.Time(sec=stamp[0], nanosec=stamp[1]), frame_id=frame_id)

    def image(self, stamp, width, height, encoding, step, data):
        return self.Image(header=self.header(stamp, OPTICAL), height=height, width=width, encoding=encoding,
                          is_bigendian=0, step=step, data=np.frombuffer(bytes(data), dtype=np.uint8))

    def camera_info(self, stamp, cam, k=None, model=None):
        k, r, p = camera_matrices(cam, k)
        return self.CameraInfo(
            header=self.header(stamp, OPTICAL), height=cam['height'], width=cam['width'],
            distortion_model=cam['distortion_model'] if model is None else model,
            d=np.array(cam['d'], dtype=np.float64),
            k=np.array(k, dtype=np.float64), r=np.array(r, dtype=np.float64), p=np.array(p, dtype=np.float64),
            binning_x=0, binning_y=0,
            roi=self.Roi(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))

    def tf(self, stamp, parent, child, t, q):
        transform = self.Transform(translation=self.Vector3(x=t[0], y=t[1], z=t[2]),
                                   rotation=self.Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
        ts = self.TransformStamped(header=self.header(stamp, parent), child_frame_id=child, transform=transform)
        return self.TFMessage(transforms=[ts])

    def odometry(self, stamp, parent, child, t, q):
        pose = self.Pose(position=self.Point(x=t[0], y=t[1], z=t[2]),
                         orientation=self.Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
        zero = self.Vector3(x=0.0, y=0.0, z=0.0)
        return self.Odometry(header=self.header(stamp, parent), child_frame_id=child,
                             pose=self.PoseCov(pose=pose, covariance=np.zeros(36, dtype=np.float64)),
                             twist=self.TwistCov(twist=self.Twist(linear=zero, angular=zero),
                                                 covariance=np.zeros(36, dtype=np.float64)))

    def cdr(self, msg):
        return self.ts.serialize_cdr(msg, msg.__msgtype__)


# ---- Main ----------------------------------------------------------------------------------

def convert(args):
    seq = Path(args.seq_dir)
    if not seq.is_dir():
        raise InputError(f'{seq}: no such folder')
    out = Path(args.out_bag_dir)
    if out.exists():
        raise InputError(f'{out}: exists already; rosbags writes a new bag directory')
    cam = load_camera(args.camera_json)
    t_BC = tuple(args.mount[:3])
    q_BC = unit(tuple(args.mount[3:]), '--mount')
    rgb, depth, poses = read_folder(seq)

    m = Messages()
    w, h = cam['width'], cam['height']

    def color_msg(stamp, name):
        def build():
            data, step = read_color(seq / name, cam, args.color_encoding)
            return m.image(stamp, w, h, args.color_encoding, step, data)
        return build

    def depth_msg(stamp, name):
        def build():
            data, step = read_depth(seq / name, cam, args.depth_encoding)
            return m.image(stamp, w, h, args.depth_encoding, step, data)
        return build

    # (time ns, order, topic, type, build)
    plan = []
    for (stamp, (name,)), (dstamp, (dname,)) in zip(rgb, depth):
        plan.append((ns(stamp), INFO, INFO_TOPIC, m.CameraInfo, lambda s=stamp: m.camera_info(s, cam)))
        plan.append((ns(stamp), COLOR, COLOR_TOPIC, m.Image, color_msg(stamp, name)))
        plan.append((ns(dstamp), DEPTH, DEPTH_TOPIC, m.Image, depth_msg(dstamp, dname)))
    for n, (stamp, values) in enumerate(poses, 1):
        t_WC, q_WC = groundtruth_pose(seq, n, values)
        t, q = X_WB(t_WC, q_WC, t_BC, q_BC)
        plan.append((ns(stamp), TF, '/tf', m.TFMessage, lambda s=stamp, t=t, q=q: m.tf(s, WORLD, BODY, t, q)))
        if args.odometry:
            plan.append((ns(stamp), TF, '/odom', m.Odometry,
                         lambda s=stamp, t=t, q=q: m.odometry(s, WORLD, BODY, t, q)))
    start = min(p[0] for p in plan)
    start_stamp = (start // 1_000_000_000, start % 1_000_000_000)
    plan.append((start, TF_STATIC, '/tf_static', m.TFMessage, lambda: m.tf(start_stamp, BODY, OPTICAL, t_BC, q_BC)))

    faults = {}
    if args.faults:
        after = ns(rgb[min(2, len(rgb) - 1)][0])
        short_row = w * 3 - 1
        bad = [
            ('unsupported_encoding', COLOR, COLOR_TOPIC, m.Image,
             lambda s: m.image(s, w, h, 'yuv422', w * 2, bytes(w * 2 * h))),
            ('step_too_short', COLOR, COLOR_TOPIC, m.Image,
             lambda s: m.image(s, w, h, args.color_encoding if args.color_encoding != 'mono8' else 'rgb8',
                               short_row, bytes(short_row * h))),
            ('data_too_short', DEPTH, DEPTH_TOPIC, m.Image,
             lambda s: m.image(s, w, h, '16UC1', w * 2, bytes(w * 2 * h // 2))),
            ('non_finite_camera_info', INFO, INFO_TOPIC, m.CameraInfo,
             lambda s: m.camera_info(s, cam, k=[math.nan, 0.0, cam['cx'], 0.0, cam['fy'], cam['cy'], 0.0, 0.0, 1.0])),
            ('unknown_distortion_model', INFO, INFO_TOPIC, m.CameraInfo,
             lambda s: m.camera_info(s, cam, model='foo')),
            ('non_unit_quaternion', TF, '/tf', m.TFMessage,
             lambda s: m.tf(s, WORLD, BODY, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 2.0))),
        ]
        for i, (label, order, topic, typ, build) in enumerate(bad, 1):
            t = after + i * 1_000_000
            stamp = (t // 1_000_000_000, t % 1_000_000_000)
            plan.append((t, order, topic, typ, lambda b=build, s=stamp: b(s)))
            faults[label] = faults.get(label, 0) + 1

    plan.sort(key=lambda p: (p[0], p[1]))
    try:
        with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as bag:
            connections = {}
            for topic, typ in [(INFO_TOPIC, m.CameraInfo), (COLOR_TOPIC, m.Image), (DEPTH_TOPIC, m.Image),
                               ('/tf', m.TFMessage), ('/tf_static', m.TFMessage)] + (
                                  [('/odom', m.Odometry)] if args.odometry else []):
                connections[topic] = bag.add_connection(topic, typ.__msgtype__, typestore=m.ts)
            for t, _, topic, _, build in plan:
                bag.write(connections[topic], t, m.cdr(build()))
    except BaseException:
        # A bad image found partway: no half-written bag is left behind (`out` did not exist).
        shutil.rmtree(out, ignore_errors=True)
        raise
    return {'frames': len(rgb), 'faults': faults}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('seq_dir', metavar='SEQ_DIR', help='the TUM RGB-D folder (rgb.txt, depth.txt, groundtruth.txt)')
    parser.add_argument('out_bag_dir', metavar='OUT_BAG_DIR', help='the bag directory to create (must not exist)')
    parser.add_argument('--camera-json', required=True, metavar='CAMERA.json', help='the colour camera (see above)')
    parser.add_argument('--mount', required=True, nargs=7, type=float, metavar=('TX', 'TY', 'TZ', 'QX', 'QY', 'QZ', 'QW'),
                        help='X_BC: the optical frame in base_link, metres and a unit quaternion')
    parser.add_argument('--depth-encoding', choices=['16UC1', '32FC1'], default='16UC1')
    parser.add_argument('--color-encoding', choices=['rgb8', 'bgr8', 'mono8'], default='rgb8')
    parser.add_argument('--odometry', action='store_true', help='also write the body\'s poses on /odom')
    parser.add_argument('--faults', action='store_true', help='add one message of each refusal (see above)')
    args = parser.parse_args()
    try:
        summary = convert(args)
    except InputError as e:
        print(f'write_rosbag.py: error: {e}', file=sys.stderr)
        return 1
    print(json.dumps(summary))
    return 0


if __name__ == '__main__':
    sys.exit(main())
