#!/usr/bin/env python3
"""What does splitting the pipeline across two hosts cost? The default graph on one host against
`pipelines/two_hosts.toml` (detect | backproject) with both hosts on this machine, in interleaved
rounds; the hop into backproject is the one that crosses (docs/two_hosts.md quotes the table).

    cargo build --release --features link
    python3 tools/python/two_hosts_latency.py --rounds 3 --frames 300

Standard library only. Writes the table to stdout and every run's numbers to
target/two-hosts-latency/results.json.
"""

import argparse
import json
import pathlib
import shutil
import socket
import statistics
import subprocess
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def split_pipeline(dir):
    """pipelines/two_hosts.toml with absolute config paths and both hosts on free ports."""
    text = (ROOT / "pipelines/two_hosts.toml").read_text()
    for shipped in ["tcp/127.0.0.1:7447", "tcp/127.0.0.1:7448"]:
        assert shipped in text, shipped
        text = text.replace(shipped, f"tcp/127.0.0.1:{free_port()}")
    text = text.replace('"../config', f'"{ROOT}/config')
    path = dir / "two_hosts.toml"
    path.write_text(text)
    return path


def run(binary, args, out, log):
    """Starts `reachline run ARGS --out OUT --quiet`, its stderr to LOG."""
    return subprocess.Popen([str(binary), "run", "--quiet", "--out", str(out), *args],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=open(log, "w"))


def finish(p, out, limit=300):
    if p.wait(timeout=limit) != 0:
        raise SystemExit(f"{out}: exit {p.returncode}; see {out}.log")
    return json.loads((out / "summary.json").read_text())


def numbers(s):
    lat = s["latency_us"]
    pick = lambda p: {"n": p["n"], "p50": p["p50"], "p99": p["p99"]}
    return {
        "e2e": pick(lat["e2e"]),
        "pipeline": pick(lat["pipeline"]),
        "into_backproject": pick(lat["hops"]["backproject"]),
        "frames_processed": s["frames_processed"],
        "targets_published": s["targets_published"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--binary", default=str(ROOT / "target/release/reachline"))
    a = ap.parse_args()
    work = ROOT / "target/two-hosts-latency"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    results = {"one host": [], "two hosts": []}
    for r in range(a.rounds):
        out = work / f"one-{r}"
        p = run(a.binary, ["--frames", str(a.frames), "--instance", f"hosts-lat-one-{r}", str(ROOT / "pipelines/default.toml")],
                out, f"{out}.log")
        results["one host"].append(numbers(finish(p, out)))
        dir = work / f"split-{r}"
        dir.mkdir()
        path = split_pipeline(dir)
        arm_out, cam_out = dir / "arm", dir / "camera"
        instance = f"hosts-lat-{r}"
        arm = run(a.binary, ["--host", "arm", "--instance", instance, str(path)], arm_out, f"{arm_out}.log")
        time.sleep(0.5)
        cam = run(a.binary, ["--host", "camera", "--frames", str(a.frames), "--instance", instance, str(path)],
                  cam_out, f"{cam_out}.log")
        finish(cam, cam_out)
        s = finish(arm, arm_out)
        row = numbers(s)
        row["clock_offset_ns"] = s["host"]["clock_offset_ns"]
        row["clock_round_trip_ns"] = s["host"]["clock_round_trip_ns"]
        results["two hosts"].append(row)
    (work / "results.json").write_text(json.dumps(results, indent=1) + "\n")

    med = lambda rows, k, q: statistics.median(r[k][q] for r in rows)
    print(f"{a.rounds} interleaved rounds of {a.frames} frames, medians; latencies in us\n")
    print("| run | e2e p50 | e2e p99 | pipeline p50 | pipeline p99 | into backproject p50 | p99 | targets | frames processed |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, rows in results.items():
        cells = [f"{med(rows, k, q):.0f}" for k in ["e2e", "pipeline", "into_backproject"] for q in ["p50", "p99"]]
        targets = statistics.median(r["targets_published"] for r in rows)
        frames = statistics.median(r["frames_processed"] for r in rows)
        print(f"| {name} | {' | '.join(cells)} | {targets:.0f} | {frames:.0f} |")
    two = results["two hosts"]
    print("\nclock offsets measured (ns, round trip):",
          ", ".join(f"{r['clock_offset_ns']} ({r['clock_round_trip_ns']})" for r in two))


if __name__ == "__main__":
    main()
