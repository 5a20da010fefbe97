#!/usr/bin/env python3
"""Check a reachline MCAP recording with the reference MCAP reader and Foxglove's own schemas.

Opens the file with the PyPI `mcap` package (the reader Foxglove maintains), counts messages per
channel, and decodes every message:

- foxglove.* channels (protobuf): the embedded FileDescriptorSet must describe the same message
  as Foxglove's published one (foxglove-schemas-protobuf), every message must decode with the
  standard MCAP protobuf decoder (mcap-protobuf-support, from the embedded schema) and with
  Foxglove's published class, to the same thing, and a RawImage's data must hold step * height
  bytes of a known encoding;
- JSON channels (jsonschema): every message must be a JSON object valid against the channel's
  embedded JSON Schema (reachline.* project messages).

Prints one JSON object (per-channel counts, schemas, chunk/message totals) on stdout; problems
go to stderr. Exit status: 0 if everything decoded, 1 on any failure, 2 if the file cannot be
read at all.

    python3 tools/python/check_mcap.py run.mcap
    python3 tools/python/check_mcap.py --allow-truncated crashed.mcap   # a recorder that crashed

Dependencies: tools/python/requirements-mcap.txt.
"""

import argparse
import importlib
import json
import struct
import sys

import jsonschema
from google.protobuf import descriptor_pb2
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Metadata as MetadataRecord
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

# RawImage encodings and their bytes per pixel (Foxglove's Image panel supports these).
BYTES_PER_PIXEL = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "8UC1": 1, "mono16": 2,
                   "16UC1": 2, "32FC1": 4}


def published_class(schema_name):
    """Foxglove's published message class for `foxglove.Name`, or None for an unknown name."""
    name = schema_name.removeprefix("foxglove.")
    try:
        module = importlib.import_module(f"foxglove_schemas_protobuf.{name}_pb2")
    except ImportError:
        return None
    return getattr(module, name, None)


def embedded_message(schema):
    """The DescriptorProto of the schema's message, from the embedded FileDescriptorSet."""
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    package, _, name = schema.name.rpartition(".")
    for file in files.file:
        if file.package == package:
            for message in file.message_type:
                if message.name == name:
                    return message
    return None


def fields(message_proto):
    return sorted((f.number, f.name, f.type, f.label, f.type_name) for f in message_proto.field)


