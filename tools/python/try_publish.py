"""Tries to publish on a running pipeline's boundary, as an outside producer would.

Opens `reachline/<instance>/<boundary>` with the PyPI iceoryx2 binding and a ctypes
`reachline.Target.v3` (the layout of `print_targets.py`, from docs/wire_layout.md), asking for
no more than one publisher, and tries to create a publisher on it. Prints one line, `refused:
<iceoryx2's error>` or `accepted`, and exits 0 either way (2 when the service cannot be found
or opened at all): a boundary the pipeline file does not open to outside producers
(`external_inputs`) allows one publisher, the stage that produces it, and refuses this one.

With `--forge`, an accepted publisher sends three verdicts, each well formed in every field and
said to be reachable, that the publish gate must refuse: one captured 5 s from now (on this
host's CLOCK_MONOTONIC, the pipeline's clock), one 50 m from the arm, one whose trail says a
stage received it before it was captured. Their `seq` start at 2^40, apart from real frames.

    python tools/python/try_publish.py --instance default --boundary verdicts [--forge]
"""

import argparse
import os
import re
import sys
import time

import iceoryx2 as iox2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import print_targets as pt  # noqa: E402  (the Target layout and the pipeline's QoS)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instance", default="default")
    parser.add_argument("--boundary", default="verdicts", choices=["verdicts", "targets"],
                        help="a boundary whose payload is a Target")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the service")
    parser.add_argument("--forge", action="store_true", help="once accepted, send three forged verdicts")
    args = parser.parse_args()
    if not re.fullmatch(r"[a-z0-9_-]{1,32}", args.instance):
        parser.error(f"bad instance name {args.instance!r}")
    pt._check_layout()
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    config = iox2.config.global_config()
    config.global_cfg.prefix = iox2.FileName.new(f"iox2_rl_u{os.getuid()}_{args.instance}_")
    config.global_cfg.root_path = iox2.Path.new(f"/tmp/reachline_iox2_u{os.getuid()}/")
    service = f"reachline/{args.instance}/{args.boundary}"
    name = iox2.ServiceName.new(service)
    deadline = time.monotonic() + args.timeout
    while not iox2.Service.does_exist(name, config, iox2.MessagingPattern.PublishSubscribe, iox2.ServiceType.Ipc):
        if time.monotonic() >= deadline:
            print(f"try_publish: no service {service} after {args.timeout:g} s", file=sys.stderr)
            return 2
        time.sleep(0.1)
    try:
        node = (iox2.NodeBuilder.new().name(iox2.NodeName.new(f"{args.instance}/try_publish.py")).config(config)
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled).create(iox2.ServiceType.Ipc))
        pubsub = pt._open(node, name, lambda b: b.publish_subscribe(pt.Target)
                          .subscriber_max_buffer_size(pt.BUFFER).subscriber_max_borrowed_samples(pt.BORROWED)
                          .max_publishers(1).max_subscribers(pt.SUBSCRIBERS).history_size(pt.HISTORY), deadline)
    except Exception as e:
        print(f"try_publish: cannot open {service}: {e!r}", file=sys.stderr)
        return 2
    try:
        publisher = pubsub.publisher_builder().create()
    except Exception as e:
        print(f"refused: {e!r}")
        return 0
    if args.forge:
        kinds = ["ahead", "far", "backwards"]
        for k, kind in enumerate(kinds):
            publisher.send_copy(forged(kind, k))
        # A sample lives in its publisher's memory: keep it until the gate (which wakes at least
        # every 100 ms) has taken them.
        time.sleep(1.0)
        print(f"accepted; sent {len(kinds)} forged verdicts: {', '.join(kinds)}")
    else:
        print("accepted")
    del publisher
    return 0


def _name(field, text):
    data = text.encode()
    for i in range(32):
        field.bytes[i] = data[i] if i < len(data) else 0


def forged(kind, k):
    """A reachable verdict, well formed, of the kind the gate must still refuse."""
    now = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
    t = pt.Target()
    t.header.seq = (1 << 40) + k
    t.header.capture_ns = now + 5_000_000_000 if kind == "ahead" else now
    _name(t.header.frame, "base_link")
    _name(t.world_frame, "world")
    p = [50.5, 0.0, 0.5] if kind == "far" else [0.5, 0.0, 0.5]
    t.p_BT[:], t.p_WT[:] = p, p
    t.q_BT[:], t.q_WT[:] = [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]
    diagonal = [1e-6, 0.0, 0.0, 0.0, 1e-6, 0.0, 0.0, 0.0, 1e-6]
    t.cov_p_BT[:], t.cov_p_WT[:] = diagonal, diagonal
    t.sigma_m, t.margin_m, t.clearance_m = 1e-3, 0.1, 0.1
    t.score, t.verdict, t.detection_index, t.extrinsic_version = 0.9, 1, 0, 1
    if kind == "backwards":
        hop = t.header.trail.hops[0]
        hop.recv_ns, hop.send_ns, hop.stage = now - 1_000_000, now, 100
        t.header.trail.len = 1
    return t


if __name__ == "__main__":
    sys.exit(main())
