"""The plan's MCAP file decodes with the standard Python readers (`mcap`, `mcap-protobuf-support`).

The file comes from `$FUNNELGEN_MCAP_SAMPLE` if set, else from the `funnel plan` command of a
built `funnel` binary (the one `tests/python/funnel_binary.py` finds: `$FUNNEL_BIN`, else the
newest build under `target/`); without either the test fails. A sample file for the first way
is written by

    cargo test -p funnel-rrt -- --ignored write_sample_mcap

(to `funnelgen-sample.mcap` in the system's temporary folder, or to `$FUNNELGEN_MCAP_SAMPLE`).
"""

import json
import os
import shlex
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from funnel_binary import funnel_binary

ROOT = Path(__file__).resolve().parents[2]

SCENE_TOPICS = ["/scene/obstacles", "/plan/reference", "/plan/funnel", "/plan/runs"]
STATS_TOPIC = "/plan/stats"
FRAME = "world"

# Arguments of `funnel plan` before `--mcap <file>`: a scene and a generator from the repository;
# `$FUNNELGEN_PLAN_ARGS` (split like a shell) overrides them.
PLAN_ARGS = ["examples/scenes/reach_avoid.json", "-g", "tests/fixtures/bicycle.json", "--seed", "1", "--check-trials", "20"]


def metadata(entity):
    return {kv.key: kv.value for kv in entity.metadata}


def check_mcap(path):
    """Decodes every message of the MCAP file at `path` and checks what the exporter promises.

    Returns a summary dict (topic -> message count, plus the stats message) for further checks.
    """
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None, "the file has a summary section"
        channels = {c.topic: c for c in summary.channels.values()}
        topics = set(channels)
        required = {"/scene/obstacles", "/plan/reference", "/plan/funnel", STATS_TOPIC}
        assert required <= topics <= required | {"/plan/runs"}, topics
        for topic, c in channels.items():
            schema = summary.schemas[c.schema_id]
            if topic == STATS_TOPIC:
                assert (schema.name, schema.encoding, c.message_encoding) == (
                    "funnelgen.PlanStats",
                    "jsonschema",
                    "json",
                )
                json.loads(schema.data)  # the schema itself is JSON
            else:
                assert (schema.name, schema.encoding, c.message_encoding) == (
                    "foxglove.SceneUpdate",
                    "protobuf",
                    "protobuf",
                )

        # The JSON topic: read raw and parse.
        stats = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=[STATS_TOPIC])]
        assert len(stats) == 1
        stats = stats[0]
        for key in ("system", "duration", "segments", "sections", "generators", "seed", "planning_ms",
                    "nodes", "collision_checks", "iterations", "duration_before_shortcut", "planner"):
            assert key in stats, key
        assert isinstance(stats["generators"], list)

        # The protobuf topics: every message decodes.
        decoded = {}
        for schema, channel, message, msg in reader.iter_decoded_messages(
            topics=[t for t in SCENE_TOPICS if t in topics]
        ):
            assert type(msg).DESCRIPTOR.full_name == "foxglove.SceneUpdate"
            decoded.setdefault(channel.topic, []).append((message.log_time, msg))
            for e in msg.entities:
                assert e.frame_id == FRAME
                assert e.id
                stamp = e.timestamp.seconds * 1_000_000_000 + e.timestamp.nanos
                assert stamp == message.log_time, (channel.topic, e.id)

    counts = {t: len(v) for t, v in decoded.items()}
    total = sum(counts.values()) + 1
    assert total == sum(summary.statistics.channel_message_counts.values()), "every message decoded"

    # Obstacles: the static scene first, then windowed obstacles added and deleted.
    obstacles = decoded["/scene/obstacles"]
    first_time, first = obstacles[0]
    assert first_time == 0
    ids = [e.id for e in first.entities]
    assert "goal" in ids
    assert len(ids) == len(set(ids))
    added = {}
    for t, msg in obstacles[1:]:
        for e in msg.entities:
            assert e.id.startswith("obstacle/")
            assert "time_window" in metadata(e)
            added[e.id] = t
        for d in msg.deletions:
            assert d.id in added and t > added[d.id], "deleted after it was added"
    for _, msg in obstacles:
        for e in msg.entities:
            kind = metadata(e).get("kind")
            if kind == "box":
                assert len(e.cubes) == 1 and all(v > 0 for v in (e.cubes[0].size.x, e.cubes[0].size.y))
            elif kind == "disc":
                assert len(e.cylinders) == 1 and e.cylinders[0].size.x > 0
            elif kind == "polygon":
                assert len(e.triangles) == 1 and len(e.triangles[0].points) % 3 == 0

    # The reference: one line strip at 0.
    (t, ref), = decoded["/plan/reference"]
    assert t == 0 and ref.entities[0].id == "reference"
    assert sum(len(line.points) for line in ref.entities[0].lines) >= 2

    # The funnel: one message per cross-section, in time order, each replacing entity `funnel`.
    funnel = decoded["/plan/funnel"]
    assert len(funnel) == stats["sections"]
    times = [t for t, _ in funnel]
    assert times == sorted(times)
    for _, msg in funnel:
        (e,) = msg.entities
        assert e.id == "funnel"
        ellipse, marker = e.spheres
        assert ellipse.size.x > 0 and ellipse.size.y > 0 and ellipse.size.z > 0
        assert ellipse.size.x >= ellipse.size.y, "x is the major axis"
        q = ellipse.pose.orientation
        assert q.x == 0 and q.y == 0 and abs(q.z * q.z + q.w * q.w - 1) < 1e-9, "a turn about z"
        assert marker.size.x > 0

    if "/plan/runs" in decoded:
        (t, runs), = decoded["/plan/runs"]
        assert t == 0 and all(e.id.startswith("run/") for e in runs.entities)

    return {"counts": counts, "stats": stats}