class Checker:
    def __init__(self):
        self.failures = []
        self.validators = {}
        self.checked_schemas = {}

    def fail(self, channel, where, what):
        self.failures.append(f"{channel.topic} ({where}): {what}")

    def check_protobuf_schema(self, channel, schema):
        """The embedded descriptor must match Foxglove's published one, field for field."""
        if schema.id in self.checked_schemas:
            return self.checked_schemas[schema.id]
        cls = published_class(schema.name)
        ok = True
        if cls is None:
            self.fail(channel, "schema", f"{schema.name} is not a published Foxglove schema")
            ok = False
        else:
            embedded = embedded_message(schema)
            published = descriptor_pb2.DescriptorProto()
            cls.DESCRIPTOR.CopyToProto(published)
            if embedded is None:
                self.fail(channel, "schema", f"the FileDescriptorSet does not define {schema.name}")
                ok = False
            elif fields(embedded) != fields(published):
                self.fail(channel, "schema", f"{schema.name} differs from Foxglove's published definition")
                ok = False
        self.checked_schemas[schema.id] = ok
        return ok

    def check_protobuf(self, channel, schema, message, decoded):
        where = f"log time {message.log_time}"
        cls = published_class(schema.name)
        if cls is None:
            return
        try:
            published = cls.FromString(message.data)
        except Exception as e:  # noqa: BLE001 - any decode failure is a finding
            self.fail(channel, where, f"does not decode as Foxglove's {schema.name}: {e}")
            return
        if decoded.SerializeToString(deterministic=True) != published.SerializeToString(deterministic=True):
            self.fail(channel, where, "the embedded schema and Foxglove's decode it differently")
        if published.SerializeToString(deterministic=True) != message.data:
            self.fail(channel, where, "re-encoding the decoded message does not reproduce its bytes")
        if schema.name == "foxglove.RawImage":
            bpp = BYTES_PER_PIXEL.get(published.encoding)
            if bpp is None:
                self.fail(channel, where, f"unknown image encoding {published.encoding!r}")
            elif published.step < published.width * bpp:
                self.fail(channel, where, f"step {published.step} < width {published.width} * {bpp}")
            elif len(published.data) != published.step * published.height:
                self.fail(channel, where, f"{len(published.data)} B of data, step * height is "
                                          f"{published.step * published.height}")

    def check_json(self, channel, schema, message):
        where = f"log time {message.log_time}"
        if schema.id not in self.validators:
            try:
                document = json.loads(schema.data)
                jsonschema.Draft202012Validator.check_schema(document)
                self.validators[schema.id] = jsonschema.Draft202012Validator(document)
            except Exception as e:  # noqa: BLE001
                self.fail(channel, "schema", f"{schema.name} is not a valid JSON Schema: {e}")
                self.validators[schema.id] = None
        validator = self.validators[schema.id]
        try:
            value = json.loads(message.data)
        except ValueError as e:
            self.fail(channel, where, f"not JSON: {e}")
            return
        if validator is not None:
            for error in validator.iter_errors(value):
                self.fail(channel, where, f"{'/'.join(map(str, error.absolute_path)) or '(root)'}: {error.message}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", help="the .mcap file")
    parser.add_argument("--allow-truncated", action="store_true",
                        help="accept a file without summary/footer (read what is complete)")
    args = parser.parse_args()

    checker = Checker()
    counts, schemas, total, truncated = {}, {}, 0, False
    protobuf = DecoderFactory()
    decoders = {}
    try:
        with open(args.file, "rb") as f:
            # A linear read (no index needed), in file order, so a cut-off file yields every
            # message before the cut; CRCs are checked.
            reader = NonSeekingReader(f, validate_crcs=True, decoder_factories=[protobuf])
            stream = reader.iter_messages(log_time_order=False)
            while True:
                try:
                    schema, channel, message = next(stream)
                except StopIteration:
                    break
                except EndOfFile:
                    truncated = True
                    break
                total += 1
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if schema is None:
                    checker.failures.append(f"{channel.topic}: no schema")
                    continue
                schemas[channel.topic] = {"schema": schema.name, "schema_encoding": schema.encoding,
                                          "message_encoding": channel.message_encoding}
                if schema.encoding == "protobuf" and channel.message_encoding == "protobuf":
                    if not checker.check_protobuf_schema(channel, schema):
                        continue
                    if schema.id not in decoders:
                        decoders[schema.id] = protobuf.decoder_for(channel.message_encoding, schema)
                    try:
                        decoded = decoders[schema.id](message.data)
                    except Exception as e:  # noqa: BLE001
                        checker.fail(channel, f"log time {message.log_time}", f"mcap-protobuf decode failed: {e}")
                        continue
                    checker.check_protobuf(channel, schema, message, decoded)
                elif schema.encoding == "jsonschema" and channel.message_encoding == "json":
                    checker.check_json(channel, schema, message)
                else:
                    checker.fail(channel, "schema", f"unchecked encoding {schema.encoding}/{channel.message_encoding}")
        if truncated and not args.allow_truncated:
            checker.failures.append("the file ends before its footer (truncated); pass --allow-truncated to accept")
        metadata = {}
        with open(args.file, "rb") as f:
            try:
                for record in StreamReader(f).records:
                    if isinstance(record, MetadataRecord):
                        metadata[record.name] = sorted(record.metadata)
            except EndOfFile:
                pass
        summary = None
        if not truncated:
            with open(args.file, "rb") as f:
                summary = make_reader(f).get_summary()
            if summary is None:
                checker.failures.append("the file has no summary section")
    except (OSError, McapError, struct.error, ValueError) as e:
        # Not an MCAP file (bad magic, shorter than the magic) or not readable at all.
        print(f"check_mcap: cannot read {args.file}: {type(e).__name__}: {e}", file=sys.stderr)
        return 2

    report = {
        "file": args.file,
        "messages": total,
        "channels": dict(sorted(counts.items())),
        "schemas": dict(sorted(schemas.items())),
        "metadata_keys": metadata,
        "chunks": len(summary.chunk_indexes) if summary else None,
        "truncated": truncated,
        "failures": len(checker.failures),
    }
    if summary is not None and summary.statistics is not None:
        stats = summary.statistics
        by_id = {c.id: c.topic for c in summary.channels.values()}
        expected = {by_id[cid]: n for cid, n in stats.channel_message_counts.items()}
        for topic, n in expected.items():
            if counts.get(topic, 0) != n:
                checker.failures.append(f"{topic}: read {counts.get(topic, 0)} messages, statistics say {n}")
        report["failures"] = len(checker.failures)
    print(json.dumps(report, indent=2))
    for failure in checker.failures[:50]:
        print(f"FAIL {failure}", file=sys.stderr)
    if len(checker.failures) > 50:
        print(f"... and {len(checker.failures) - 50} more", file=sys.stderr)
    return 1 if checker.failures else 0


if __name__ == "__main__":
    sys.exit(main())
