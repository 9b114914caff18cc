"""`mecanum run --mcap` read by an independent reader, the `mcap` package
(Foxglove's): every message of every topic, the numbers of the CSV, JSON
Schemas that describe the messages, and a file no larger than 1.5 times the
CSV for a 100 s run at the default record interval."""

import csv
import json
import pathlib
import subprocess

import pytest

mcap_reader = pytest.importorskip("mcap.reader", reason="the test venv installs mcap")

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_an_independent_reader_reads_every_message(cli, tmp_path):
    out = tmp_path / "run"
    done = subprocess.run(
        [str(cli), "run", str(ROOT / "scenarios" / "paper-nominal.toml"), "--controller", "fxafc-g",
         "--dt", "1e-3", "--mcap", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    csv_path = out / "nominal-fxafc-g.csv"
    mcap_path = out / "nominal-fxafc-g.mcap"
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 10001  # 100 s at the default 0.01 s

    ratio = mcap_path.stat().st_size / csv_path.stat().st_size
    print(f"MCAP {mcap_path.stat().st_size} B, CSV {csv_path.stat().st_size} B, ratio {ratio:.3f}")
    assert ratio <= 1.5

    with open(mcap_path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        summary = reader.get_summary()
        topics = {c.id: c.topic for c in summary.channels.values()}
        counts = summary.statistics.channel_message_counts
        assert len(topics) == 10
        assert all(counts[i] == len(rows) for i in topics), counts
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert metadata["mecanum"]["controller"] == "fxafc-g"
        seen = {topic: 0 for topic in topics.values()}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            body = json.loads(message.data)
            declared = json.loads(schema.data)
            assert sorted(body) == sorted(declared["required"]), (channel.topic, body)
            i = seen[channel.topic]
            seen[channel.topic] += 1
            row = rows[i]
            assert message.log_time == round(float(row["t"]) * 1e9)
            if channel.topic == "/mecanum/pose":
                assert [body["x"], body["y"], body["theta"]] == [float(row[k]) for k in ("x", "y", "theta")]
            elif channel.topic == "/mecanum/wheel_torque/applied":
                assert [body[f"wheel{w}"] for w in range(1, 5)] == [float(row[f"tau{w}"]) for w in range(1, 5)]
            elif channel.topic == "/mecanum/funnel":
                assert body["enforced"]["y"] == float(row["rho2"])
        assert all(n == len(rows) for n in seen.values()), seen
