#!/usr/bin/env python3
"""Reference forward kinematics from Pinocchio, for checking our own URDF FK.

Usage:
    pinocchio_fk.py URDF [--package NAME=DIR ...] --samples N --seed S --out FILE.json

Builds a kinematics-only model with pinocchio.buildModelFromUrdf (no meshes are
loaded), draws N joint configurations uniformly within each movable joint's
URDF limits, and writes every URDF link's pose in the URDF root link's frame.

Sampling rules (per URDF joint, in Pinocchio's joint order):
  * revolute / prismatic: uniform in [lower, upper] from the URDF <limit>;
  * continuous (unbounded): uniform in [-pi, pi];
  * a joint with <mimic joint=J multiplier=m offset=o> is not sampled: its
    value is m * value(J) + o (URDF defaults m=1, o=0), so the sample is a
    configuration the real robot can reach;
  * floating / planar joints are rejected (not needed for arms).

Joint values are given by URDF joint name, as angles (rad) or positions (m),
so a consumer with its own joint ordering can use them. Pinocchio's q vector
is built from those values with pinocchio.integrate(model, neutral, v), which
also handles continuous joints (stored as cos/sin in q).

Output JSON:
  {"urdf": path, "root_link": name, "joints": [movable joint names],
   "mimic": {joint: {"joint": leader, "multiplier": m, "offset": o}},
   "samples": [{"q": {joint: value}, "links": {link: {"translation": [x,y,z],
                "rotation": [[r00,r01,r02],[r10,r11,r12],[r20,r21,r22]]}}}],
   ...metadata}
"rotation" is row-major: rotation[i][j] = R[i][j], with p_root = R p_link + t.

--package NAME=DIR is only used to check that every <collision> mesh URI
(package://NAME/...) resolves to an existing file; problems go to stderr.
Without any --package the check is skipped.

Example (from the repo root):
    python tools/python/pinocchio_fk.py \
        config/robots/example-robot-data/robots/panda_description/urdf/panda.urdf \
        --package example-robot-data=config/robots/example-robot-data \
        --samples 5 --seed 1 --zero-first --out /tmp/panda_fk.json

--zero-first makes sample 0 the all-zero configuration even where zero is
outside a joint's limits (panda_joint4 is limited to [-3.0718, -0.0698]).
"""

import argparse
import json
import math
import os
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin


def parse_urdf(path):
    """Read links, joints, limits and mimic tags straight from the URDF."""
    root = ET.parse(path).getroot()
    links = [l.get("name") for l in root.findall("link")]
    joints = {}
    children = set()
    for j in root.findall("joint"):
        name = j.get("name")
        lim = j.find("limit")
        mim = j.find("mimic")
        joints[name] = {
            "type": j.get("type"),
            "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
            # URDF spec: lower/upper default to 0 when absent.
            "lower": float(lim.get("lower", 0.0)) if lim is not None else None,
            "upper": float(lim.get("upper", 0.0)) if lim is not None else None,
            "mimic": None
            if mim is None
            else {
                "joint": mim.get("joint"),
                "multiplier": float(mim.get("multiplier", 1.0)),
                "offset": float(mim.get("offset", 0.0)),
            },
        }
        children.add(joints[name]["child"])
    roots = [l for l in links if l not in children]
    if len(roots) != 1:
        sys.exit(f"error: expected exactly one root link, found {roots}")
    meshes = []
    for link in root.findall("link"):
        for col in link.findall("collision"):
            for m in col.iter("mesh"):
                meshes.append((link.get("name"), m.get("filename")))
    return links, joints, roots[0], meshes


def check_meshes(meshes, packages, urdf_dir):
    bad = 0
    for link, uri in meshes:
        if uri.startswith("package://"):
            pkg, _, rel = uri[len("package://"):].partition("/")
            if pkg not in packages:
                print(f"warning: {link}: no --package for {uri}", file=sys.stderr)
                bad += 1
                continue
            path = os.path.join(packages[pkg], rel)
        elif uri.startswith("file://"):
            path = uri[len("file://"):]
        else:
            path = os.path.join(urdf_dir, uri)
        if not os.path.isfile(path):
            print(f"warning: {link}: {uri} -> {path} does not exist", file=sys.stderr)
            bad += 1
    print(f"collision meshes: {len(meshes)} referenced, {len(meshes) - bad} resolved",
          file=sys.stderr)