def sample_file(tmp_path):
    """The MCAP file to check, or a skip saying why there is none."""
    env = os.environ.get("FUNNELGEN_MCAP_SAMPLE")
    if env:
        if not Path(env).is_file():
            pytest.fail(f"FUNNELGEN_MCAP_SAMPLE={env} names no file")
        return Path(env)
    exe = funnel_binary()
    if exe is None:
        pytest.fail("no `funnel` binary under target/ (ci, release, debug) nor in FUNNEL_BIN: build it (scripts/test.sh does) or set FUNNELGEN_MCAP_SAMPLE")
    args = shlex.split(os.environ["FUNNELGEN_PLAN_ARGS"]) if "FUNNELGEN_PLAN_ARGS" in os.environ else PLAN_ARGS
    out = tmp_path / "plan.mcap"
    run = subprocess.run(
        [str(exe), "plan", *args, "--mcap", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert run.returncode == 0, f"`funnel plan` failed:\n{run.stderr[-2000:]}"
    return out


def test_mcap_decodes_with_the_standard_readers(tmp_path):
    result = check_mcap(sample_file(tmp_path))
    assert result["counts"]["/plan/funnel"] == result["stats"]["sections"]
    if "FUNNELGEN_MCAP_SAMPLE" not in os.environ:
        # The plan of PLAN_ARGS, with its closed-loop runs.
        assert result["counts"]["/plan/runs"] == 1


def test_a_3d_forest_decodes_with_its_entity_kinds(tmp_path):
    """`funnel show SCENE --mcap` of the quadrotor's 3D forest: one SceneUpdate at 0 on the
    obstacles topic, decoded by the standard readers, every obstacle as its primitive (poles as
    cylinders, the wall's boxes as cubes, the floating spheres as spheres), and the workspace's
    twelve edges."""
    exe = funnel_binary()
    if exe is None:
        pytest.fail("no `funnel` binary: set FUNNEL_BIN or build one (cargo build --profile ci)")
    scene_path = ROOT / "examples" / "scenes" / "robots" / "quadrotor_forest3d.json"
    out = tmp_path / "forest.mcap"
    subprocess.run([str(exe), "show", str(scene_path), "--mcap", str(out)], check=True, capture_output=True)
    scene = json.loads(scene_path.read_text())
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        messages = list(reader.iter_decoded_messages(topics=["/scene/obstacles"]))
    assert len(messages) == 1
    _, channel, message, msg = messages[0]
    assert type(msg).DESCRIPTOR.full_name == "foxglove.SceneUpdate" and message.log_time == 0
    kinds = {}
    for e in msg.entities:
        assert e.frame_id == FRAME
        kinds.setdefault(metadata(e).get("kind"), []).append(e)
    want = {"cylinder": 0, "box": 0, "sphere": 0}
    for o in scene["obstacles"]:
        (k,) = o.keys()
        want[k] += 1
    assert len(kinds["cylinder"]) == want["cylinder"] >= 100
    # The goal is a box too (its metadata also says role = goal).
    assert len(kinds["box"]) == want["box"] + 1
    assert len(kinds["sphere"]) == want["sphere"]
    for e in kinds["cylinder"]:
        (c,) = e.cylinders
        assert c.size.z == pytest.approx(scene["workspace"][5] - scene["workspace"][2])
    for e in kinds["sphere"]:
        (s,) = e.spheres
        assert s.size.x == s.size.y == s.size.z > 0
    (ws,) = kinds["workspace"]
    assert len(ws.lines[0].points) == 24


def test_a_3d_plan_decodes_with_the_vehicle_and_the_funnel(tmp_path):
    """`funnel show PLAN --mcap` of the committed quadrotor plan through its forest
    (tests/fixtures/robots/quadrotor_forest3d_plan.json, written by a Rust test: see
    tests/fixtures/README.md): the forest's obstacles as primitives, the reference as one line,
    the funnel as a tube of spheres at 0 and one cross-section per sample, and the vehicle at
    every sample, its times increasing."""
    exe = funnel_binary()
    if exe is None:
        pytest.fail("no `funnel` binary: set FUNNEL_BIN or build one (cargo build --profile ci)")
    plan_path = ROOT / "tests" / "fixtures" / "robots" / "quadrotor_forest3d_plan.json"
    plan = json.loads(plan_path.read_text())
    segments = plan["segments"]
    # Every sample once: a joint between two segments counts as the later one's first.
    samples = sum(len(s["states"]) for s in segments) - (len(segments) - 1)
    out = tmp_path / "plan.mcap"
    subprocess.run([str(exe), "show", str(plan_path), "--mcap", str(out)], check=True, capture_output=True)
    decoded = {}
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages():
            assert type(msg).DESCRIPTOR.full_name == "foxglove.SceneUpdate"
            decoded.setdefault(channel.topic, []).append((message.log_time, msg))
    assert set(decoded) == {"/scene/obstacles", "/plan/reference", "/plan/funnel", "/plan/vehicle"}

    (t, obstacles), = decoded["/scene/obstacles"]
    kinds = {}
    for e in obstacles.entities:
        assert e.frame_id == FRAME
        kinds.setdefault(metadata(e).get("kind"), []).append(e)
    assert len(kinds["cylinder"]) == sum("cylinder" in o for o in plan["scene"]["obstacles"]) >= 100

    (t, reference), = decoded["/plan/reference"]
    (line,) = reference.entities
    assert t == 0 and metadata(line)["kind"] == "reference" and len(line.lines[0].points) == samples

    funnel = decoded["/plan/funnel"]
    t, tube = funnel[0]
    (tube,) = tube.entities
    assert t == 0 and tube.id == "funnel/tube" and 2 <= len(tube.spheres) == int(metadata(tube)["sections"])
    sections = [msg.entities[0] for _, msg in funnel[1:]]
    assert len(sections) == samples
    assert all(e.id == "funnel" and len(e.spheres) == 1 and e.spheres[0].size.x > 0 for e in sections)

    vehicle = decoded["/plan/vehicle"]
    assert len(vehicle) == samples
    times = [t for t, _ in vehicle]
    assert times == sorted(times) and len(set(times)) == samples
    for _, msg in vehicle:
        (e,) = msg.entities
        assert e.id == "vehicle" and metadata(e)["kind"] == "vehicle" and len(e.cubes) == 1
