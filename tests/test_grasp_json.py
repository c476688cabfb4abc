import json

import jsonschema
import numpy as np
import pytest

from vgn.geometry import Rotation, Transform
from vgn.grasp import (
    SCHEMA_PATH,
    Detections,
    Grasp,
    GraspFileError,
    detections_to_dict,
    export_grasps,
    load_grasps,
)


def sample() -> Detections:
    g = [
        Grasp(
            Transform(Rotation.from_euler("xyz", [np.pi, 0.1, 0.2]), [0.1, 0.12, 0.08]),
            0.04,
            0.97,
            (13, 16, 11),
        ),
        Grasp(Transform(Rotation.identity(), [0.2, 0.1, 0.1]), 0.02, 0.91, None),
    ]
    return Detections(
        g, {"integration": 12.0, "network": 20.5, "postprocess": 3.1}, {"threshold": 0.9, "sigma": 1.0}
    )


def test_round_trip_and_schema(tmp_path):
    p = tmp_path / "g.json"
    doc = export_grasps(p, sample(), checkpoint_sha256="a" * 64, scene={"seed": 3})
    schema = json.loads(SCHEMA_PATH.read_text())
    jsonschema.validate(json.loads(p.read_text()), schema)
    assert doc["units"]["position"] == "m" and doc["frame"] == "workspace"
    det, rest = load_grasps(p)
    assert rest["checkpoint_sha256"] == "a" * 64 and rest["scene"] == {"seed": 3}
    for a, b in zip(det, sample()):
        np.testing.assert_allclose(a.pose.as_matrix(), b.pose.as_matrix(), atol=1e-12)
        assert a.width == b.width and a.quality == b.quality and a.voxel_index == b.voxel_index
    assert det.timings_ms["network"] == 20.5


def mutate(path, fn):
    doc = detections_to_dict(sample())
    fn(doc)
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize(
    "fn,field",
    [
        (lambda d: d.pop("grasps"), "grasps"),
        (lambda d: d["grasps"][1].pop("width"), r"grasps\[1\].width"),
        (lambda d: d["grasps"][0].__setitem__("position", [0, 1]), r"grasps\[0\].position"),
        (
            lambda d: d["grasps"][0].__setitem__("orientation_xyzw", [0, 0, 0, 3]),
            r"grasps\[0\].orientation_xyzw",
        ),
        (lambda d: d["grasps"][0].__setitem__("quality", 1.5), r"grasps\[0\].quality"),
        (lambda d: d["grasps"][0].__setitem__("width", "wide"), r"grasps\[0\].width"),
        (lambda d: d.__setitem__("format", "other"), "format"),
        (lambda d: d["timings_ms"].pop("network"), "timings_ms.network"),
        (lambda d: d.__setitem__("frame", "camera"), "frame"),
    ],
)
def test_malformed_files_name_the_field(tmp_path, fn, field):
    p = tmp_path / "bad.json"
    mutate(p, fn)
    with pytest.raises(GraspFileError, match=field):
        load_grasps(p)


def test_not_json_and_missing(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{oops")
    with pytest.raises(GraspFileError, match="not valid JSON"):
        load_grasps(p)
    with pytest.raises(GraspFileError, match="not found"):
        load_grasps(tmp_path / "none.json")


def test_export_is_atomic(tmp_path):
    p = tmp_path / "g.json"
    export_grasps(p, sample())
    before = p.read_text()

    class Boom(Detections):
        @property
        def grasps(self):
            raise RuntimeError("boom")

        @grasps.setter
        def grasps(self, v):
            pass

    with pytest.raises(RuntimeError):
        export_grasps(p, Boom())
    assert p.read_text() == before and not list(tmp_path.glob("*.tmp"))


def test_match_grasps_pairs_the_same_spots():
    from vgn.geometry import Rotation, Transform
    from vgn.grasp import Detections, Grasp, match_grasps

    def det(points):
        return Detections([Grasp(Transform(Rotation.identity(), p), 0.04, 0.9) for p in points])

    a = det([[0.10, 0.10, 0.10], [0.20, 0.20, 0.10], [0.05, 0.25, 0.10]])
    b = det([[0.205, 0.20, 0.10], [0.101, 0.10, 0.10], [0.15, 0.15, 0.2]])
    pairs, only_a, only_b = match_grasps(a, b, radius=0.015)
    assert pairs == [(0, 1), (1, 0)] and only_a == [2] and only_b == [2]
    # one partner each: two grasps of a at one spot of b pair once
    pairs, only_a, only_b = match_grasps(det([[0.1, 0.1, 0.1], [0.101, 0.1, 0.1]]), det([[0.1, 0.1, 0.1]]))
    assert pairs == [(0, 0)] and only_a == [1] and only_b == []
    assert match_grasps(det([]), b) == ([], [], [0, 1, 2])


def test_the_file_names_the_software_that_wrote_it():
    """Issue 42: the grasp JSON says which version of vgn-inspect wrote it (in the schema too)."""
    from importlib.metadata import version

    doc = detections_to_dict(sample())
    assert doc["software"] == {"name": "vgn-inspect", "version": version("vgn_inspect")}
    schema = json.loads(SCHEMA_PATH.read_text())
    assert "software" in schema["properties"]
    jsonschema.validate(doc, schema)
    doc["software"] = {"name": "vgn-inspect"}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, schema)
