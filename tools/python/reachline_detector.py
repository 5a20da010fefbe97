"""The detector contract of docs/detectors.md, for a detector written in Python.

A detector outside the pipeline reads the RGB frames ingest publishes on
`reachline/<instance>/frames` and publishes one `Detections` message per frame it answers on
`reachline/<instance>/detections`, which the pipeline file opens to outside producers
(`external_inputs = ["detections"]`). `run()` does everything but the detecting:

- joins: waits for the pipeline's services, opens them with the pipeline's QoS and the layouts
  of docs/wire_layout.md (checked at start), and creates its subscriber, publisher, listener
  and notifier;
- per wake-up: takes the newest frame queued (older ones are released unread, as the
  built-in detector does), validates its header against the payload, gives `detect` a NumPy
  view of the pixels in shared memory (no copy; valid only during the call), and publishes
  what it returns with the frame's header and its own hop (stage id 100) on the latency trail;
- leaves: at the frames' end of stream it answers what is queued, sends its own end of stream
  on `detections` and returns. Without it the launcher ends the stream for it, after a grace
  period, and the run's summary says so.

    def detect(rgb, header):   # rgb: (height, width, 3) uint8 view; header: ImageHeader
        return [(u, v, box_min_u, box_min_v, box_max_u, box_max_v, score, class_id), ...]

    reachline_detector.run(detect, instance="default", name="my_detector")
"""

import ctypes
import os
import signal
import sys
import time

import iceoryx2 as iox2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import print_targets as pt  # noqa: E402  (Header, FrameName, the trail and the service helpers)

EXTERNAL_STAGE = 100  # reachline_wire::StageId::EXTERNAL
ENCODING_RGB8 = 1
MAX_SIDE = 8192
# The QoS of the two boundaries (docs/wire_layout.md). An opener asks for one publisher at most,
# as every reachline process does: the launcher decides how many the service allows (on
# `detections`, four when the pipeline file opens it to outside producers, else ingest's one).
FRAMES_QOS = dict(buffer=4, borrowed=4, publishers=1, subscribers=8, history=0)
DETECTIONS_QOS = dict(buffer=64, borrowed=4, publishers=1, subscribers=8, history=0)


class ImageHeader(ctypes.Structure):
    """`reachline_wire::ImageHeader`: the user header of every frame."""
    _fields_ = [("header", pt.Header), ("width", ctypes.c_uint32), ("height", ctypes.c_uint32),
                ("encoding", ctypes.c_uint32), ("stride_bytes", ctypes.c_uint32),
                ("depth_units_per_metre", ctypes.c_double)]

    @staticmethod
    def type_name():
        return pt._versioned("ImageHeader")


class Detection(ctypes.Structure):
    _fields_ = [("u", ctypes.c_double), ("v", ctypes.c_double), ("box_min_u", ctypes.c_double),
                ("box_min_v", ctypes.c_double), ("box_max_u", ctypes.c_double), ("box_max_v", ctypes.c_double),
                ("score", ctypes.c_float), ("class_", ctypes.c_uint16), ("reserved", ctypes.c_uint16)]

    @staticmethod
    def type_name():
        return pt._versioned("Detection")


class Detections(ctypes.Structure):
    _fields_ = [("header", pt.Header), ("count", ctypes.c_uint32), ("reserved", ctypes.c_uint32),
                ("items", Detection * pt.DETECTIONS_CAPACITY)]

    @staticmethod
    def type_name():
        return pt._versioned("Detections")


def check_layout():
    """The sizes and offsets of docs/wire_layout.md (rendered from the Rust code)."""
    pt._check_layout()
    for t, size in [(ImageHeader, 272), (Detection, 56), (Detections, 7424)]:
        assert ctypes.sizeof(t) == size and ctypes.alignment(t) == 8, (t.__name__, ctypes.sizeof(t))
    assert ImageHeader.width.offset == 248 and ImageHeader.depth_units_per_metre.offset == 264
    assert Detection.score.offset == 48 and Detection.class_.offset == 52
    assert Detections.count.offset == 248 and Detections.items.offset == 256


class BadFrame(Exception):
    """A frame whose header does not describe its payload (shared memory written by another process)."""


def frame_view(header, payload):
    """The frame's pixels as a (height, width, 3) uint8 NumPy view of shared memory, after
    checking the header against the payload as `ImageHeader::validate` does."""
    w, h, stride = header.width, header.height, header.stride_bytes
    if header.encoding != ENCODING_RGB8:
        raise BadFrame(f"encoding {header.encoding}, expected {ENCODING_RGB8} (RGB8)")
    if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE):
        raise BadFrame(f"{w}x{h}: width and height must be 1 to {MAX_SIDE}")
    if not 3 * w <= stride <= 6 * w + 64:
        raise BadFrame(f"stride {stride} B for {w} px of 3 B")
    if stride * h != payload.len():
        raise BadFrame(f"stride {stride} x {h} rows is not the payload's {payload.len()} B")
    if header.header.capture_ns <= 0:
        raise BadFrame(f"capture_ns {header.header.capture_ns} <= 0")
    rows = np.frombuffer(payload.as_memory_view(), dtype=np.uint8).reshape(h, stride)
    return rows[:, :3 * w].reshape(h, w, 3)


def _config(instance):
    config = iox2.config.global_config()  # a copy
    config.global_cfg.prefix = iox2.FileName.new(f"iox2_rl_u{os.getuid()}_{instance}_")
    config.global_cfg.root_path = iox2.Path.new(f"/tmp/reachline_iox2_u{os.getuid()}/")
    return config


