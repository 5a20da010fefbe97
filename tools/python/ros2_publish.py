#!/usr/bin/env python3
"""Publish a TUM RGB-D folder (as `reachline export-tum` writes it) live over ROS 2 DDS, as a
RealSense-style driver and a robot would, with Cyclone DDS (PyPI `cyclonedds`, independent of
reachline's rustdds) and the ROS 2 messages as its IDL classes (tools/python/ros2_types.py). No
ROS install. The peer reachline's live `ros2` ingest source is tested against.

Topics, types and frame ids are write_rosbag.py's (DDS topic names are these prefixed "rt"):

    /camera/color/image_raw                   sensor_msgs/msg/Image  rgb8 | bgr8 | mono8
    /camera/aligned_depth_to_color/image_raw  sensor_msgs/msg/Image  16UC1 (mm) | 32FC1 (m, NaN = none)
    /camera/color/camera_info                 sensor_msgs/msg/CameraInfo, one per frame
    /tf                                       tf2_msgs/msg/TFMessage world -> base_link, one per frame
    /tf_static                                tf2_msgs/msg/TFMessage base_link -> camera_color_optical_frame, once
    /odom                                     nav_msgs/msg/Odometry world -> base_link, one per frame (--odometry)

QoS: images and camera_info --image-qos: sensor_data (default; best effort, keep last 5,
volatile) or reliable (keep last 10, volatile); /tf reliable, keep last 100, volatile;
/tf_static reliable, keep last 1, transient local; /odom reliable, keep last 10, volatile.
A reliable write waits at most 1 s (max_blocking_time) while Cyclone holds back unacknowledged
data. Data representation XCDR1 (plain CDR, little endian), as ROS 2's; the bytes are those
rosbags writes for the same messages (write_rosbag.py). Images are large (640x480 rgb8 is
921600 B, sent as about 690 fragments of 1344 B): a best-effort reader loses a whole image for
one lost fragment, silently (no sample-lost count), when its socket receive buffer overflows.
Cyclone asks for 1 MiB (the kernel caps it at net.core.rmem_max; at Linux's usual 208 KiB only
8 of 30 colour images reached a Python reader on loopback, at 4 MiB all).

Every frame is read (and converted to its encodings) before anything is published: about
1.5 MB a frame at 640x480 rgb8 + 16UC1, and 0.2 to 0.5 s a frame (pypng is pure Python). Then
the script waits until every topic's writer has a matched reader (at most --wait-for-readers-s;
else exit status 3), waits 0.25 s more (a writer seeing its reader does not mean the reader has
seen the writer, and a volatile reader drops what comes before), and takes T0 = now + 200 ms
(+ 300 ms with --faults). /tf_static is published once, stamped T0. Frame i of the folder
(recorded at t_i) is published at wall time T0 + (t_i - t_0) / speed and stamped with exactly
that time (ns since the Unix epoch): first the body's pose X_WB at that stamp on /tf (and
/odom), then camera_info, colour, depth, all with that stamp. X_WB = X_WC * X_BC^-1, with X_WC
from groundtruth.txt interpolated at t_i (linearly and by slerp between the poses either side; a
frame outside their span is an error) and X_BC the mount. The schedule is kept on the monotonic
clock, sleeping between frames.

`--faults` publishes, after the readers match and before the first frame, 50 ms apart, one
message each that a careful reader must refuse, all stamped T0 - 1 s, counted under reachline's
refusal labels: unsupported_encoding (a yuv422 colour image), step_too_short (a colour image
whose step is one byte short of a row), non_finite_camera_info (NaN in K),
unknown_distortion_model ("fisheye62"), non_unit_quaternion (a world -> base_link /tf of
rotation (0, 0, 0, 0.5)), data_too_short (a depth image one row short).

Prints one JSON line on stdout at the end: {"frames": N, "faults": {"<refusal label>": count},
"stamps_ns": [each frame's stamp], "publish_late_ms_max": ..., "write_ms_p50": ...,
"write_ms_max": ...} (late: the frame's first write after its publish time; write: the frame's
writes, /tf to depth). Progress goes to stderr. Exit status: 0, 1 for bad input, 3 when no reader
matched in time.

Discovery stays on 127.0.0.1 without multicast when CYCLONEDDS_URI names a file holding the
loopback config (--write-config FILE writes it and exits; the same as ros2_listen.py's):

    python3 -m venv /tmp/venv-dds
    /tmp/venv-dds/bin/pip install -r tools/python/requirements-dds.txt
    /tmp/venv-dds/bin/python tools/python/ros2_publish.py --write-config /tmp/cyclone-lo.xml
    CYCLONEDDS_URI=file:///tmp/cyclone-lo.xml /tmp/venv-dds/bin/python tools/python/ros2_publish.py SEQ_DIR \\
        --camera-json CAMERA.json --mount TX TY TZ QX QY QZ QW [--domain N] [--speed S] [--frames N] \\
        [--color-encoding rgb8|bgr8|mono8] [--depth-encoding 16UC1|32FC1] [--odometry] [--faults] \\
        [--image-qos sensor_data|reliable] [--wait-for-readers-s T] [--linger-s T]

CAMERA.json and --mount are write_rosbag.py's: {"width", "height", "fx", "fy", "cx", "cy",
"distortion_model", "d"} (a model "none" is ROS's empty model with no coefficients), and X_BC,
the colour optical frame in base_link (metres, then a unit quaternion x y z w).
"""

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

