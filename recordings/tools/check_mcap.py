#!/usr/bin/env python3
"""Independent check of an hmc-cosim recording with the reference `mcap` reader from PyPI.

Opens FILE.mcap with `mcap.reader`, validates every JSON message against its channel's JSON Schema
(`jsonschema`) and prints one JSON document on stdout:

    {"messages": N, "per_topic": {topic: count}, "invalid": K, "errors": [...], "metadata": {name: {...}},
     "truncated": bool, "last_log_time": ns, "first_log_time": ns, "last_by_topic": {topic: payload}}

`last_by_topic` holds the last payload of every `node/*/status` and `sim/status` topic (the published
counts the test compares with). With --allow-truncated a file without footer (killed recorder) is read
linearly up to its last complete record.

Usage: check_mcap.py FILE.mcap [--allow-truncated]
"""
import json
import sys

from mcap.reader import make_reader, NonSeekingReader
import jsonschema


def main(argv):
    path = argv[1]
    allow_truncated = "--allow-truncated" in argv[2:]
    out = {"messages": 0, "per_topic": {}, "invalid": 0, "errors": [], "metadata": {}, "truncated": False,
           "first_log_time": None, "last_log_time": None, "last_by_topic": {}}
    validators = {}

    def visit(schema, channel, message):
        out["messages"] += 1
        out["per_topic"][channel.topic] = out["per_topic"].get(channel.topic, 0) + 1
        if out["first_log_time"] is None:
            out["first_log_time"] = message.log_time
        out["last_log_time"] = message.log_time
        if channel.message_encoding != "json":
            out["invalid"] += 1
            out["errors"].append(f"{channel.topic}: message encoding {channel.message_encoding}")
            return
        try:
            doc = json.loads(message.data)
        except ValueError as e:
            out["invalid"] += 1
            out["errors"].append(f"{channel.topic}: not JSON: {e}")
            return
        if channel.topic.endswith("/status"):
            out["last_by_topic"][channel.topic] = doc
        if schema is None or schema.encoding != "jsonschema":
            return
        v = validators.get(schema.id)
        if v is None:
            s = json.loads(schema.data)
            v = jsonschema.validators.validator_for(s)(s)
            validators[schema.id] = v
        errs = list(v.iter_errors(doc))
        if errs:
            out["invalid"] += 1
            if len(out["errors"]) < 10:
                out["errors"].append(f"{channel.topic}: {errs[0].message}")

    with open(path, "rb") as f:
        try:
            reader = make_reader(f)
            for schema, channel, message in reader.iter_messages():
                visit(schema, channel, message)
            for m in reader.iter_metadata():
                out["metadata"][m.name] = dict(m.metadata)
        except Exception as e:  # noqa: BLE001 - any reader failure on a truncated file
            if not allow_truncated:
                raise
            out = {**out, "messages": 0, "per_topic": {}, "invalid": 0, "errors": [], "last_by_topic": {},
                   "first_log_time": None, "last_log_time": None}
            out["truncated"] = True
            f.seek(0)
            reader = NonSeekingReader(f, validate_crcs=True)
            try:
                # log_time_order=False: stream each message as read (ordering would buffer to the end).
                for schema, channel, message in reader.iter_messages(log_time_order=False):
                    visit(schema, channel, message)
            except Exception as e2:  # noqa: BLE001 - the end of a truncated file
                out["truncation"] = f"{type(e2).__name__}: {e2}"
            f.seek(0)
            try:
                for m in NonSeekingReader(f).iter_metadata():
                    out["metadata"][m.name] = dict(m.metadata)
            except Exception:  # noqa: BLE001
                pass
            out["first_error"] = f"{type(e).__name__}: {e}"
    json.dump(out, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
