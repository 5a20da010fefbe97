#!/usr/bin/env python3
"""Writes the golden CDR messages and the tiny bags that crates/ros2's tests read.

The bytes come from rosbags (an implementation independent of ours): `Typestore.serialize_cdr`
for the messages, `rosbags.rosbag2.Writer` with MCAP storage for the bags. The Rust tests check
every field decoded from them against the values below, so a value changed here must be changed
in crates/ros2/tests/ too.

    python3 -m venv /tmp/venv-rosbags
    /tmp/venv-rosbags/bin/pip install -r tools/python/requirements-rosbag.txt
    /tmp/venv-rosbags/bin/python crates/ros2/tests/data/make_fixtures.py

Run from anywhere; it writes next to itself and replaces what is there.
"""

import shutil
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

OUT = Path(__file__).resolve().parent
ts = get_typestore(Stores.ROS2_HUMBLE)
T = ts.types
Time = T['builtin_interfaces/msg/Time']
Header = T['std_msgs/msg/Header']
Image = T['sensor_msgs/msg/Image']
CameraInfo = T['sensor_msgs/msg/CameraInfo']
RegionOfInterest = T['sensor_msgs/msg/RegionOfInterest']
TFMessage = T['tf2_msgs/msg/TFMessage']
TransformStamped = T['geometry_msgs/msg/TransformStamped']
Transform = T['geometry_msgs/msg/Transform']
Vector3 = T['geometry_msgs/msg/Vector3']
Quaternion = T['geometry_msgs/msg/Quaternion']
Odometry = T['nav_msgs/msg/Odometry']
PoseWithCovariance = T['geometry_msgs/msg/PoseWithCovariance']
Pose = T['geometry_msgs/msg/Pose']
Point = T['geometry_msgs/msg/Point']
TwistWithCovariance = T['geometry_msgs/msg/TwistWithCovariance']
Twist = T['geometry_msgs/msg/Twist']
Duration = T['builtin_interfaces/msg/Duration']
PoseStamped = T['geometry_msgs/msg/PoseStamped']
PointStamped = T['geometry_msgs/msg/PointStamped']
PoseArray = T['geometry_msgs/msg/PoseArray']
ColorRGBA = T['std_msgs/msg/ColorRGBA']
CompressedImage = T['sensor_msgs/msg/CompressedImage']
Marker = T['visualization_msgs/msg/Marker']
MarkerArray = T['visualization_msgs/msg/MarkerArray']
UVCoordinate = T['visualization_msgs/msg/UVCoordinate']
MeshFile = T['visualization_msgs/msg/MeshFile']


def header(sec, nanosec, frame_id):
    return Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id)


# 3x2 rgb8, step 10: one padding byte per row (0xEE, which no pixel holds). frame_id is 26
# characters (27 with the NUL), so `height` needs a byte of padding, and `encoding` (5 with
# the NUL) leaves `step` needing two after `is_bigendian`.
RGB = bytes([
    10, 11, 12, 20, 21, 22, 30, 31, 32, 0xEE,
    40, 41, 42, 50, 51, 52, 60, 61, 62, 0xEE,
])
image_rgb8 = Image(
    header=header(1700000000, 123456789, 'camera_color_optical_frame'),
    height=2, width=3, encoding='rgb8', is_bigendian=0, step=10,
    data=np.frombuffer(RGB, dtype=np.uint8),
)

# 4x3 16UC1 (mm), little-endian, step 10: 2 padding bytes per row. frame_id of 13 characters.
DEPTH_MM = [0, 1000, 1234, 65535, 1, 2, 3, 4, 500, 0, 13107, 7]
depth_bytes = b''
for row in range(3):
    depth_bytes += np.array(DEPTH_MM[row * 4:(row + 1) * 4], dtype='<u2').tobytes() + b'\xee\xee'
image_16uc1 = Image(
    header=header(1700000001, 5, 'depth_optical'),
    height=3, width=4, encoding='16UC1', is_bigendian=0, step=10,
    data=np.frombuffer(depth_bytes, dtype=np.uint8),
)

camera_info = CameraInfo(
    header=header(1700000000, 123456789, 'camera_color_optical_frame'),
    height=480, width=640,
    distortion_model='plumb_bob',
    d=np.array([0.1, -0.25, 0.001, -0.0005, 0.08], dtype=np.float64),
    k=np.array([615.3, 0.0, 320.5, 0.0, 615.9, 240.25, 0.0, 0.0, 1.0], dtype=np.float64),
    r=np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], dtype=np.float64),
    p=np.array([615.3, 0.0, 320.5, 0.0, 0.0, 615.9, 240.25, 0.0, 0.0, 0.0, 1.0, 0.0], dtype=np.float64),
    binning_x=0, binning_y=0,
    roi=RegionOfInterest(x_offset=8, y_offset=4, height=472, width=624, do_rectify=True),
)


