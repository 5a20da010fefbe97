#!/usr/bin/env python3
"""Print the targets a running reachline pipeline publishes, read from iceoryx2 shared memory.

A controller written in Python (or any language with iceoryx2 bindings) subscribes to
`reachline/<instance>/targets` the same way: set the instance's iceoryx2 file prefix
(`iox2_rl_u<uid>_<instance>_`) and the user's iceoryx2 root (`/tmp/reachline_iox2_u<uid>/`) in the
node's config, open the publish-subscribe service with a payload
type of the same name, size and alignment as the Rust `reachline_wire::Target`
(`reachline.Target.v3`, 584 bytes, align 8) and no user header, wait on the event service of the
same name (id 1 after each send, id 2 at end of stream), and validate every sample before trusting
it: shared memory is written by another process.

    python3 tools/python/print_targets.py --instance default
    python3 tools/python/print_targets.py --instance pytest1 --count 5 --timeout 20 --json

Exit status: 0 after --count targets (or at the end of the stream without --count), 1 when no
target arrived within --timeout or the stream ended before --count, 2 when the service could not
be opened (e.g. an incompatible layout version). The layout reference, rendered from the Rust code,
is docs/wire_layout.md.
"""

import argparse
import ctypes
import json
import math
import os
import re
import signal
import sys
import time

import iceoryx2 as iox2

LAYOUT_VERSION = 3
DATA_EVENT = 1  # reachline_wire::service::DATA_EVENT
END_OF_STREAM = 2  # reachline_wire::service::END_OF_STREAM
# The QoS the pipeline creates `targets` with (reachline_wire::service::qos; one publisher, as
# the pipeline does not open it to outside producers); an opener may ask for no more than this.
BUFFER, BORROWED, PUBLISHERS, SUBSCRIBERS, HISTORY = 64, 4, 1, 8, 0
STAGES = {1: "ingest", 2: "detect", 3: "backproject", 4: "refine", 5: "reach", 6: "publish", 7: "record",
          100: "external"}
VERDICTS = {1: "reachable", 2: "invalid_input", 3: "keep_out", 4: "in_collision", 5: "outside_envelope",
            6: "approach_blocked", 7: "invalid_depth", 8: "unresolved_transform", 9: "stale",
            10: "uncertain"}
DETECTIONS_CAPACITY = 128
TRAIL_CAPACITY = 8
WAIT_SLICE_S = 0.5  # longest single blocking wait, so Ctrl-C is handled promptly


def _versioned(name):
    return f"reachline.{name}.v{LAYOUT_VERSION}"


class FrameName(ctypes.Structure):
    """32 bytes of NUL-padded UTF-8 (1 to 31 bytes, no whitespace or control characters)."""
    _fields_ = [("bytes", ctypes.c_uint8 * 32)]

    @staticmethod
    def type_name():
        return _versioned("FrameName")


class Hop(ctypes.Structure):
    """One stage's pass: when it received its input and when it sent (monotonic ns), and how long
    before the receive its wait set woke it (0: not recorded)."""
    _fields_ = [("recv_ns", ctypes.c_int64), ("send_ns", ctypes.c_int64), ("stage", ctypes.c_uint16),
                ("reserved", ctypes.c_uint16), ("woke_before_recv_ns", ctypes.c_uint32)]

    @staticmethod
    def type_name():
        return _versioned("Hop")


class LatencyTrail(ctypes.Structure):
    _fields_ = [("hops", Hop * TRAIL_CAPACITY), ("len", ctypes.c_uint32), ("reserved", ctypes.c_uint32)]

    @staticmethod
    def type_name():
        return _versioned("LatencyTrail")


class Header(ctypes.Structure):
    _fields_ = [("seq", ctypes.c_uint64), ("capture_ns", ctypes.c_int64), ("frame", FrameName),
                ("trail", LatencyTrail)]

    @staticmethod
    def type_name():
        return _versioned("Header")


