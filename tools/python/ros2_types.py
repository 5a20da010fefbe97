"""ROS 2 messages as Cyclone DDS IDL classes (PyPI `cyclonedds`), with ROS 2's DDS type names
(`pkg::msg::dds_::Name_`) and field layouts (Humble), for the scripts that speak ROS 2 over DDS
without a ROS install: tools/python/ros2_listen.py (reachline's bridge, subscribed) and
tools/python/ros2_publish.py (a camera and a robot, published).

`types()` returns the classes by name ('PoseStamped', 'Image', 'CameraInfo', ...); cyclonedds is
imported only then, so a script can write CONFIG without it. DDS topic names are the ROS names
prefixed with "rt" (/tf is "rt/tf").

`sensor_msgs/msg/Image.data` is a sequence<uint8> on the wire as usual, but its Python machine
is replaced by one that copies bytes whole: cyclonedds 11 packs and unpacks a sequence[uint8]
element by element (struct.pack of 921600 arguments, ~70-100 ms for a 640x480 rgb8 image, and a
list of ints back), this one takes any bytes-like object (bytes, bytearray, memoryview, a
numpy array) and gives `bytes` back, in about a millisecond. The bytes on the wire are the same.

CONFIG keeps discovery and data on 127.0.0.1 without multicast; point CYCLONEDDS_URI at a file
holding it (`ros2_listen.py --write-config FILE` or `ros2_publish.py --write-config FILE`).
"""

import functools
from dataclasses import dataclass

CONFIG = ('<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any"><General><Interfaces>'
          '<NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast>'
          '</General><Discovery><Peers><Peer address="127.0.0.1"/></Peers>'
          '<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>'
          '</Discovery></Domain></CycloneDDS>\n')


def _octets_machine():
    """A sequence<uint8> machine that writes and reads the bytes in one copy."""
    from cyclonedds.idl._machinery import PlainCdrV2SequenceOfPrimitiveMachine
    from cyclonedds.idl.types import uint8

    class OctetsMachine(PlainCdrV2SequenceOfPrimitiveMachine):
        def serialize(self, buffer, value, *args, **kwargs):
            buffer.align(4)
            buffer.write('I', 4, len(value))
            if len(value):
                buffer.write_bytes(value)

        def deserialize(self, buffer, *args, **kwargs):
            buffer.align(4)
            return buffer.read_bytes(buffer.read('I', 4))

    return OctetsMachine(uint8)


def _fast_octets(cls, *fields):
    """Swaps the machines of `cls`'s sequence[uint8] `fields` for OctetsMachine (both XCDR
    versions: a sequence of a primitive is the same in either)."""
    idl = cls.__idl__
    idl.populate()
    machine = _octets_machine()
    for struct in (idl.v1_machine, idl.v2_machine):
        members = struct.members_machines  # a final struct's StructMachine
        for f in fields:
            assert f in members, (cls, f)
            members[f] = machine


@functools.lru_cache(maxsize=None)
def types():
    """The ROS 2 messages as Cyclone IDL classes (ROS 2's DDS names: pkg::msg::dds_::Name_)."""
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32

    @dataclass
    class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
        sec: int32
        nanosec: uint32

    @dataclass
    class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
        sec: int32
        nanosec: uint32

    @dataclass
    class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
        stamp: Time
        frame_id: str

    @dataclass
    class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
        x: float64
        y: float64
        z: float64

    @dataclass
    class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
        x: float64
        y: float64
        z: float64

    @dataclass
    class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
        x: float64
        y: float64
        z: float64
        w: float64

    @dataclass
    class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
        position: Point
        orientation: Quaternion

    @dataclass
    class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
        header: Header
        pose: Pose

    @dataclass
    class PoseArray(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
        header: Header
        poses: sequence[Pose]

    @dataclass
    class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
        translation: Vector3
        rotation: Quaternion

    @dataclass
    class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
        header: Header
        child_frame_id: str
        transform: Transform

    @dataclass
    class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
        transforms: sequence[TransformStamped]

    @dataclass
    class ColorRGBA(IdlStruct, typename="std_msgs::msg::dds_::ColorRGBA_"):
        r: float32
        g: float32
        b: float32
        a: float32

    @dataclass
    class CompressedImage(IdlStruct, typename="sensor_msgs::msg::dds_::CompressedImage_"):
        header: Header
        format: str
        data: sequence[uint8]

    @dataclass
    class UVCoordinate(IdlStruct, typename="visualization_msgs::msg::dds_::UVCoordinate_"):
        u: float32
        v: float32

    @dataclass
    class MeshFile(IdlStruct, typename="visualization_msgs::msg::dds_::MeshFile_"):
        filename: str
        data: sequence[uint8]

    @dataclass
    class Marker(IdlStruct, typename="visualization_msgs::msg::dds_::Marker_"):
        header: Header
        ns: str
        id: int32
        type: int32
        action: int32
        pose: Pose
        scale: Vector3
        color: ColorRGBA
        lifetime: Duration
        frame_locked: bool
        points: sequence[Point]
        colors: sequence[ColorRGBA]
        texture_resource: str
        texture: CompressedImage
        uv_coordinates: sequence[UVCoordinate]
        text: str
        mesh_resource: str
        mesh_file: MeshFile
        mesh_use_embedded_materials: bool

    @dataclass
    class MarkerArray(IdlStruct, typename="visualization_msgs::msg::dds_::MarkerArray_"):
        markers: sequence[Marker]

    @dataclass
    class RegionOfInterest(IdlStruct, typename="sensor_msgs::msg::dds_::RegionOfInterest_"):
        x_offset: uint32
        y_offset: uint32
        height: uint32
        width: uint32
        do_rectify: bool

    @dataclass
    class CameraInfo(IdlStruct, typename="sensor_msgs::msg::dds_::CameraInfo_"):
        header: Header
        height: uint32
        width: uint32
        distortion_model: str
        d: sequence[float64]
        k: array[float64, 9]
        r: array[float64, 9]
        p: array[float64, 12]
        binning_x: uint32
        binning_y: uint32
        roi: RegionOfInterest

    @dataclass
    class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
        header: Header
        height: uint32
        width: uint32
        encoding: str
        is_bigendian: uint8
        step: uint32
        data: sequence[uint8]  # fast: see _fast_octets

    @dataclass
    class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
        pose: Pose
        covariance: array[float64, 36]

    @dataclass
    class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
        linear: Vector3
        angular: Vector3

    @dataclass
    class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
        twist: Twist
        covariance: array[float64, 36]

    @dataclass
    class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
        header: Header
        child_frame_id: str
        pose: PoseWithCovariance
        twist: TwistWithCovariance

    _fast_octets(Image, 'data')
    return {name: cls for name, cls in locals().items() if isinstance(cls, type) and issubclass(cls, IdlStruct)
            and cls is not IdlStruct}
