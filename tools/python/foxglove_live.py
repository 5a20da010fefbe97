#!/usr/bin/env python3
"""A Foxglove WebSocket client for reachline's live view, written from the protocol's spec
(github.com/foxglove/ws-protocol, subprotocol foxglove.sdk.v1) with the `websockets` package:
nothing of reachline or of the `foxglove` crate's server is used.

    python3 tools/python/foxglove_live.py ws://127.0.0.1:8765 --topics targets frames

Modes:
  read   subscribe to the channels whose topics end in `--topics`, decode every message
         (protobuf ones with Foxglove's published classes, `foxglove-schemas-protobuf`; JSON ones
         with `json`) and, when the server closes, print one JSON line: per topic, how many
         arrived and what they held (image sizes, target ids).
  stall  subscribe to every channel and never read (until killed, or `--for-s`): the socket's
         buffers fill, and the server must drop this client's messages rather than wait for it.
  churn  connect, subscribe to every channel, disconnect, again, until the server goes away;
         prints how many connections it made.

Exits 0 when the server closed the connection (the run ended), 1 on a protocol error (what
was wrong is printed), 2 when it never reached the server within `--timeout`.
"""

import argparse
import json
import socket
import struct
import sys
import time

from websockets.exceptions import ConnectionClosed, InvalidHandshake
from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


class ProtocolError(Exception):
    pass