from ros2_types import CONFIG, types
from tum_seq import (BODY, COLOR_TOPIC, DEPTH_TOPIC, INFO_TOPIC, ODOM_TOPIC, OPTICAL, TF_STATIC_TOPIC, TF_TOPIC, WORLD,
                     X_WB, InputError, Trajectory, camera_matrices, load_camera, ns, read_color, read_depth,
                     read_folder, unit)

LEAD_NS = 200_000_000         # T0: this long after the frames are ready to go
FAULT_GAP_NS = 50_000_000     # between the --faults messages
FAULT_STAMP_BEFORE_NS = 1_000_000_000
SETTLE_S = 0.25               # after the writers match, for the readers to match them
MAX_BLOCKING_S = 1.0          # a reliable writer's longest wait on a full history
POLICY_NAMES = {2: 'durability', 11: 'reliability', 13: 'history', 23: 'data representation'}  # DDS QoS policy ids


def percentile(values, p):
    s = sorted(values)
    return s[min(len(s) - 1, int(round(p / 100 * (len(s) - 1))))] if s else None


class Messages:
    """Builds the messages with ros2_types' classes."""

    def __init__(self, cam):
        self.t = types()
        self.cam = cam

    def header(self, stamp_ns, frame_id):
        t = self.t
        return t['Header'](stamp=t['Time'](sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
                           frame_id=frame_id)

    def image(self, stamp_ns, encoding, step, data):
        return self.t['Image'](header=self.header(stamp_ns, OPTICAL), height=self.cam['height'],
                               width=self.cam['width'], encoding=encoding, is_bigendian=0, step=step, data=data)

    def camera_info(self, stamp_ns, k=None, model=None):
        t, cam = self.t, self.cam
        k, r, p = camera_matrices(cam, k)
        return t['CameraInfo'](
            header=self.header(stamp_ns, OPTICAL), height=cam['height'], width=cam['width'],
            distortion_model=cam['distortion_model'] if model is None else model,
            d=[float(c) for c in cam['d']], k=[float(c) for c in k], r=r, p=[float(c) for c in p],
            binning_x=0, binning_y=0,
            roi=t['RegionOfInterest'](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))

    def tf(self, stamp_ns, parent, child, tr, q):
        t = self.t
        transform = t['Transform'](translation=t['Vector3'](x=tr[0], y=tr[1], z=tr[2]),
                                   rotation=t['Quaternion'](x=q[0], y=q[1], z=q[2], w=q[3]))
        return t['TFMessage'](transforms=[t['TransformStamped'](header=self.header(stamp_ns, parent),
                                                                 child_frame_id=child, transform=transform)])

    def odometry(self, stamp_ns, parent, child, tr, q):
        t = self.t
        pose = t['Pose'](position=t['Point'](x=tr[0], y=tr[1], z=tr[2]),
                         orientation=t['Quaternion'](x=q[0], y=q[1], z=q[2], w=q[3]))
        zero = t['Vector3'](x=0.0, y=0.0, z=0.0)
        return t['Odometry'](header=self.header(stamp_ns, parent), child_frame_id=child,
                             pose=t['PoseWithCovariance'](pose=pose, covariance=[0.0] * 36),
                             twist=t['TwistWithCovariance'](twist=t['Twist'](linear=zero, angular=zero),
                                                            covariance=[0.0] * 36))


def load(args):
    """The frames to publish: [(recorded ns, colour (data, step), depth (data, step), X_WB)], the camera, X_BC."""
    seq = Path(args.seq_dir)
    if not seq.is_dir():
        raise InputError(f'{seq}: no such folder')
    cam = load_camera(args.camera_json)
    t_BC = tuple(args.mount[:3])
    q_BC = unit(tuple(args.mount[3:]), '--mount')
    rgb, depth, poses = read_folder(seq)
    trajectory = Trajectory(seq, poses)
    pairs = list(zip(rgb, depth))
    if args.frames is not None:
        pairs = pairs[:args.frames]
    frames = []
    started = time.monotonic()
    for n, ((stamp, (name,)), (_, (dname,))) in enumerate(pairs, 1):
        t = ns(stamp)
        t_WC, q_WC = trajectory.X_WC(t)
        frames.append((t, read_color(seq / name, cam, args.color_encoding),
                       read_depth(seq / dname, cam, args.depth_encoding), X_WB(t_WC, q_WC, t_BC, q_BC)))
        if n % 10 == 0 or n == len(pairs):
            print(f'read {n}/{len(pairs)} frames ({time.monotonic() - started:.1f} s)', file=sys.stderr, flush=True)
    return frames, cam, (t_BC, q_BC)


def publish(args, frames, cam, mount):
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    def qos(reliable, depth, transient_local=False):
        return Qos(Policy.Reliability.Reliable(duration(seconds=MAX_BLOCKING_S)) if reliable
                   else Policy.Reliability.BestEffort,
                   Policy.History.KeepLast(depth),
                   Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
                   Policy.DataRepresentation(use_cdrv0_representation=True))

    m = Messages(cam)
    t = m.t
    image_qos = qos(True, 10) if args.image_qos == 'reliable' else qos(False, 5)
    topics = [(COLOR_TOPIC, t['Image'], image_qos), (DEPTH_TOPIC, t['Image'], image_qos),
              (INFO_TOPIC, t['CameraInfo'], image_qos), (TF_TOPIC, t['TFMessage'], qos(True, 100)),
              (TF_STATIC_TOPIC, t['TFMessage'], qos(True, 1, transient_local=True))]
    if args.odometry:
        topics.append((ODOM_TOPIC, t['Odometry'], qos(True, 10)))
    dp = DomainParticipant(args.domain)
    writers = {name: DataWriter(dp, Topic(dp, 'rt' + name, typ, qos=q), qos=q) for name, typ, q in topics}

    print(f'domain {args.domain}: waiting for a reader on each of {", ".join(writers)}', file=sys.stderr, flush=True)
    deadline = time.monotonic() + args.wait_for_readers_s
    while True:
        missing = [name for name, w in writers.items() if w.get_publication_matched_status().current_count < 1]
        if not missing:
            break
        if time.monotonic() >= deadline:
            refused = []
            for name in missing:
                status = writers[name].get_offered_incompatible_qos_status()
                if status.total_count:
                    policy = POLICY_NAMES.get(status.last_policy_id, f'policy {status.last_policy_id}')
                    refused.append(f'{name} (a reader asked for a {policy} it does not offer)')
            print(f'ros2_publish.py: error: no reader matched {", ".join(missing)} within '
                  f'{args.wait_for_readers_s:g} s (domain {args.domain}; '
                  + (f'incompatible QoS: {", ".join(refused)}' if refused else
                     'no reader running, another domain, or another CYCLONEDDS_URI?') + ')', file=sys.stderr)
            return None
        time.sleep(0.02)
    print('every topic has a reader', file=sys.stderr, flush=True)
    time.sleep(SETTLE_S)

    faults = {}
    lead = LEAD_NS + (6 * FAULT_GAP_NS if args.faults else 0)
    T0, mono0 = time.time_ns() + lead, time.monotonic_ns() + lead
    t_BC, q_BC = mount
    writers[TF_STATIC_TOPIC].write(m.tf(T0, BODY, OPTICAL, t_BC, q_BC))

    if args.faults:
        w, h = cam['width'], cam['height']
        s = T0 - FAULT_STAMP_BEFORE_NS
        short_row = w * 3 - 1
        depth_step = w * (2 if args.depth_encoding == '16UC1' else 4)
        bad = [
            ('unsupported_encoding', COLOR_TOPIC, lambda: m.image(s, 'yuv422', w * 2, bytes(w * 2 * h))),
            ('step_too_short', COLOR_TOPIC,
             lambda: m.image(s, args.color_encoding if args.color_encoding != 'mono8' else 'rgb8', short_row,
                             bytes(short_row * h))),
            ('non_finite_camera_info', INFO_TOPIC,
             lambda: m.camera_info(s, k=[math.nan, 0.0, cam['cx'], 0.0, cam['fy'], cam['cy'], 0.0, 0.0, 1.0])),
            ('unknown_distortion_model', INFO_TOPIC, lambda: m.camera_info(s, model='fisheye62')),
            ('non_unit_quaternion', TF_TOPIC, lambda: m.tf(s, WORLD, BODY, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.5))),
            ('data_too_short', DEPTH_TOPIC,
             lambda: m.image(s, args.depth_encoding, depth_step, bytes(depth_step * (h - 1)))),
        ]
        for label, topic, build in bad:
            writers[topic].write(build())
            faults[label] = faults.get(label, 0) + 1
            time.sleep(FAULT_GAP_NS / 1e9)

    t_0 = frames[0][0]
    stamps, late_ms, write_ms = [], [], []
    for n, (t_i, (color, color_step), (depth, depth_step), (t_WB, q_WB)) in enumerate(frames, 1):
        offset = round((t_i - t_0) / args.speed)
        wait = mono0 + offset - time.monotonic_ns()
        if wait > 0:
            time.sleep(wait / 1e9)
        started = time.monotonic_ns()
        late_ms.append((started - (mono0 + offset)) / 1e6)
        stamp = T0 + offset
        writers[TF_TOPIC].write(m.tf(stamp, WORLD, BODY, t_WB, q_WB))
        if args.odometry:
            writers[ODOM_TOPIC].write(m.odometry(stamp, WORLD, BODY, t_WB, q_WB))
        writers[INFO_TOPIC].write(m.camera_info(stamp))
        writers[COLOR_TOPIC].write(m.image(stamp, args.color_encoding, color_step, color))
        writers[DEPTH_TOPIC].write(m.image(stamp, args.depth_encoding, depth_step, depth))
        write_ms.append((time.monotonic_ns() - started) / 1e6)
        stamps.append(stamp)
        if n % 30 == 0 or n == len(frames):
            print(f'published {n}/{len(frames)} frames', file=sys.stderr, flush=True)

    time.sleep(args.linger_s)
    return {'frames': len(frames), 'faults': faults, 'stamps_ns': stamps,
            'publish_late_ms_max': round(max(late_ms), 3), 'write_ms_p50': round(percentile(write_ms, 50), 3),
            'write_ms_max': round(max(write_ms), 3)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('seq_dir', metavar='SEQ_DIR', nargs='?',
                        help='the TUM RGB-D folder (rgb.txt, depth.txt, groundtruth.txt)')
    parser.add_argument('--camera-json', metavar='CAMERA.json', help='the colour camera (see above)')
    parser.add_argument('--mount', nargs=7, type=float, metavar=('TX', 'TY', 'TZ', 'QX', 'QY', 'QZ', 'QW'),
                        help='X_BC: the optical frame in base_link, metres and a unit quaternion')
    parser.add_argument('--domain', type=int, default=0, help='the DDS domain id (default 0)')
    parser.add_argument('--speed', type=float, default=1.0, help='pace relative to the recording (default 1)')
    parser.add_argument('--frames', type=int, metavar='N', help='only the first N frames')
    parser.add_argument('--color-encoding', choices=['rgb8', 'bgr8', 'mono8'], default='rgb8')
    parser.add_argument('--depth-encoding', choices=['16UC1', '32FC1'], default='16UC1')
    parser.add_argument('--odometry', action='store_true', help="also publish the body's poses on /odom")
    parser.add_argument('--faults', action='store_true', help='first one message of each refusal (see above)')
    parser.add_argument('--image-qos', choices=['sensor_data', 'reliable'], default='sensor_data',
                        help='images and camera_info: best effort keep last 5 (default), or reliable keep last 10')
    parser.add_argument('--wait-for-readers-s', type=float, default=20.0, metavar='T',
                        help='how long to wait for a reader on every topic (default 20)')
    parser.add_argument('--linger-s', type=float, default=1.0, metavar='T',
                        help='stay up this long after the last frame, for reliable data to be delivered (default 1)')
    parser.add_argument('--write-config', metavar='FILE', help='write the loopback-only Cyclone config and exit')
    args = parser.parse_args()
    if args.write_config:
        with open(args.write_config, 'w') as f:
            f.write(CONFIG)
        return 0
    missing = [flag for flag, value in (('SEQ_DIR', args.seq_dir), ('--camera-json', args.camera_json),
                                        ('--mount', args.mount)) if value is None]
    if missing:
        parser.error(f'the following arguments are required: {", ".join(missing)}')
    if not args.speed > 0 or not math.isfinite(args.speed):
        parser.error(f'--speed {args.speed}: must be positive')
    if args.frames is not None and args.frames < 1:
        parser.error(f'--frames {args.frames}: must be at least 1')
    if not os.environ.get('CYCLONEDDS_URI'):
        print('ros2_publish.py: note: CYCLONEDDS_URI is not set, so Cyclone uses its defaults (every interface, '
              'multicast); for loopback only, write the config with --write-config FILE and set '
              'CYCLONEDDS_URI=file://FILE', file=sys.stderr)
    try:
        frames, cam, mount = load(args)
    except InputError as e:
        print(f'ros2_publish.py: error: {e}', file=sys.stderr)
        return 1
    try:
        summary = publish(args, frames, cam, mount)
    except KeyboardInterrupt:
        return 130
    if summary is None:
        return 3
    print(json.dumps(summary), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
