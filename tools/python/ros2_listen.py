#!/usr/bin/env python3
"""Listen to reachline's ROS 2 bridge as a ROS 2 node would, with Cyclone DDS (PyPI `cyclonedds`,
an implementation independent of reachline's rustdds) and the ROS 2 message types declared as
its IDL classes. No ROS install.

Subscribes to <ns>/target (geometry_msgs/PoseStamped), <ns>/targets (PoseArray), <ns>/markers
(visualization_msgs/MarkerArray), <ns>/camera_info (sensor_msgs/CameraInfo), /tf and /tf_static
(tf2_msgs/TFMessage, /tf_static transient local), with the QoS ROS 2 nodes use, until no target
has come for --quiet-s seconds after the first (or --timeout-s passes). Prints one JSON object:

    {"targets": [[x, y, z, stamp_ns, received_unix_ns], ...], "arrays": N, "array_poses": N,
     "markers": {"<ns>": count, ...}, "marker_texts": [...], "tf": N, "tf_static": [transform...],
     "camera_info": {"count": N, "width":..., "k": [...], ...}, "incompatible_qos": [...]}

Discovery stays on 127.0.0.1 without multicast when CYCLONEDDS_URI names a file such as:
    <CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any"><General><Interfaces>
    <NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast>
    </General><Discovery><Peers><Peer address="127.0.0.1"/></Peers>
    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
    </Discovery></Domain></CycloneDDS>
(--write-config FILE writes exactly that and exits.)

    python3 tools/python/ros2_listen.py --domain 0 --namespace /reachline
"""

import argparse
import json
import sys
import time

from ros2_types import CONFIG, types  # the loopback config above; the messages as IDL classes


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--domain', type=int, default=0)
    parser.add_argument('--namespace', default='/reachline')
    parser.add_argument('--quiet-s', type=float, default=2.0, help='stop this long after the last target')
    parser.add_argument('--timeout-s', type=float, default=60.0, help='give up this long after starting')
    parser.add_argument('--mismatch', action='store_true',
                        help='also ask for <ns>/target as transient local, which the bridge does not offer')
    parser.add_argument('--write-config', metavar='FILE', help='write the loopback-only Cyclone config and exit')
    args = parser.parse_args()
    if args.write_config:
        with open(args.write_config, 'w') as f:
            f.write(CONFIG)
        return 0

    from cyclonedds.core import Listener, Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.internal import InvalidSample
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    t = types()

    reliable = lambda depth: Qos(Policy.Reliability.Reliable(duration(milliseconds=100)),
                                 Policy.History.KeepLast(depth), Policy.Durability.Volatile)
    latched = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.History.KeepLast(1),
                  Policy.Durability.TransientLocal)
    incompatible = []

    class Watch(Listener):
        def __init__(self, topic):
            super().__init__()
            self.topic = topic

        def on_requested_incompatible_qos(self, reader, status):
            incompatible.append(self.topic)

    dp = DomainParticipant(args.domain)
    ns = args.namespace.rstrip('/')

    def reader(name, typ, qos):
        topic = Topic(dp, 'rt' + name, typ, qos=qos)
        return DataReader(dp, topic, qos=qos, listener=Watch(name))

    # Deep histories: the counts must be the bridge's, not what a stalled Python loop let
    # keep-last overwrite.
    readers = {
        'target': reader(f'{ns}/target', t['PoseStamped'], reliable(1000)),
        'targets': reader(f'{ns}/targets', t['PoseArray'], reliable(1000)),
        'markers': reader(f'{ns}/markers', t['MarkerArray'], reliable(1000)),
        'camera_info': reader(f'{ns}/camera_info', t['CameraInfo'], reliable(1000)),
        'tf': reader('/tf', t['TFMessage'], reliable(1000)),
        'tf_static': reader('/tf_static', t['TFMessage'], latched),
    }
    if args.mismatch:
        topic = Topic(dp, f'rt{ns}/target', t['PoseStamped'], qos=reliable(1000))
        readers['mismatched'] = DataReader(dp, topic, qos=latched, listener=Watch(f'{ns}/target'))
    print('listening', file=sys.stderr, flush=True)
    out = {'targets': [], 'arrays': 0, 'array_poses': 0, 'markers': {}, 'marker_texts': [], 'tf': 0,
           'tf_static': [], 'camera_info': {'count': 0}, 'incompatible_qos': incompatible}
    start = time.monotonic()
    last_target = None
    while time.monotonic() - start < args.timeout_s:
        if last_target is not None and time.monotonic() - last_target > args.quiet_s:
            break
        got = False
        for s in readers['target'].take(N=100):
            got = True
            if isinstance(s, InvalidSample):  # a writer gone: no data
                continue
            now = time.time_ns()
            p = s.pose.position
            stamp = s.header.stamp.sec * 1_000_000_000 + s.header.stamp.nanosec
            out['targets'].append([p.x, p.y, p.z, stamp, now, s.header.frame_id])
            last_target = time.monotonic()
        for s in readers['targets'].take(N=100):
            got = True
            if isinstance(s, InvalidSample):  # a writer gone: no data
                continue
            out['arrays'] += 1
            out['array_poses'] += len(s.poses)
        for s in readers['markers'].take(N=100):
            got = True
            if isinstance(s, InvalidSample):  # a writer gone: no data
                continue
            for m in s.markers:
                out['markers'][m.ns] = out['markers'].get(m.ns, 0) + 1
                if m.type == 9 and m.text not in out['marker_texts']:
                    out['marker_texts'].append(m.text)
        for s in readers['camera_info'].take(N=100):
            got = True
            if isinstance(s, InvalidSample):  # a writer gone: no data
                continue
            out['camera_info'] = {'count': out['camera_info']['count'] + 1, 'width': s.width, 'height': s.height,
                                  'distortion_model': s.distortion_model, 'd': list(s.d), 'k': list(s.k)}
        for s in readers['tf'].take(N=100):
            got = True
            if isinstance(s, InvalidSample):  # a writer gone: no data
                continue
            out['tf'] += len(s.transforms)
        for s in readers['tf_static'].take(N=100):
            got = True
            if isinstance(s, InvalidSample):  # a writer gone: no data
                continue
            for tr in s.transforms:
                a, q = tr.transform.translation, tr.transform.rotation
                out['tf_static'].append({'parent': tr.header.frame_id, 'child': tr.child_frame_id,
                                         'translation': [a.x, a.y, a.z], 'rotation_xyzw': [q.x, q.y, q.z, q.w]})
        if not got:
            time.sleep(0.002)
    print(json.dumps(out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