def transform(sec, nanosec, parent, child, t, q):
    return TransformStamped(
        header=header(sec, nanosec, parent),
        child_frame_id=child,
        transform=Transform(translation=Vector3(x=t[0], y=t[1], z=t[2]),
                            rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])),
    )


tf_message = TFMessage(transforms=[
    # Yaw of 0.5 rad about z.
    transform(1700000000, 5000000, 'world', 'base_link',
              (1.5, -0.25, 0.0), (0.0, 0.0, 0.24740395925452294, 0.9689124217106447)),
    # The optical frame (z forward, x right, y down) of a camera looking along base_link's x.
    transform(1700000000, 6000000, 'base_link', 'camera_color_optical_frame',
              (0.1, 0.02, 0.3), (-0.5, 0.5, -0.5, 0.5)),
])

odometry = Odometry(
    header=header(1700000002, 999999999, 'odom'),
    child_frame_id='base_link',
    pose=PoseWithCovariance(
        pose=Pose(position=Point(x=1.0, y=2.0, z=3.0),
                  orientation=Quaternion(x=0.0, y=0.0, z=0.6, w=0.8)),
        covariance=np.array([i * 0.01 for i in range(36)], dtype=np.float64),
    ),
    twist=TwistWithCovariance(
        twist=Twist(linear=Vector3(x=0.5, y=0.0, z=-0.125), angular=Vector3(x=0.0, y=0.0, z=0.1)),
        covariance=np.array([i * -0.5 for i in range(36)], dtype=np.float64),
    ),
)


# What reachline publishes. Frame ids, namespaces and texts have odd lengths so the fields after
# them need padding; colours and texture coordinates are float32, so only values float32 holds
# exactly (k / 2^n) are used, making the Rust literals the same numbers.
def pose(p, q):
    return Pose(position=Point(x=p[0], y=p[1], z=p[2]), orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))


pose_stamped = PoseStamped(
    header=header(1700000003, 250000000, 'world'),
    pose=pose((0.4, -0.3, 0.85), (0.0, 0.0, 0.6, 0.8)),
)

point_stamped = PointStamped(
    header=header(1700000004, 1, 'base_link'),
    point=Point(x=1.25, y=-2.5, z=0.125),
)

# frame_id 'map' (4 B with the NUL) puts the pose count 4 B short of an 8-byte boundary.
pose_array = PoseArray(
    header=header(1700000005, 0, 'map'),
    poses=[
        pose((0.5, -0.25, 1.125), (0.0, 0.0, 0.24740395925452294, 0.9689124217106447)),
        pose((-1.0, 0.0, 0.0), (-0.5, 0.5, -0.5, 0.5)),
    ],
)


def no_texture():
    return CompressedImage(header=header(0, 0, ''), format='', data=np.array([], dtype=np.uint8))


def no_mesh():
    return MeshFile(filename='', data=np.array([], dtype=np.uint8))


def marker(head, ns, id_, kind, at, scale, color, lifetime, text=''):
    return Marker(
        header=head, ns=ns, id=id_, type=kind, action=Marker.ADD, pose=at,
        scale=Vector3(x=scale[0], y=scale[1], z=scale[2]),
        color=ColorRGBA(r=color[0], g=color[1], b=color[2], a=color[3]),
        lifetime=Duration(sec=lifetime[0], nanosec=lifetime[1]),
        frame_locked=False, points=[], colors=[], texture_resource='', texture=no_texture(),
        uv_coordinates=[], text=text, mesh_resource='', mesh_file=no_mesh(),
        mesh_use_embedded_materials=False,
    )


marker_array = MarkerArray(markers=[
    # A target: a sphere where it is, lasting 2.5 s.
    marker(header(1700000006, 123000000, 'world'), 'reach', 7, Marker.SPHERE,
           pose((0.5, -0.25, 1.125), (0.0, 0.0, 0.24740395925452294, 0.9689124217106447)),
           (0.1, 0.2, 0.3), (0.25, 0.5, 1.0, 0.75), (2, 500000000)),
    # Its verdict as text above it (scale.z is the text height), lasting 0.1 s.
    marker(header(1700000006, 123000000, 'world'), 'reach_label', 8, Marker.TEXT_VIEW_FACING,
           pose((0.5, -0.25, 1.375), (0.0, 0.0, 0.0, 1.0)),
           (0.0, 0.0, 0.05), (1.0, 0.125, 0.0, 1.0), (0, 100000000), text='outside_workspace'),
])