def se3_json(m):
    return {
        "translation": [float(x) for x in m.translation],
        "rotation": [[float(x) for x in row] for row in m.rotation],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("urdf")
    ap.add_argument("--package", action="append", default=[], metavar="NAME=DIR",
                    help="package:// root, only used to check collision mesh paths")
    ap.add_argument("--samples", type=int, required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--zero-first", action="store_true",
                    help="make sample 0 the all-zero configuration (mimic rules applied)")
    args = ap.parse_args()

    packages = {}
    for p in args.package:
        name, sep, d = p.partition("=")
        if not sep or not name or not d:
            sys.exit(f"error: --package wants NAME=DIR, got {p!r}")
        packages[name] = os.path.abspath(d)

    links, ujoints, root_link, meshes = parse_urdf(args.urdf)
    if packages:
        check_meshes(meshes, packages, os.path.dirname(os.path.abspath(args.urdf)))

    # mimic=False: every non-fixed URDF joint becomes its own Pinocchio joint;
    # mimic relations are applied below when the values are chosen.
    model = pin.buildModelFromUrdf(args.urdf)
    data = model.createData()

    # Movable joints, in Pinocchio's order (depth-first over the tree).
    movable = []
    for jid in range(1, model.njoints):
        name = model.names[jid]
        if name not in ujoints:
            sys.exit(f"error: Pinocchio joint {name!r} is not a URDF joint")
        uj = ujoints[name]
        if uj["type"] not in ("revolute", "continuous", "prismatic"):
            sys.exit(f"error: joint {name!r} of type {uj['type']!r} is not supported")
        if model.joints[jid].nv != 1:
            sys.exit(f"error: joint {name!r} has nv={model.joints[jid].nv}")
        movable.append((jid, name, uj))
    urdf_movable = {n for n, j in ujoints.items() if j["type"] != "fixed"}
    if urdf_movable != {n for _, n, _ in movable}:
        sys.exit("error: Pinocchio's joints differ from the URDF's movable joints")

    # One BODY frame per URDF link.
    body = {}
    for link in links:
        if not model.existFrame(link, pin.BODY):
            sys.exit(f"error: no BODY frame for link {link!r}")
        body[link] = model.getFrameId(link, pin.BODY)
    nbody = sum(1 for f in model.frames if f.type == pin.BODY)
    if nbody != len(links):
        sys.exit(f"error: {nbody} BODY frames for {len(links)} URDF links")
    root_fid = body[root_link]

    rng = np.random.default_rng(args.seed)
    neutral = pin.neutral(model)
    samples = []
    t0 = time.perf_counter()
    fk_time = 0.0
    max_root_dev = 0.0
    for s in range(args.samples):
        values = {}
        for _, name, uj in movable:
            if uj["mimic"] is not None:
                continue
            if args.zero_first and s == 0:
                values[name] = 0.0
            elif uj["type"] == "continuous" or uj["lower"] is None:
                values[name] = float(rng.uniform(-math.pi, math.pi))
            else:
                values[name] = float(rng.uniform(uj["lower"], uj["upper"]))
        # Mimic joints (followers may follow followers: iterate until stable).
        pending = [(n, uj["mimic"]) for _, n, uj in movable if uj["mimic"] is not None]
        while pending:
            rest = [(n, m) for n, m in pending if m["joint"] not in values]
            for n, m in pending:
                if m["joint"] in values:
                    values[n] = m["multiplier"] * values[m["joint"]] + m["offset"]
            if len(rest) == len(pending):
                sys.exit(f"error: unresolvable mimic joints {[n for n, _ in rest]}")
            pending = rest

        v = np.zeros(model.nv)
        for jid, name, _ in movable:
            v[model.joints[jid].idx_v] = values[name]
        q = pin.integrate(model, neutral, v)

        f0 = time.perf_counter()
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        fk_time += time.perf_counter() - f0

        # Express everything in the root link's frame (it is Pinocchio's
        # universe for a fixed-base URDF; check, and divide it out anyway).
        root_inv = data.oMf[root_fid].inverse()
        max_root_dev = max(max_root_dev,
                           float(np.abs(data.oMf[root_fid].homogeneous - np.eye(4)).max()))
        samples.append({
            "q": {name: values[name] for _, name, _ in movable},
            "links": {link: se3_json(root_inv * data.oMf[body[link]]) for link in links},
        })
    total = time.perf_counter() - t0

    out = {
        "urdf": args.urdf,
        "root_link": root_link,
        "joints": [name for _, name, _ in movable],
        "joint_types": {name: uj["type"] for _, name, uj in movable},
        "mimic": {name: uj["mimic"] for _, name, uj in movable if uj["mimic"]},
        "seed": args.seed,
        "generator": f"pinocchio {pin.__version__}, numpy {np.__version__} "
                     f"(default_rng, uniform per joint in Pinocchio joint order)",
        "samples": samples,
    }
    # Compact, one sample per line; floats are written with repr (round-trip exact).
    with open(args.out, "w") as f:
        f.write("{\n")
        for key, val in out.items():
            if key == "samples":
                continue
            f.write(f" {json.dumps(key)}: {json.dumps(val)},\n")
        f.write(' "samples": [\n')
        for i, smp in enumerate(out["samples"]):
            sep = "," if i + 1 < len(out["samples"]) else ""
            f.write(f"  {json.dumps(smp, separators=(',', ':'))}{sep}\n")
        f.write(" ]\n}\n")
    print(f"{args.out}: {len(samples)} samples, {len(links)} links, "
          f"{len(movable)} movable joints; root link {root_link!r} deviates from "
          f"Pinocchio's universe by at most {max_root_dev:.3g}; "
          f"sampling+FK {total:.3f} s (FK alone {fk_time:.3f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
