"""One planner interface (vgn.planners): the built-in planners and an installed plugin pass the
same tests, the registry finds plugins by entry point, and every record names its planner."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from conftest import REPO, SHARED, SHIPPED

from vgn.detection import Detector
from vgn.errors import ConfigError
from vgn.grasp import SCHEMA_PATH, Detections, detections_from_dict, detections_to_dict
from vgn.network import CheckpointError
from vgn.planners import GraspPlanner, Prediction, Scan, make_planner, planner_names, reload_plugins
from vgn.planners import registry as registry_module
from vgn.tsdf import fuse_grid
from vgn.volumes import NetworkVolumes

GIGA = SHARED / "reference" / "giga"


@pytest.fixture(scope="module")
def plugin_site(example_plugin_site) -> Path:
    """The example plugin installed with pip into a folder of its own (its entry point in
    its dist-info), as a user's ``pip install`` would (once for the session, conftest)."""
    return example_plugin_site


@pytest.fixture
def with_plugin(plugin_site, monkeypatch):
    """The plugin on sys.path and the registry reloaded; afterwards the registry without it."""
    monkeypatch.syspath_prepend(str(plugin_site))
    reload_plugins()
    yield plugin_site
    monkeypatch.undo()
    sys.modules.pop("vgn_example_planner", None)
    reload_plugins()


@pytest.fixture(scope="module")
def scan(blocks_scene) -> Scan:
    sim, depth, views, _ = blocks_scene  # a pile of 4 blocks (its sim left as it is)
    fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
    return Scan(fused, depth, sim.intrinsic, tuple(views))


def _planner(name: str) -> GraspPlanner:
    if name == "vgn":
        return make_planner("vgn", SHIPPED)
    if name.startswith("giga"):
        if not (GIGA / "giga_pile.pt").is_file():
            pytest.skip(f"GIGA's released checkpoints are not in {GIGA}")
        return make_planner("giga", GIGA / "giga_pile.pt", resolution=60 if name == "giga60" else 40)
    return make_planner(name)


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z.astype(np.float64)))


def _atol(pred: Prediction) -> float:
    return 1e-5 if pred.precision in (None, "fp32") else 3e-2  # bf16 autocast rounds the logits


def _expected_quality(planner: GraspPlanner, scan: Scan, shape: tuple[int, ...]) -> np.ndarray:
    """The quality volume as the network defines it, computed here on its own: the sigmoid of
    the quality head's logits (VGN: the functional forward of FACTS.md's architecture; GIGA:
    its quality decoder at the query grid's points, a sample of 2000 of them elsewhere NaN)."""
    import torch

    grid = torch.from_numpy(
        np.asarray(scan.fused.grid, np.float32).reshape(1, 1, *scan.fused.grid.shape[-3:])
    )
    net = getattr(planner, "net")  # noqa: B009 (both built-in volume planners keep theirs here)
    with torch.no_grad():
        if planner.name == "vgn":
            from test_network import reference_forward

            sd = {k: v.float() for k, v in net.state_dict().items()}
            logit = reference_forward(sd, grid, logits=True)[0]
            return _sigmoid(logit[0, 0].numpy())
        assert planner.name == "giga", planner.name
        n = shape[0]
        c = torch.arange(n, dtype=torch.float32) / n - 0.5  # GIGA's query points: voxel i at i / n - 0.5
        points = torch.stack(torch.meshgrid(c, c, c, indexing="ij"), -1).reshape(1, -1, 3)
        pick = torch.from_numpy(np.random.default_rng(0).choice(n**3, 2000, replace=False))
        planes = net.encode(grid[:, 0])
        p = points[:, pick]
        logit = net.decoder_qual(p, net.plane_features(p, planes))[0, :, 0].numpy()
        out = np.full(n**3, np.nan)
        out[pick.numpy()] = _sigmoid(logit)
        return out.reshape(shape)


def _check_grasp_qualities(det: Detections, pred: Prediction, params) -> None:
    """Each detected grasp's quality is what the planner predicted for it: with volumes, the
    post-processed quality (vgn.detection.process) at its voxel; with candidates, the
    candidate's own quality."""
    if pred.volumes is not None:
        from vgn.detection import process

        q = process(pred.volumes, params)
        for g in det:
            assert g.voxel_index is not None
            assert g.quality == pytest.approx(float(q[tuple(g.voxel_index)]), abs=1e-6)
            assert g.quality >= params.threshold or params.floor is not None
    else:
        assert pred.candidates is not None
        by_pose = {tuple(np.round(c.pose.translation, 9)): c.quality for c in pred.candidates}
        for g in det:
            assert g.quality == by_pose[tuple(np.round(g.pose.translation, 9))]


