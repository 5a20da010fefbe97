#!/usr/bin/env python3
"""Does a live-view client slow the pipeline? `pipelines/live.toml` run with no client, with one
that reads everything, one that never reads and one that keeps reconnecting, in interleaved
rounds, and the targets' latency compared (docs/live_view.md quotes the table).

    cargo build --release --features live
    /tmp/venv-live/bin/python tools/python/live_view_load.py --rounds 3 --frames 300

Needs the packages of tools/python/requirements-live.txt (foxglove_live.py is the client).
Writes the table to stdout and every run's numbers to target/live-load/results.json.
"""

import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODES = ["none", "read", "stall", "churn"]


def pipeline(dir):
    """pipelines/live.toml with absolute paths and the live view on a free port."""
    config = ROOT / "config"
    record = (config / "stages/record_live.toml").read_text().replace('bind = "127.0.0.1:8765"', 'bind = "127.0.0.1:0"')
    (dir / "record_live.toml").write_text(record.replace('"../', f'"{config}/'))
    text = (ROOT / "pipelines/live.toml").read_text()
    text = text.replace('"../config/stages/record_live.toml"', json.dumps(str(dir / "record_live.toml")))
    text = text.replace('"../config', f'"{config}')
    path = dir / "live.toml"
    path.write_text(text)
    return path


def one(binary, path, out, mode, frames, instance):
    shutil.rmtree(out, ignore_errors=True)
    run = subprocess.Popen([binary, "run", "--quiet", "--frames", str(frames), "--instance", instance,
                            "--out", str(out), str(path)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    live = out / "live.json"
    while not live.is_file():
        if run.poll() is not None:
            sys.exit(f"the run ended before the live view started: {run.stderr.read().decode()}")
        time.sleep(0.02)
    time.sleep(0.05)
    url = json.loads(live.read_text())["url"]
    client = None
    if mode != "none":
        args = [sys.executable, str(ROOT / "tools/python/foxglove_live.py"), url, "--mode", mode]
        client = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, err = run.communicate()
    if client is not None:
        if mode == "stall":
            client.kill()
        said, client_err = client.communicate(timeout=30)
        if mode != "stall" and client.returncode != 0:
            sys.exit(f"client {mode}: {client_err.decode()}")
    s = json.loads((out / "summary.json").read_text())
    if run.returncode != 0 or not s["ok"]:
        sys.exit(f"run {mode} failed: {err.decode()}")
    cpu = s["stage_exits"]["record"]["cpu_s"]
    return {
        "mode": mode,
        "targets": s["targets_published"],
        "e2e_p50_us": s["latency_us"]["e2e"]["p50"],
        "e2e_p99_us": s["latency_us"]["e2e"]["p99"],
        "pipeline_p50_us": s["latency_us"]["pipeline"]["p50"],
        "pipeline_p99_us": s["latency_us"]["pipeline"]["p99"],
        "record_cpu_s": cpu["user"] + cpu["system"],
        "recorded_targets": s["recording"]["recorded"].get("targets", 0),
        "live_targets": (s["recording"].get("live") or {}).get("targets", 0),
        "lost": sum(s["recording"]["lost"].values()),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    if args.rounds < 1 or args.frames < 30:
        parser.error("--rounds >= 1 and --frames >= 30")
    binary = ROOT / "target/release/reachline"
    if not binary.is_file():
        sys.exit(f"no {binary}: cargo build --release --features live")
    work = ROOT / "target/live-load"
    work.mkdir(parents=True, exist_ok=True)
    path = pipeline(work)
    results = []
    for r in range(args.rounds):
        for mode in MODES:
            res = one(binary, path, work / "run", mode, args.frames, f"live-load-{os.getpid()}-{r}-{mode}")
            res["round"] = r
            results.append(res)
            print(f"round {r} {mode}: e2e p99 {res['e2e_p99_us']:.0f} us, pipeline p99 {res['pipeline_p99_us']:.0f} us",
                  file=sys.stderr)
    (work / "results.json").write_text(json.dumps(results, indent=1))
    med = lambda mode, key: statistics.median(x[key] for x in results if x["mode"] == mode)
    base = {k: med("none", k) for k in ["e2e_p99_us", "pipeline_p99_us"]}
    print(f"| client | e2e p50 | e2e p99 | pipeline p50 | pipeline p99 | p99 / no client (e2e, pipeline) | recorder CPU | targets recorded / published | lost |")
    print("|---|---|---|---|---|---|---|---|---|")
    for mode in MODES:
        rows = [x for x in results if x["mode"] == mode]
        print(f"| {mode} | {med(mode, 'e2e_p50_us') / 1e3:.2f} ms | {med(mode, 'e2e_p99_us') / 1e3:.2f} ms "
              f"| {med(mode, 'pipeline_p50_us'):.0f} us | {med(mode, 'pipeline_p99_us'):.0f} us "
              f"| {med(mode, 'e2e_p99_us') / base['e2e_p99_us']:.2f}, {med(mode, 'pipeline_p99_us') / base['pipeline_p99_us']:.2f} "
              f"| {med(mode, 'record_cpu_s'):.2f} s "
              f"| {sum(x['recorded_targets'] for x in rows)} / {sum(x['targets'] for x in rows)} | {sum(x['lost'] for x in rows)} |")
    print(f"\nmedians of {args.rounds} interleaved rounds of {args.frames} frames each")


if __name__ == "__main__":
    main()
