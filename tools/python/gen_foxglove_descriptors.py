#!/usr/bin/env python3
"""Regenerate the Foxglove protobuf schemas that reachline-record embeds.

reachline-record writes the Foxglove well-known messages as protobuf. An MCAP protobuf channel's
schema is a serialized google.protobuf.FileDescriptorSet holding the message's .proto file and
every file it imports. This script takes them from Foxglove's published Python package
(foxglove-schemas-protobuf, pinned in requirements-mcap.txt) and writes one .bin per message to
crates/record/src/foxglove/descriptors/, dependencies first, so the Rust crate needs neither
protoc nor a protobuf library.

    python3 tools/python/gen_foxglove_descriptors.py            # rewrite the .bin files
    python3 tools/python/gen_foxglove_descriptors.py --check    # exit 1 if any differs
    python3 tools/python/gen_foxglove_descriptors.py --golden   # print crates/record/tests/golden.rs's bytes

--golden encodes the sample messages of crates/record/tests/golden.rs with Python protobuf (the
reference implementation) and prints their bytes as hex, to pin the crate's hand-written encoder.
"""

import argparse
import importlib
import pathlib
import sys

from google.protobuf.descriptor_pb2 import FileDescriptorSet

# The messages reachline-record has typed builders for.
MESSAGES = ["RawImage", "CameraCalibration", "FrameTransforms", "SceneUpdate", "Log"]

OUT = pathlib.Path(__file__).resolve().parents[2] / "crates" / "record" / "src" / "foxglove" / "descriptors"


def descriptor_set(name: str) -> bytes:
    """The FileDescriptorSet of foxglove.<name>: its file and all imports, imports first."""
    module = importlib.import_module(f"foxglove_schemas_protobuf.{name}_pb2")
    out = FileDescriptorSet()
    seen = set()

    def add(file):
        if file.name in seen:
            return
        for dependency in file.dependencies:
            add(dependency)
        seen.add(file.name)
        file.CopyToProto(out.file.add())

    add(getattr(module, name).DESCRIPTOR.file)
    return out.SerializeToString(deterministic=True)


def golden() -> dict:
    """The sample messages of crates/record/tests/golden.rs, encoded by Python protobuf."""
    from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.Log_pb2 import Log
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
    from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    def stamp(field, ns):
        field.seconds, field.nanos = divmod(ns, 1_000_000_000)
        field.SetInParent()

    image = RawImage(frame_id="camera_optical", width=2, height=2, encoding="16UC1", step=4, data=bytes(range(8)))
    stamp(image.timestamp, 1_500_000_000)

    calibration = CameraCalibration(frame_id="camera_optical", width=640, height=480, distortion_model="plumb_bob")
    stamp(calibration.timestamp, 2_000_000_001)
    calibration.D.extend([0.1, -0.2, 0.0, 0.0, 0.01])
    calibration.K.extend([600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0])
    calibration.R.extend([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    calibration.P.extend([600.0, 0.0, 320.0, 0.0, 0.0, 600.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0])

    transforms = FrameTransforms()
    for parent, child, p, q in [
        ("world", "base_link", (1.0, 2.0, 0.0), (0.0, 0.0, 0.7071067811865476, 0.7071067811865476)),
        ("base_link", "camera_optical", (0.3, 0.0, 0.8), (-0.5, 0.5, -0.5, 0.5)),
    ]:
        t = transforms.transforms.add(parent_frame_id=parent, child_frame_id=child)
        stamp(t.timestamp, 3_000_000_000)
        t.translation.x, t.translation.y, t.translation.z = p
        t.translation.SetInParent()
        t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w = q
        t.rotation.SetInParent()

    scene = SceneUpdate()
    deletion = scene.deletions.add(type=SceneEntityDeletion.ALL)
    stamp(deletion.timestamp, 4_000_000_000)
    entity = scene.entities.add(frame_id="base_link", id="target-7", frame_locked=True)
    stamp(entity.timestamp, 4_000_000_000)
    entity.lifetime.SetInParent()
    entity.metadata.add(key="verdict", value="reachable")

    def primitive(shape, position, size, color):
        shape.pose.position.x, shape.pose.position.y, shape.pose.position.z = position
        shape.pose.position.SetInParent()
        shape.pose.orientation.w = 1.0
        shape.size.x, shape.size.y, shape.size.z = size
        shape.size.SetInParent()
        shape.color.r, shape.color.g, shape.color.b, shape.color.a = color
        shape.color.SetInParent()

    primitive(entity.cubes.add(), (0.0, 0.0, 0.5), (1.0, 1.0, 1.0), (0.0, 0.0, 1.0, 0.2))
    primitive(entity.spheres.add(), (0.5, -0.1, 0.3), (0.05, 0.05, 0.05), (0.0, 1.0, 0.0, 1.0))

    log = Log(level=Log.WARNING, message="depth hole", name="backproject", file="backproject.rs", line=42)
    stamp(log.timestamp, 5_000_000_000)

    messages = {"raw_image": image, "camera_calibration": calibration, "frame_transforms": transforms,
                "scene_update": scene, "log": log}
    return {name: m.SerializeToString(deterministic=True).hex() for name, m in messages.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    parser.add_argument("--golden", action="store_true", help="print the golden test messages' bytes")
    args = parser.parse_args()
    if args.golden:
        for name, hex_bytes in golden().items():
            print(f"{name} {hex_bytes}")
        return 0
    stale = []
    for name in MESSAGES:
        path = OUT / f"{name}.bin"
        data = descriptor_set(name)
        if args.check:
            if not path.exists() or path.read_bytes() != data:
                stale.append(str(path))
        else:
            path.write_bytes(data)
            print(f"wrote {path} ({len(data)} B)")
    if stale:
        print("out of date: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