def _pubsub(payload, qos, header=None):
    def build(b):
        b = b.publish_subscribe(payload)
        if header is not None:
            b = b.user_header(header)
        return (b.subscriber_max_buffer_size(qos["buffer"]).subscriber_max_borrowed_samples(qos["borrowed"])
                .max_publishers(qos["publishers"]).max_subscribers(qos["subscribers"]).history_size(qos["history"]))
    return build


def now_ns():
    """CLOCK_MONOTONIC, the pipeline's clock."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def answer(frame_header, found, woke_ns, recv_ns):
    """The Detections message for one frame: its header, `found` (at most 128), and this
    detector's hop on the trail."""
    out = Detections()
    ctypes.memmove(ctypes.byref(out.header), ctypes.byref(frame_header), ctypes.sizeof(pt.Header))
    for k, d in enumerate(found[:pt.DETECTIONS_CAPACITY]):
        item = out.items[k]
        item.u, item.v, item.box_min_u, item.box_min_v, item.box_max_u, item.box_max_v = (float(x) for x in d[:6])
        item.score = min(max(float(d[6]), 0.0), 1.0)
        item.class_ = int(d[7])
    out.count = min(len(found), pt.DETECTIONS_CAPACITY)
    trail = out.header.trail
    if trail.len >= pt.TRAIL_CAPACITY:
        raise BadFrame(f"the frame's trail is full ({trail.len} hops)")
    hop = trail.hops[trail.len]
    hop.stage, hop.recv_ns, hop.send_ns = EXTERNAL_STAGE, recv_ns, max(now_ns(), recv_ns)
    before = recv_ns - woke_ns
    hop.woke_before_recv_ns = max(before, 1) if 0 <= before < 2**32 else 0
    trail.len += 1
    return out


def run(detect, instance="default", name="detector", timeout_s=30.0, delay_s=0.0, die_after=None, log=sys.stderr):
    """Joins pipeline `instance` as detector `name` and answers its frames with `detect` until
    the frames end (returns 0), SIGINT/SIGTERM (ends its stream, returns 0) or no pipeline
    within `timeout_s` (returns 1); 2 when a service cannot be opened. `delay_s` and
    `die_after` (frames) make it a slow or a dying detector, for tests."""
    check_layout()
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    config = _config(instance)
    frames_name = iox2.ServiceName.new(f"reachline/{instance}/frames")
    detections_name = iox2.ServiceName.new(f"reachline/{instance}/detections")
    deadline = time.monotonic() + timeout_s
    # No node before the services exist: the launcher refuses to start beside a live node of
    # its instance.
    while not all(iox2.Service.does_exist(n, config, iox2.MessagingPattern.PublishSubscribe, iox2.ServiceType.Ipc)
                  for n in (frames_name, detections_name)):
        if time.monotonic() >= deadline or stop:
            print(f"{name}: no pipeline {instance!r} after {timeout_s:g} s", file=log)
            return 1
        time.sleep(0.05)
    try:
        node = (iox2.NodeBuilder.new().name(iox2.NodeName.new(f"{instance}/{name}")).config(config)
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled).create(iox2.ServiceType.Ipc))
        frames = pt._open(node, frames_name, _pubsub(iox2.Slice[ctypes.c_uint8], FRAMES_QOS, ImageHeader), deadline)
        detections = pt._open(node, detections_name, _pubsub(Detections, DETECTIONS_QOS), deadline)
        frames_events = pt._open(node, frames_name, lambda b: b.event(), deadline)
        detections_events = pt._open(node, detections_name, lambda b: b.event(), deadline)
        subscriber = frames.subscriber_builder().buffer_size(FRAMES_QOS["buffer"]).create()
        listener = frames_events.listener_builder().create()
        try:
            publisher = detections.publisher_builder().create()
        except Exception as e:
            if "ExceedsMaxSupportedPublishers" in repr(e):
                raise RuntimeError("the pipeline does not open `detections` to outside producers: add "
                                   "external_inputs = [\"detections\"] to its file (pipelines/external_detector.toml)"
                                   ) from e
            raise
        notifier = detections_events.notifier_builder().default_event_id(iox2.EventId.new(pt.DATA_EVENT)).create()
    except Exception as e:
        print(f"{name}: cannot join pipeline {instance!r}: {e!r}", file=log)
        return 2
    print(f"{name}: joined pipeline {instance!r}", file=log, flush=True)

    answered, refused, ended = 0, 0, False
    woke = now_ns()
    while True:
        # Drain first (frames sent before the listener existed were never notified to it);
        # newest only: behind the camera, the freshest frame is the one worth answering.
        newest, superseded = None, 0
        while (sample := subscriber.receive()) is not None:
            if newest is not None:
                newest.delete()
                superseded += 1
            newest = sample
        if newest is not None:
            recv = now_ns()
            header = newest.user_header().contents
            rgb = None
            try:
                rgb = frame_view(header, newest.payload())
                found = detect(rgb, header)
                if delay_s > 0:
                    time.sleep(delay_s)
                out = answer(header.header, found, woke, recv)
            except BadFrame as e:
                refused += 1
                print(f"{name}: refused frame {header.header.seq}: {e}", file=log)
                out = None
            del rgb  # the view must not outlive the sample
            newest.delete()
            if out is not None:
                publisher.send_copy(out)
                notifier.notify()
                answered += 1
                if die_after is not None and answered >= die_after:
                    os.kill(os.getpid(), signal.SIGKILL)  # a crash: no goodbye, no end of stream
            continue  # drain again before sleeping
        if ended or stop:
            break
        for event in listener.timed_wait(iox2.Duration.from_millis(500)):
            if event.id.as_value == pt.END_OF_STREAM:
                ended = True
        woke = now_ns()
    notifier.notify_with_custom_event_id(iox2.EventId.new(pt.END_OF_STREAM))
    print(f"{name}: {answered} frames answered, {refused} refused; end of stream", file=log, flush=True)
    return 0