class Target(ctypes.Structure):
    """`reachline_wire::Target`; iceoryx2 matches it to the Rust type by name, size and alignment."""
    _fields_ = [
        ("header", Header),
        ("world_frame", FrameName),
        ("p_BT", ctypes.c_double * 3),
        ("q_BT", ctypes.c_double * 4),
        ("p_WT", ctypes.c_double * 3),
        ("q_WT", ctypes.c_double * 4),
        ("cov_p_BT", ctypes.c_double * 9),
        ("cov_p_WT", ctypes.c_double * 9),
        ("sigma_m", ctypes.c_double),
        ("margin_m", ctypes.c_double),
        ("clearance_m", ctypes.c_double),
        ("score", ctypes.c_float),
        ("class_", ctypes.c_uint16),  # `class` in Rust; a Python keyword
        ("reserved", ctypes.c_uint16),
        ("verdict", ctypes.c_uint32),
        ("detection_index", ctypes.c_uint32),
        ("extrinsic_version", ctypes.c_uint32),
        ("reserved2", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return _versioned("Target")


def _check_layout():
    """The layout of docs/wire_layout.md (rendered from the Rust code), checked at start."""
    for t, size in [(FrameName, 32), (Hop, 24), (LatencyTrail, 200), (Header, 248), (Target, 584)]:
        assert ctypes.sizeof(t) == size, (t.__name__, ctypes.sizeof(t))
        assert ctypes.alignment(t) == (1 if t is FrameName else 8), t.__name__
    offsets = {"header": 0, "world_frame": 248, "p_BT": 280, "q_BT": 304, "p_WT": 336, "q_WT": 360,
               "cov_p_BT": 392, "cov_p_WT": 464, "sigma_m": 536, "margin_m": 544, "clearance_m": 552,
               "score": 560, "class_": 564, "verdict": 568, "detection_index": 572, "extrinsic_version": 576,
               "reserved2": 580}
    for field, offset in offsets.items():
        assert getattr(Target, field).offset == offset, field
    assert Header.trail.offset == 48 and LatencyTrail.len.offset == 192 and Hop.stage.offset == 16


class Malformed(Exception):
    pass


def _frame_name(field, name):
    raw = bytes(name.bytes)
    end = raw.find(b"\0")
    if end <= 0 or any(raw[end:]):
        raise Malformed(f"{field}: not 1 to 31 bytes of NUL-padded text")
    try:
        text = raw[:end].decode("utf-8")
    except UnicodeDecodeError:
        raise Malformed(f"{field}: not UTF-8") from None
    if any(c.isspace() or not c.isprintable() for c in text):
        raise Malformed(f"{field}: holds whitespace or a control character")
    return text


def _finite(field, values):
    values = [float(v) for v in values]
    if not all(math.isfinite(v) for v in values):
        raise Malformed(f"{field}: not finite {values}")
    return values


def _unit_quaternion(field, q):
    q = _finite(field, q)
    norm = math.sqrt(sum(v * v for v in q))
    if abs(norm - 1.0) > 1e-6:
        raise Malformed(f"{field}: norm {norm:.9f}, expected 1 to within 1e-6")
    return q


def decode(t):
    """Checks a received Target as `Target::validate` does (and that it is reachable); a dict."""
    h = t.header
    if h.capture_ns <= 0:
        raise Malformed(f"header.capture_ns {h.capture_ns} <= 0")
    frame = _frame_name("header.frame", h.frame)
    world = _frame_name("world_frame", t.world_frame)
    if h.trail.len > TRAIL_CAPACITY:
        raise Malformed(f"trail.len {h.trail.len} > {TRAIL_CAPACITY}")
    trail, previous = [], h.capture_ns
    for i in range(h.trail.len):
        hop = h.trail.hops[i]
        if hop.stage == 0:
            raise Malformed(f"trail hop {i}: stage id 0")
        if hop.recv_ns < previous or hop.send_ns < hop.recv_ns:
            raise Malformed(f"trail hop {i}: time goes backwards")
        trail.append({"stage": hop.stage, "name": STAGES.get(hop.stage, "external"), "recv_ns": hop.recv_ns,
                      "send_ns": hop.send_ns, "transit_us": (hop.recv_ns - previous) / 1e3,
                      "work_us": (hop.send_ns - hop.recv_ns) / 1e3})
        previous = hop.send_ns
    if t.verdict != 1:
        raise Malformed(f"verdict {t.verdict} ({VERDICTS.get(t.verdict, 'unknown')}), expected 1 (reachable)")
    if t.detection_index >= DETECTIONS_CAPACITY:
        raise Malformed(f"detection_index {t.detection_index} >= {DETECTIONS_CAPACITY}")
    (score,) = _finite("score", [t.score])
    if not 0.0 <= score <= 1.0:
        raise Malformed(f"score {score} outside 0 to 1")
    cov, cov_W = _covariance("cov_p_BT", t.cov_p_BT), _covariance("cov_p_WT", t.cov_p_WT)
    margin, clearance, sigma = _finite("margin_m/clearance_m/sigma_m", [t.margin_m, t.clearance_m, t.sigma_m])
    if margin < 0 or clearance < 0 or sigma < 0:
        raise Malformed(f"margin {margin}, clearance {clearance} or sigma {sigma} < 0 for a reachable target")
    return {
        "seq": h.seq, "capture_ns": h.capture_ns, "frame": frame, "world_frame": world,
        "class": t.class_, "score": score, "verdict": "reachable", "detection_index": t.detection_index,
        "extrinsic_version": t.extrinsic_version,
        "p_BT": _finite("p_BT", t.p_BT), "q_BT": _unit_quaternion("q_BT", t.q_BT),
        "p_WT": _finite("p_WT", t.p_WT), "q_WT": _unit_quaternion("q_WT", t.q_WT),
        "cov_p_BT": cov, "cov_p_WT": cov_W, "sigma_m": sigma, "margin_m": margin, "clearance_m": clearance,
        "trail": trail,
        "capture_to_publish_us": (previous - h.capture_ns) / 1e3,
    }


def _covariance(name, values):
    cov = _finite(name, values)
    scale = max(abs(v) for v in cov)
    if any(cov[4 * i] < 0 for i in range(3)) or any(
            abs(cov[3 * i + j] - cov[3 * j + i]) > 1e-9 * scale for i, j in [(0, 1), (0, 2), (1, 2)]):
        raise Malformed(f"{name}: not symmetric with a non-negative diagonal")
    return cov


def _vec(v):
    return "[" + " ".join(f"{x:+.3f}" for x in v) + "]"


def line(d):
    hops = " ".join(f"{h['name']} {h['transit_us']:.0f}+{h['work_us']:.0f}" for h in d["trail"])
    return (f"seq {d['seq']:>6}  t {d['capture_ns'] / 1e9:.6f} s  class {d['class']} score {d['score']:.2f}  "
            f"p_BT {_vec(d['p_BT'])} m  p_WT {_vec(d['p_WT'])} m  margin {d['margin_m']:.3f} m  "
            f"| {hops} us (transit+work) | capture->publish {d['capture_to_publish_us']:.0f} us  "
            f"capture->here {d['capture_to_receive_us']:.0f} us")


def _open(node, name, build, deadline):
    """Opens a service of the pipeline, retrying while it is still being created."""
    while True:
        try:
            return build(node.service_builder(name)).open()
        except (iox2.PublishSubscribeOpenError, iox2.EventOpenError) as e:
            # Retry while the pipeline is still creating it; anything else (IncompatibleTypes, a
            # QoS it does not support) will not change.
            transient = any(w in repr(e) for w in ("DoesNotExist", "HangsInCreation", "InternalFailure", "Interrupt"))
            if not transient or (deadline is not None and time.monotonic() >= deadline):
                raise
            time.sleep(0.05)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instance", default="default", help="the pipeline instance (default: default)")
    parser.add_argument("--count", type=int, help="exit 0 after this many targets")
    parser.add_argument("--timeout", type=float, help="exit 1 when no target arrives for this many seconds")
    parser.add_argument("--json", action="store_true", help="one JSON object per target on stdout")
    args = parser.parse_args()
    if not re.fullmatch(r"[a-z0-9_-]{1,32}", args.instance):
        parser.error(f"bad instance name {args.instance!r}: expected 1 to 32 characters of [a-z0-9_-]")
    if args.count is not None and args.count < 1:
        parser.error("--count: expected at least 1")
    if args.timeout is not None and not args.timeout > 0:
        parser.error("--timeout: expected a number of seconds > 0")
    _check_layout()
    # A SIGTERM (e.g. from a test harness) unwinds like Ctrl-C, so the node is dropped cleanly.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    service = f"reachline/{args.instance}/targets"
    config = iox2.config.global_config()  # a copy
    # As crates/wire/src/service.rs: a prefix and a root directory of this user's own.
    prefix = f"iox2_rl_u{os.getuid()}_{args.instance}_"
    config.global_cfg.prefix = iox2.FileName.new(prefix)
    config.global_cfg.root_path = iox2.Path.new(f"/tmp/reachline_iox2_u{os.getuid()}/")
    name = iox2.ServiceName.new(service)
    start = time.monotonic()
    deadline = None if args.timeout is None else start + args.timeout

    # Create no node before the pipeline's services exist: the launcher refuses to start while a
    # node of its instance is alive and removes the instance's files before it starts the stages.
    waiting_said = False
    while not iox2.Service.does_exist(name, config, iox2.MessagingPattern.PublishSubscribe, iox2.ServiceType.Ipc):
        if deadline is not None and time.monotonic() >= deadline:
            print(f"print_targets: no service {service} (prefix {prefix}) after "
                  f"{args.timeout:g} s: is the pipeline running with --instance {args.instance}?", file=sys.stderr)
            return 1
        if not waiting_said:
            print(f"print_targets: waiting for {service} ...", file=sys.stderr)
            waiting_said = True
        time.sleep(0.1)

    try:
        node = (iox2.NodeBuilder.new().name(iox2.NodeName.new(f"{args.instance}/print_targets.py")).config(config)
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled).create(iox2.ServiceType.Ipc))
        pubsub = _open(node, name, lambda b: b.publish_subscribe(Target)  # no .user_header(): `()`
                       .subscriber_max_buffer_size(BUFFER).subscriber_max_borrowed_samples(BORROWED)
                       .max_publishers(PUBLISHERS).max_subscribers(SUBSCRIBERS).history_size(HISTORY), deadline)
        events = _open(node, name, lambda b: b.event(), deadline)
        subscriber = pubsub.subscriber_builder().buffer_size(BUFFER).create()
        listener = events.listener_builder().create()
    except Exception as e:
        hint = ""
        if "IncompatibleTypes" in repr(e):
            hint = f" (the pipeline's Target is not {Target.type_name()}, {ctypes.sizeof(Target)} B, align 8)"
        print(f"print_targets: cannot subscribe to {service}: {e!r}{hint}", file=sys.stderr)
        return 2

    received, skipped, ended = 0, 0, False
    last = start  # --timeout counts from the start until the first target, then between targets
    while True:
        # Drain first: samples sent before the listener existed were never notified to it.
        while (sample := subscriber.receive()) is not None:
            now_ns = time.monotonic_ns()  # CLOCK_MONOTONIC, the pipeline's clock
            target = Target.from_buffer_copy(ctypes.string_at(sample.payload_ptr, ctypes.sizeof(Target)))
            sample.delete()  # hand the slot back at once (at most 4 may be borrowed)
            try:
                d = decode(target)
            except Malformed as e:
                skipped += 1
                print(f"print_targets: skipped a malformed target (seq {target.header.seq}): {e}", file=sys.stderr)
                continue
            d["capture_to_receive_us"] = (now_ns - d["capture_ns"]) / 1e3
            print(json.dumps(d) if args.json else line(d), flush=True)
            received += 1
            last = time.monotonic()
            if args.count is not None and received >= args.count:
                return 0
        if ended:
            break
        if args.timeout is not None and time.monotonic() - last >= args.timeout:
            print(f"print_targets: no target on {service} for {args.timeout:g} s "
                  f"({received} received, {skipped} malformed)", file=sys.stderr)
            return 1
        wait = WAIT_SLICE_S
        if args.timeout is not None:
            wait = min(wait, max(0.0, last + args.timeout - time.monotonic()))
        for activation in listener.timed_wait(iox2.Duration.from_secs_f64(wait)):
            if activation.id.as_value == END_OF_STREAM:
                ended = True  # drain once more: the send is queued before its notification
    if args.count is not None:
        print(f"print_targets: {service} ended after {received} of {args.count} targets ({skipped} malformed)",
              file=sys.stderr)
        return 1
    print(f"print_targets: {service} ended: {received} targets, {skipped} malformed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
