"""Tries to publish on a running pipeline's boundary, as an outside producer would.

Opens `reachline/<instance>/<boundary>` with the PyPI iceoryx2 binding and a ctypes
`reachline.Target.v2` (the layout of `print_targets.py`, from docs/wire_layout.md), asking for
no more than one publisher, and tries to create a publisher on it. Prints one line, `refused:
<iceoryx2's error>` or `accepted`, and exits 0 either way (2 when the service cannot be found
or opened at all): a boundary the pipeline file does not open to outside producers
(`external_inputs`) allows one publisher, the stage that produces it, and refuses this one.

    python tools/python/try_publish.py --instance default --boundary verdicts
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
    del publisher
    print("accepted")
    return 0


if __name__ == "__main__":
    sys.exit(main())
