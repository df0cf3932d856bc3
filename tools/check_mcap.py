#!/usr/bin/env python3
"""Reads back every MCAP recording of a default run with the `mcap` package (an
implementation this project did not write) and checks it against the run's CSV logs.

    python tools/check_mcap.py OUT [--layout docs/foxglove/agv.json]

For each OUT/mcap/NAME.mcap (NAME.csv beside it holds the run at 100 Hz):
  * the topics, their schema names and encodings are those of TOPICS;
  * messages per topic against the run's ticks (the CSV has 5 rows per 20 Hz tick);
  * log times non-decreasing per topic, and equal to the CSV's times;
  * every topic the layout names is there;
  * /vehicle/state (the true pose) equals the CSV's x, y, theta after formatting to six
    decimals;
  * a metadata record `agv` with run, scenario, seed, settings and program.
Exits 1 naming the first failure of each recording, 0 when all hold.
"""
import argparse
import csv
import json
import re
import sys
from pathlib import Path

from mcap.reader import make_reader

# topic: (schema name, schema encoding, message encoding, count) with count a function of
# the run's ticks, or None for "at least one".
PROTO = ("protobuf", "protobuf")
JSON = ("jsonschema", "json")
TOPICS = {
    "/map": ("foxglove.Grid", *PROTO, lambda n: 1),
    "/planning/astar_path": ("foxglove.SceneUpdate", *PROTO, lambda n: 1),
    "/planning/smoothed_path": ("foxglove.SceneUpdate", *PROTO, lambda n: 1),
    "/planning/corridors": ("foxglove.SceneUpdate", *PROTO, lambda n: 1),
    "/planning/reference": ("foxglove.PosesInFrame", *PROTO, lambda n: 1),
    "/tf_static": ("foxglove.FrameTransform", *PROTO, lambda n: 1),
    "/vehicle/footprint": ("foxglove.SceneUpdate", *PROTO, lambda n: 1),
    "/obstacles": ("foxglove.SceneUpdate", *PROTO, None),
    "/tf": ("foxglove.FrameTransform", *PROTO, lambda n: n),
    "/vehicle/state": ("agv.VehicleState", *JSON, lambda n: 5 * n),
    "/vehicle/measured_pose": ("foxglove.PoseInFrame", *PROTO, lambda n: n),
    "/mpc/prediction": ("foxglove.PosesInFrame", *PROTO, lambda n: n),
    "/mpc/reference_window": ("foxglove.PosesInFrame", *PROTO, lambda n: n),
    "/mpc/solver": ("agv.Solver", *JSON, lambda n: n),
    "/control/command": ("agv.Command", *JSON, lambda n: n),
    "/control/wheels": ("agv.Wheels", *JSON, lambda n: n),
    "/reso/estimates": ("agv.ResoEstimates", *JSON, lambda n: n),
    "/reso/payload": ("agv.PayloadEstimate", *JSON, lambda n: n),
    "/tracking/errors": ("agv.TrackingErrors", *JSON, lambda n: n),
    "/supervisor/log": ("foxglove.Log", *PROTO, None),
}
META_KEYS = {"run", "scenario", "seed", "settings", "faults", "program"}


def layout_topics(path):
    """The topics a Foxglove layout names: 3D panel topics, plot paths, the log topic."""
    cfg = json.loads(Path(path).read_text())
    found = set()

    def walk(v, key=None):
        if isinstance(v, dict):
            for k, x in v.items():
                if k.startswith("/"):
                    found.add(k)
                walk(x, k)
        elif isinstance(v, list):
            for x in v:
                walk(x, key)
        elif isinstance(v, str) and key in ("value", "topicToRender", "topic"):
            m = re.match(r"^(/[A-Za-z0-9_/]+)", v)
            if m:
                found.add(m.group(1))

    walk(cfg["configById"])
    return found


def check(path, csv_path, wanted):
    rows = list(csv.DictReader(csv_path.open()))
    if not rows or len(rows) % 5:
        return f"{csv_path}: {len(rows)} rows, not 5 per tick"
    ticks = len(rows) // 5
    counts, last, state = {}, {}, []
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        for topic, (sname, senc, menc, _) in TOPICS.items():
            c = channels.get(topic)
            if c is None:
                return f"topic {topic} missing"
            s = summary.schemas[c.schema_id]
            if (s.name, s.encoding, c.message_encoding) != (sname, senc, menc):
                return f"{topic}: schema {s.name}/{s.encoding}, encoding {c.message_encoding}"
        extra = set(channels) - set(TOPICS)
        if extra:
            return f"topics not documented: {sorted(extra)}"
        missing = wanted - set(channels)
        if missing:
            return f"the layout's topics {sorted(missing)} missing"
        meta = [m for m in reader.iter_metadata() if m.name == "agv"]
        if not meta or not META_KEYS <= set(meta[0].metadata):
            return "metadata record `agv` missing or incomplete"
        for _, channel, msg in reader.iter_messages(log_time_order=False):
            t = channel.topic
            counts[t] = counts.get(t, 0) + 1
            if msg.log_time < last.get(t, 0):
                return f"{t}: log time {msg.log_time} after {last[t]}"
            last[t] = msg.log_time
            if t == "/vehicle/state":
                state.append((msg.log_time, json.loads(msg.data)))
    for topic, (_, _, _, n) in TOPICS.items():
        got = counts.get(topic, 0)
        if n is None:
            if got < 1:
                return f"{topic}: no message"
        elif got != n(ticks):
            return f"{topic}: {got} messages, expected {n(ticks)} for {ticks} ticks"
    for i, ((ns, s), r) in enumerate(zip(state, rows)):
        if f"{ns / 1e9:.3f}" != r["t"]:
            return f"/vehicle/state message {i}: time {ns} ns, CSV t = {r['t']}"
        for key, col in (("x_m", "x"), ("y_m", "y"), ("theta_rad", "theta")):
            if f"{s[key]:.6f}" != r[col]:
                return f"/vehicle/state message {i}: {key} {s[key]:.6f}, CSV {col} = {r[col]}"
    return None, ticks, sum(counts.values())


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path)
    p.add_argument("--layout", type=Path, default=Path(__file__).parent.parent / "docs/foxglove/agv.json")
    a = p.parse_args()
    wanted = layout_topics(a.layout)
    unknown = wanted - set(TOPICS)
    if unknown:
        print(f"{a.layout}: topics no recording has: {sorted(unknown)}")
        return 1
    files = sorted((a.out / "mcap").glob("*.mcap"))
    if not files:
        print(f"no recordings in {a.out / 'mcap'}")
        return 1
    bad = 0
    for path in files:
        r = check(path, a.out / f"{path.stem}.csv", wanted)
        if isinstance(r, str):
            bad += 1
            print(f"FAIL {path.name}: {r}")
        else:
            _, ticks, n = r
            kb = path.stat().st_size / 1024
            print(f"ok   {path.name}: {ticks} ticks, {n} messages on {len(TOPICS)} topics, {kb:.0f} KiB")
    print(f"{len(files) - bad}/{len(files)} recordings hold; layout topics: {len(wanted)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