def _check_interface(planner: GraspPlanner, scan: Scan) -> None:
    """What every planner must do (vgn.planners.base)."""
    assert isinstance(planner, GraspPlanner)
    assert planner.name in planner_names()
    ident = planner.identity()
    assert ident["planner"] == planner.name
    json.dumps(ident)  # it goes into JSON records
    a = planner.predict(scan, rng=np.random.default_rng(3))
    b = planner.predict(scan, rng=np.random.default_rng(3))
    assert isinstance(a, Prediction)
    if a.volumes is not None:
        v, w = a.volumes, b.volumes
        assert isinstance(v, NetworkVolumes) and w is not None
        m = v.quality.shape[0]
        assert v.quality.shape == v.width.shape == (m, m, m) and v.rotation.shape == (4, m, m, m)
        want = _expected_quality(planner, scan, v.quality.shape)
        known = ~np.isnan(want)
        assert known.sum() >= 2000
        np.testing.assert_allclose(v.quality[known], want[known], atol=_atol(a))
        assert np.allclose(np.linalg.norm(v.rotation, axis=0), 1.0, atol=1e-4)
        assert np.isclose(v.scan_voxel_size, scan.fused.voxel_size)
        assert np.array_equal(v.quality, w.quality)  # the same scan gives the same prediction
    else:
        assert a.candidates is not None and b.candidates is not None
        assert [g.pose.translation.tolist() for g in a.candidates] == [
            g.pose.translation.tolist() for g in b.candidates
        ]
    det = Detector(planner).detect_scan(scan, rng=np.random.default_rng(3))
    assert len(det) > 0, f"{planner.name} found no grasp on a scene of 4 blocks"
    assert det.planner == ident
    for g in det:
        assert np.all((g.pose.translation >= 0) & (g.pose.translation <= scan.fused.size))
        assert 0.0 < g.width <= 0.09
    _check_grasp_qualities(det, a, Detector(planner).params)
    # the grasp file names the planner, validates, and reads back with it
    doc = json.loads(json.dumps(detections_to_dict(det)))
    jsonschema.validate(doc, json.loads(SCHEMA_PATH.read_text()))
    assert doc["planner"]["planner"] == planner.name
    back, _ = detections_from_dict(doc)
    assert back.planner == ident and len(back) == len(det)


@pytest.mark.parametrize("name", ["vgn", "giga", "giga60", "antipodal"])
def test_built_in_planners_pass_the_interface(name, scan):
    _check_interface(_planner(name), scan)


def test_the_example_plugin_passes_the_same_interface(with_plugin, scan):
    assert "top-down" in planner_names()
    planner = make_planner("top-down")
    _check_interface(planner, scan)
    assert type(planner).__module__ == "vgn_example_planner"
    # the shared collision check runs on its candidates (it did not test them itself)
    det = Detector(planner).detect_scan(scan, rng=np.random.default_rng(0))
    assert all(g.collision is None for g in det) and all(g.collision for g in det.rejected)