def open_connection(url, timeout_s, close_timeout_s=10.0):
    """Connects, retrying until `timeout_s`: the server starts with the recorder."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            ws = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=2, max_size=None, max_queue=4,
                         close_timeout=close_timeout_s)
        except (OSError, InvalidHandshake, TimeoutError):
            if time.monotonic() > deadline:
                return None
            time.sleep(0.05)
            continue
        if ws.subprotocol != SUBPROTOCOL:
            raise ProtocolError(f"the server chose subprotocol {ws.subprotocol!r}, not {SUBPROTOCOL}")
        return ws


def advertised(ws, want):
    """The channels of the first `advertise`, after `serverInfo`, that `want` accepts."""
    info = None
    while True:
        message = ws.recv(timeout=10)
        if isinstance(message, bytes):
            raise ProtocolError("binary data before any subscription")
        op = json.loads(message)
        if op.get("op") == "serverInfo":
            info = op
        elif op.get("op") == "advertise":
            if info is None:
                raise ProtocolError("advertise before serverInfo")
            channels = {c["id"]: c for c in op["channels"] if want(c["topic"])}
            return info, channels
        elif op.get("op") == "status" and op.get("level", 0) >= 2:
            raise ProtocolError(f"server error: {op.get('message')}")


def subscribe(ws, channels):
    """Subscribes to each channel, subscription id = index; returns {subscription: channel}."""
    subs = {i: c for i, c in enumerate(channels.values(), start=1)}
    ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": i, "channelId": c["id"]} for i, c in subs.items()]}))
    return subs


def decoder(channel):
    """Decodes one message of `channel` into a small summary, raising on what does not parse."""
    schema, encoding = channel.get("schemaName"), channel["encoding"]
    if encoding == "json":
        def decode(payload):
            value = json.loads(payload)
            if not isinstance(value, dict):
                raise ProtocolError(f"{channel['topic']}: a JSON message that is not an object")
            return value
        return decode
    if encoding != "protobuf":
        raise ProtocolError(f"{channel['topic']}: unexpected encoding {encoding!r}")
    from foxglove_schemas_protobuf import CameraCalibration_pb2, FrameTransforms_pb2, Log_pb2, RawImage_pb2, SceneUpdate_pb2
    classes = {
        "foxglove.RawImage": RawImage_pb2.RawImage,
        "foxglove.CameraCalibration": CameraCalibration_pb2.CameraCalibration,
        "foxglove.FrameTransforms": FrameTransforms_pb2.FrameTransforms,
        "foxglove.SceneUpdate": SceneUpdate_pb2.SceneUpdate,
        "foxglove.Log": Log_pb2.Log,
    }
    if schema not in classes:
        raise ProtocolError(f"{channel['topic']}: unknown protobuf schema {schema!r}")
    cls = classes[schema]

    def decode(payload):
        m = cls()
        m.ParseFromString(payload)
        if schema == "foxglove.RawImage" and len(m.data) != m.step * m.height:
            raise ProtocolError(f"{channel['topic']}: {len(m.data)} bytes for step {m.step} x height {m.height}")
        return m
    return decode


def read(ws, channels):
    subs = subscribe(ws, channels)
    decoders = {i: decoder(c) for i, c in subs.items()}
    counts = {c["topic"]: 0 for c in subs.values()}
    images = {}
    targets = []
    try:
        while True:
            message = ws.recv()
            if isinstance(message, str):
                op = json.loads(message)
                if op.get("op") == "status" and op.get("level", 0) >= 2:
                    raise ProtocolError(f"server error: {op.get('message')}")
                continue
            if len(message) < 13 or message[0] != MESSAGE_DATA:
                raise ProtocolError(f"binary message of {len(message)} bytes, opcode {message[:1].hex()}")
            sub, _log_time = struct.unpack_from("<IQ", message, 1)
            if sub not in subs:
                raise ProtocolError(f"data for subscription {sub}, which was never made")
            topic = subs[sub]["topic"]
            value = decoders[sub](message[13:])
            counts[topic] += 1
            if subs[sub].get("schemaName") == "foxglove.RawImage":
                images.setdefault(topic, set()).add((value.width, value.height, value.encoding))
            if subs[sub].get("schemaName") == "reachline.Verdict" and topic.endswith("/targets"):
                targets.append([value["seq"], value["detection_index"]])
    except ConnectionClosed:
        pass
    return {
        "counts": counts,
        "images": {t: sorted(list(s) for s in v) for t, v in images.items()},
        "targets": targets,
    }


def stall(ws, for_s):
    """Subscribes to everything, then never reads (for `for_s`, or until killed)."""
    subscribe(ws, advertised(ws, lambda _: True)[1])
    # websockets' reader thread stops taking frames off the socket once `max_queue` wait
    # unread, so the kernel's buffers fill and TCP holds the server back.
    started = time.monotonic()
    while for_s is None or time.monotonic() - started < for_s:
        time.sleep(0.1)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("url", help="ws://host:port, from live.json in the run directory")
    parser.add_argument("--mode", choices=["read", "stall", "churn"], default="read")
    parser.add_argument("--topics", nargs="*", default=None,
                        help="read only channels whose topic ends in /NAME (default: every channel)")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the server")
    parser.add_argument("--for-s", type=float, default=None, help="stall/churn: stop after this long")
    args = parser.parse_args()
    if not args.url.startswith("ws://"):
        parser.error(f"{args.url!r}: expected a ws:// URL")
    want = (lambda t: True) if not args.topics else (lambda t: any(t.endswith("/" + n) for n in args.topics))
    ws = open_connection(args.url, args.timeout, close_timeout_s=0.05 if args.mode == "churn" else 10.0)
    if ws is None:
        print(f"no Foxglove WebSocket server at {args.url} within {args.timeout} s", file=sys.stderr)
        return 2
    try:
        if args.mode == "read":
            info, channels = advertised(ws, want)
            if args.topics and len({t for t in args.topics if any(c["topic"].endswith("/" + t) for c in channels.values())}) != len(args.topics):
                raise ProtocolError(f"asked for {args.topics}, advertised: {sorted(c['topic'] for c in channels.values())}")
            result = read(ws, channels)
            result["server"] = info.get("name")
            print(json.dumps(result))
        elif args.mode == "stall":
            stall(ws, args.for_s)
        else:
            connections = 0
            started = time.monotonic()
            while args.for_s is None or time.monotonic() - started < args.for_s:
                connections += 1
                try:
                    subscribe(ws, advertised(ws, lambda _: True)[1])
                    ws.recv(timeout=0.05)
                except TimeoutError:
                    pass
                except ConnectionClosed:
                    break
                # Unread frames sit before the server's close frame: do not wait for it.
                ws.close()
                ws = open_connection(args.url, 1.0, close_timeout_s=0.05)
                if ws is None:
                    break
            print(json.dumps({"connections": connections}))
    except ProtocolError as e:
        print(f"foxglove_live: {e}", file=sys.stderr)
        return 1
    except ConnectionClosed:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