# One Marker on its own with every sequence, the texture and the mesh file filled, both bools
# true (what the two above leave empty or false), and a lifetime of -1 s + 999999999 ns (-1 ns)
# for Duration's signed seconds.
marker_full = Marker(
    header=header(1700000007, 42, 'camera_color_optical_frame'),
    ns='mesh', id=-3, type=Marker.TRIANGLE_LIST, action=Marker.DELETE,
    pose=pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
    scale=Vector3(x=1.0, y=1.0, z=1.0),
    color=ColorRGBA(r=0.5, g=0.5, b=0.5, a=1.0),
    lifetime=Duration(sec=-1, nanosec=999999999),
    frame_locked=True,
    points=[Point(x=0.0, y=0.0, z=1.0), Point(x=0.5, y=0.0, z=1.0), Point(x=0.0, y=0.5, z=1.5)],
    colors=[ColorRGBA(r=1.0, g=0.0, b=0.0, a=1.0), ColorRGBA(r=0.0, g=1.0, b=0.0, a=0.5),
            ColorRGBA(r=0.0, g=0.0, b=1.0, a=0.25)],
    texture_resource='embedded://tex',
    texture=CompressedImage(header=header(1700000007, 41, 'tex'), format='png',
                            data=np.array([0x89, 0x50, 0x4E, 0x47, 0x0D], dtype=np.uint8)),
    uv_coordinates=[UVCoordinate(u=0.0, v=0.0), UVCoordinate(u=1.0, v=0.0), UVCoordinate(u=0.0, v=0.75)],
    text='',
    mesh_resource='package://reachline/arm.dae',
    mesh_file=MeshFile(filename='arm.stl', data=np.array([1, 2, 3], dtype=np.uint8)),
    mesh_use_embedded_materials=True,
)

MESSAGES = {
    'image_rgb8': (image_rgb8, Image),
    'image_16uc1': (image_16uc1, Image),
    'camera_info': (camera_info, CameraInfo),
    'tf_message': (tf_message, TFMessage),
    'odometry': (odometry, Odometry),
    'pose_stamped': (pose_stamped, PoseStamped),
    'point_stamped': (point_stamped, PointStamped),
    'pose_array': (pose_array, PoseArray),
    'marker_array': (marker_array, MarkerArray),
    'marker': (marker_full, Marker),
}

for name, (msg, cls) in MESSAGES.items():
    (OUT / f'{name}.cdr').write_bytes(bytes(ts.serialize_cdr(msg, cls.__msgtype__, little_endian=True)))
# The same CameraInfo in big-endian CDR (encapsulation 00 00): no ROS 2 middleware on a
# little-endian machine sends it, but the format allows it and the reader takes both.
(OUT / 'camera_info_be.cdr').write_bytes(
    bytes(ts.serialize_cdr(camera_info, CameraInfo.__msgtype__, little_endian=False)))


def tiny_image(sec, nanosec, seed):
    # 4x3 rgb8, tightly packed; pixel bytes seed, seed+1, ...
    data = np.array([(seed + i) % 256 for i in range(4 * 3 * 3)], dtype=np.uint8)
    return Image(header=header(sec, nanosec, 'camera_color_optical_frame'),
                 height=3, width=4, encoding='rgb8', is_bigendian=0, step=12, data=data)


def write_bag(path, compression=None):
    if path.exists():
        shutil.rmtree(path)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compression is not None:
        writer.set_compression(*compression)
    with writer as w:
        image = w.add_connection('/camera/color/image_raw', Image.__msgtype__, typestore=ts)
        info = w.add_connection('/camera/color/camera_info', CameraInfo.__msgtype__, typestore=ts)
        tf = w.add_connection('/tf', TFMessage.__msgtype__, typestore=ts)
        # In time order, on purpose not grouped by topic.
        t0 = 1700000000_000000000
        w.write(info, t0, ts.serialize_cdr(camera_info, CameraInfo.__msgtype__))
        w.write(image, t0 + 1, ts.serialize_cdr(tiny_image(1700000000, 1, 0), Image.__msgtype__))
        w.write(tf, t0 + 5000000, ts.serialize_cdr(tf_message, TFMessage.__msgtype__))
        w.write(image, t0 + 33333333, ts.serialize_cdr(tiny_image(1700000000, 33333333, 100), Image.__msgtype__))


write_bag(OUT / 'tiny_bag')
# The same bag with zstd-compressed MCAP chunks, which is what `ros2 bag record -s mcap` writes
# by default (the MCAP C++ writer's default compression).
write_bag(OUT / 'tiny_bag_zstd', (CompressionMode.STORAGE, CompressionFormat.ZSTD))