def test_a_plugin_shows_in_the_command_line_and_runs_the_benchmark(plugin_site, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin_site), os.environ.get("PYTHONPATH", "")])}
    vgn = [sys.executable, "-m", "vgn.cli"]
    listed = subprocess.run([*vgn, "planners"], env=env, capture_output=True, text=True, check=True).stdout
    assert "top-down" in listed and "vgn_example_planner:SPEC" in listed
    helptext = subprocess.run(
        [*vgn, "benchmark", "--help"], env=env, capture_output=True, text=True, check=True
    )
    assert "top-down" in helptext.stdout
    out = tmp_path / "run"
    subprocess.run(
        [*vgn, "benchmark", "--planner", "top-down", "--out", str(out), "--rounds", "2", "--objects-per-round", "4",
         "--seed", "1", "--no-progress"],
        env=env, check=True, capture_output=True, timeout=600,
    )  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert summary["planner"]["planner"] == "top-down" and summary["config"]["planner"] == "top-down"
    records = [json.loads(x) for x in (out / "attempts.jsonl").read_text().splitlines()]
    assert records and all(r["planner"]["planner"] == "top-down" for r in records)
    # without the plugin on the path the name is unknown, and the message lists the others
    bad = subprocess.run([*vgn, "benchmark", "--planner", "top-down", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode != 0 and "top-down" in bad.stderr and "vgn" in bad.stderr


def test_a_broken_plugin_is_left_out_with_a_warning(tmp_path, monkeypatch):
    dist = tmp_path / "broken_planner-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-planner\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[vgn_inspect.planners]\nbroken = no_such_module_here:SPEC\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        with pytest.warns(UserWarning, match="broken.*left out.*no_such_module_here"):
            names = reload_plugins()
        assert "broken" not in names and {"vgn", "giga", "antipodal"} <= set(names)
        assert any("no_such_module_here" in p for p in registry_module.plugin_problems())
        make_planner("antipodal")  # the built-in planners still work
    finally:
        monkeypatch.undo()
        reload_plugins()


def test_registry_errors_name_the_problem(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown planner 'gpd'.*'vgn'"):
        make_planner("gpd")
    with pytest.raises(ConfigError, match="needs a checkpoint"):
        make_planner("giga")
    with pytest.raises(ConfigError, match="takes no checkpoint"):
        make_planner("antipodal", SHIPPED)
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        registry_module.parse_planner_options(["resolution"])
    assert registry_module.parse_planner_options(["resolution=60", "name=x"]) == {
        "resolution": 60,
        "name": "x",
    }
    with pytest.raises(ConfigError, match="planner 'vgn'"):
        registry_module.PlannerChoice(planner="vgn", planner_options=("nonsense=1",)).make_planner()
    with pytest.raises(ConfigError, match="lower case"):
        registry_module.PlannerSpec("Bad Name", "", make_planner)
    if (GIGA / "giga_pile.pt").is_file():
        with pytest.raises(ConfigError, match="one of"):
            make_planner("giga", GIGA / "giga_pile.pt", resolution=50)
    # VGN's checkpoint is not GIGA's: the loader says which file and what it holds
    with pytest.raises(CheckpointError) as err:
        make_planner("giga", SHIPPED)
    assert str(err.value) == f"{SHIPPED}: this is a VGN checkpoint of this project, not GIGA's weights"


def test_giga_finer_grid_fuses_its_own_mask_and_keeps_the_settings_in_metres(scan):
    coarse, fine = _planner("giga"), _planner("giga60")
    vc = coarse.predict(scan, rng=np.random.default_rng(0)).volumes
    vf = fine.predict(scan, rng=np.random.default_rng(0)).volumes
    assert vc is not None and vf is not None
    assert vf.quality.shape == (60, 60, 60) and vf.mask_grid is not None and vf.mask_grid.shape[-1] == 60
    assert np.isclose(vf.voxel_size, 0.005) and np.isclose(vf.scale, 1.5)
    # without the depth images the 40³ mask is resampled
    no_depth = fine.predict(Scan(scan.fused), rng=np.random.default_rng(0)).volumes
    assert no_depth is not None and no_depth.mask_grid is None
    det = Detector(fine).detect_scan(scan, rng=np.random.default_rng(0))
    assert det.params["prediction_resolution"] == 60 and np.isclose(det.params["voxel_size"], 0.0075)
    # widths within the limits in metres, whatever the grid
    assert all(0.01 <= g.width <= 0.07 for g in det)


def _names_a_planner(node: ast.AST, names: set[str]) -> bool:
    """Whether ``node`` is a planner's name as a literal (or a tuple, list or set of them)."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str) and node.value in names
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return any(_names_a_planner(e, names) for e in node.elts)
    return False


def _name_branches(tree: ast.AST, names: set[str]) -> list[ast.AST]:
    """The places in ``tree`` that decide by a planner's name: a comparison with a planner's
    name (``== "giga"``, ``in ("vgn", ...)``), a comparison of anything called planner with
    any text, a conditional expression choosing a planner by name (``... else
    "vgn"``), and a match case on a planner's name."""
    hits: list[ast.AST] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            texts = [ast.unparse(x) for x in sides]
            about_planner = any("planner" in t for t in texts)
            with_text = any(isinstance(x, ast.Constant) and isinstance(x.value, str) for x in sides)
            if any(_names_a_planner(x, names) for x in sides) or (about_planner and with_text):
                hits.append(node)
        elif isinstance(node, ast.IfExp) and (
            _names_a_planner(node.body, names) or _names_a_planner(node.orelse, names)
        ):
            hits.append(node)
        elif isinstance(node, ast.match_case) and any(
            isinstance(x, ast.MatchValue) and _names_a_planner(x.value, names) for x in ast.walk(node.pattern)
        ):
            hits.append(node)
    return hits


def test_planners_do_not_branch_on_names():
    """The benchmark, the CLI and the app use only the interface (issue 31): no comparison of
    a planner's name anywhere in vgn/ or app/, and outside the planners' own modules
    (vgn/planners/, vgn/antipodal.py) no decision by a planner's name in any other form."""
    hits = subprocess.run(
        ["grep", "-rnE", "planner(_name)? *(==|!=)|(==|!=) *[a-z_.]*planner", "vgn", "app"],
        cwd=REPO, capture_output=True, text=True,
    )  # fmt: skip
    assert hits.stdout == "", hits.stdout
    names = set(planner_names())
    assert {"vgn", "giga", "antipodal"} <= names
    found = []
    for path in sorted([*(REPO / "vgn").rglob("*.py"), *(REPO / "app").rglob("*.py")]):
        rel = path.relative_to(REPO).as_posix()
        if rel.startswith("vgn/planners/") or rel == "vgn/antipodal.py":
            continue
        for node in _name_branches(ast.parse(path.read_text(), rel), names):
            found.append(f"{rel}:{getattr(node, 'lineno', '?')}: {ast.unparse(node)[:100]}")
    assert found == [], "\n".join(found)


def test_the_name_check_finds_each_way_of_branching():
    """The check above on the forms it looks for, and on what it leaves alone."""
    names = {"vgn", "giga", "antipodal"}
    branching = [
        "if planner == 'vgn': pass",
        "x = s.planner != 'giga'",
        "x = name in ('vgn', 'giga')",
        "x = self.planner.name == 'other'",
        "name = self.planner if spec.needs_checkpoint else 'vgn'",
        "match p:\n    case 'antipodal':\n        pass",
    ]
    for code in branching:
        assert len(_name_branches(ast.parse(code), names)) == 1, code
    for code in ("planner = 'vgn'", "f(planner='giga')", "x = {'giga': 1}.get(name)", "x = a == b"):
        assert _name_branches(ast.parse(code), names) == [], code


def test_empty_detections_have_no_planner():
    assert Detections().planner == {}


class _Broken:
    """A planner with bugs of the kinds a plugin may have."""

    name = "broken-test"

    def __init__(self, mode: str) -> None:
        self.mode = mode

    def identity(self) -> dict:
        return {}  # (leaves its name out: the records name it anyway)

    def predict(self, scan: Scan, *, rng: np.random.Generator, tta: int = 1) -> Prediction:
        if self.mode == "raises":
            raise RuntimeError("a bug in the plugin")
        from vgn.geometry import Transform
        from vgn.grasp import Grasp

        return Prediction(candidates=[Grasp(Transform(), 0.05, 2.0 if self.mode == "quality" else 0.5)])


@pytest.fixture
def broken_planner():
    spec = registry_module.register(
        registry_module.PlannerSpec(
            "broken-test", "a planner with bugs (tests)", lambda c, mode="raises": _Broken(mode)
        )
    )
    yield spec
    registry_module._BUILT_IN.pop(spec.name)


def test_a_planners_bad_output_is_refused_and_named(broken_planner, scan):
    with pytest.raises(ConfigError, match="broken-test.*quality outside"):
        Detector(make_planner("broken-test", mode="quality")).detect_scan(scan)
    det = Detector(make_planner("broken-test", mode="fine")).detect_scan(scan)
    assert det.planner == {"planner": "broken-test"}  # named though its identity left the name out


def test_a_failing_plugin_in_the_app_changes_nothing(broken_planner, good_ckpt):
    from app.session import AppError, Session

    s = Session(checkpoints=[good_ckpt], scene="pile", objects="blocks", n_objects=3, seed=2)
    try:
        s.new_scene(seed=2)
        before = [g.pose.translation.tolist() for g in s.detections]
        with pytest.raises(AppError, match="broken-test.*failed on this scan.*a bug in the plugin"):
            s.set_planner("broken-test")
        assert s.planner == "vgn" and [g.pose.translation.tolist() for g in s.detections] == before
        with pytest.raises(AppError, match="broken-test"):
            s.set_compare("broken-test")
        assert s.detection.compare_detector is None
    finally:
        s.close()


def test_giga_options_are_checked(scan):
    if not (GIGA / "giga_pile.pt").is_file():
        pytest.skip(f"GIGA's released checkpoints are not in {GIGA}")
    for bad in ("resolution=60.0", "resolution=true", 'occupancy="no"'):
        with pytest.raises(ConfigError, match="resolution|occupancy"):
            registry_module.PlannerChoice(
                planner="giga", checkpoint=str(GIGA / "giga_pile.pt"), planner_options=(bad,)
            ).make_planner()
    with pytest.raises(ConfigError, match="planner 'giga'.*nonsense"):
        registry_module.PlannerChoice(
            planner="giga", checkpoint=str(GIGA / "giga_pile.pt"), planner_options=("nonsense=1",)
        ).make_planner()
    fine = _planner("giga60")
    with pytest.raises(ConfigError, match="test-time augmentation"):
        fine.predict(scan, rng=np.random.default_rng(0), tta=4)
    vol = fine.predict(scan, rng=np.random.default_rng(0)).volumes
    assert vol is not None and vol.scan_index((59, 0, 30)) == (39, 0, 20)
