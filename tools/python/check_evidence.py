#!/usr/bin/env python3
"""Validate a run's evidence.json against its published JSON Schema.

    python tools/python/check_evidence.py RUN_DIR_OR_EVIDENCE_JSON [--schema FILE]

Exit 0 and print `ok` when it validates; exit 1 naming every violation otherwise.
The schema defaults to crates/report/schemas/evidence.schema.json of this checkout.
"""
import argparse
import json
import pathlib
import sys

import jsonschema

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("evidence", type=pathlib.Path)
    ap.add_argument("--schema", type=pathlib.Path, default=ROOT / "crates/report/schemas/evidence.schema.json")
    args = ap.parse_args()
    path = args.evidence / "evidence.json" if args.evidence.is_dir() else args.evidence
    schema = json.loads(args.schema.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(json.loads(path.read_text())), key=str)
    for e in errors:
        print(f"{path}: {'/'.join(map(str, e.absolute_path)) or '(root)'}: {e.message}", file=sys.stderr)
    if errors:
        return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
