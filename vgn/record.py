"""``vgn record``: a simulated scene's depth images written as a camera records them (an
observation file), with the scene file beside it, so that ``vgn detect`` and the app can be
tried, and tested, on recordings whose truth is known."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np

from vgn.camera import ViewProtocol, scan_view_count
from vgn.errors import ConfigError
from vgn.formats.bag_write import write_bag
from vgn.formats.folder import write_folder
from vgn.formats.nerfstudio import write_transforms
from vgn.observation import Observation, save_observation
from vgn.sim.noise import DEPTH_NOISES, DepthNoise, apply_depth_noise, noise_generator
from vgn.sim.scene import ClutterSim, SceneKind
from vgn.words import plural
from vgn.workspace import parse_workspace

__all__ = ["RecordConfig", "record_observation"]


@dataclass(frozen=True)
class RecordConfig:
    """Configuration of ``vgn record``.

    Attributes:
        out: the recording to write: an .npz file, a folder (transforms, folder, ros2), a
            .bag or an .mcap file, by ``layout``; the scene goes with it as a scene JSON file
            (OBS.scene.json beside an .npz, scene.json in a folder, NAME.bag.scene.json beside
            a bag or an .mcap).
        scene: ``pile`` or ``packed``.
        objects: object set name or folder of URDFs.
        n_objects: objects in the scene.
        seed: seed of the scene.
        views: depth images; left out, 6 on the benchmark's circle of views, and 1 for the
            side protocol (its only number).
        view_protocol: ``circle`` (the benchmark's circle of views) or ``side`` (GIGA's single
            side view: vgn.camera.side_view).
        depth_noise: noise on the rendered depth: ``none`` or ``dexnet`` (the Dex-Net model of
            GIGA's benchmark: vgn.sim.noise), drawn from a stream of the seed of its own, so the
            scene is the one recorded without.
        layout: how the recording is written: ``npz`` (the observation file), ``transforms``
            (a folder with a nerfstudio transforms.json and 16-bit PNGs), ``folder`` (16-bit
            PNGs, intrinsics.json, poses.json), ``bag`` (a ROS 1 .bag), ``ros2`` (a ROS 2 bag
            folder) or ``mcap`` (an .mcap file); the bags carry the poses on /tf through a
            camera mount.
        base: where the simulated workspace lies in the recording's base frame, X,Y,Z,YAW_DEG
            or a JSON 4x4 (as vgn detect --workspace reads it); the cameras are written in that
            frame, as a camera on a robot records them. Left out: the workspace frame.
    """

    out: str
    scene: SceneKind = "pile"
    objects: str = "blocks"
    n_objects: int = 5
    seed: int = 0
    views: int | None = None
    view_protocol: ViewProtocol = "circle"
    depth_noise: DepthNoise = "none"
    layout: Literal["npz", "transforms", "folder", "bag", "ros2", "mcap"] = "npz"
    base: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "views", scan_view_count(self.views, self.view_protocol))
        if self.depth_noise not in DEPTH_NOISES:
            raise ConfigError(f"unknown depth noise {self.depth_noise!r}: expected one of {DEPTH_NOISES}")
        if not 1 <= self.n_objects <= 20 or not 1 <= (self.views or 0) <= 12:
            raise ConfigError("n_objects must be 1 to 20 and views 1 to 12")


def write_recording(out: str | Path, obs: Observation, layout: str) -> None:
    """Write ``obs`` (its cameras in its base frame, ``obs.T_base_workspace``) in ``layout``.
    An existing bag, or a non-empty folder, is not written over (a ConfigError says so)."""
    out = Path(out)
    suffix = {"npz": ".npz", "bag": ".bag", "mcap": ".mcap"}.get(layout)
    if suffix is not None and out.suffix.lower() != suffix:
        raise ConfigError(f"{out}: a {layout} recording's name ends in {suffix}")
    if (
        layout in ("bag", "mcap", "ros2")
        and out.exists()
        or (layout in ("transforms", "folder") and out.is_dir() and any(out.iterdir()))
    ):
        raise ConfigError(f"{out} exists already: remove it or choose another --out")
    if layout == "npz":
        save_observation(out, obs)
    elif layout == "transforms":
        write_transforms(out, obs)
    elif layout == "folder":
        write_folder(out, obs)
    elif layout in ("bag", "ros2", "mcap"):
        write_bag(Path(out), obs, kind="ros1" if layout == "bag" else layout)  # type: ignore[arg-type]
    else:
        raise ConfigError(f"unknown layout {layout!r}: expected npz, transforms, folder, bag, ros2 or mcap")


def record_observation(cfg: RecordConfig, *, log=print) -> Observation:
    """``vgn record``: simulate a scene and write its depth images, whole, as a camera
    records them (an observation file), with the scene file beside it."""
    sim = ClutterSim(cfg.scene, cfg.objects)
    try:
        sim.reset(cfg.n_objects, np.random.default_rng(cfg.seed), seed=cfg.seed)
        assert cfg.views is not None  # resolved by the configuration
        depth, views = sim.scan(cfg.views, protocol=cfg.view_protocol, grid_resolution=None)
        depth = apply_depth_noise(depth, cfg.depth_noise, noise_generator(np.random.SeedSequence(cfg.seed)))
        how = "".join(
            [", one side view" if cfg.view_protocol == "side" else "",
             f", {cfg.depth_noise} depth noise" if cfg.depth_noise != "none" else ""]
        )  # fmt: skip
        obs = Observation(
            depth, sim.intrinsic, views, sim.size, f"simulated {cfg.scene} / {cfg.objects}{how}"
        )
        if cfg.base is not None:
            obs = replace(obs, T_base_workspace=parse_workspace(cfg.base))
        write_recording(cfg.out, obs, cfg.layout)
        # beside the recording: OBS.scene.json for an .npz, NAME.scene.json in a recording's
        # folder, NAME.bag.scene.json beside a bag (so that two layouts of a name do not share one)
        out = Path(cfg.out)
        if cfg.layout == "npz":
            scene_path = out.with_suffix(".scene.json")
        elif cfg.layout in ("transforms", "folder", "ros2"):
            scene_path = out / "scene.json"
        else:
            scene_path = out.with_name(out.name + ".scene.json")
        sim.save(scene_path)
        log(
            f"{cfg.out}: {plural(cfg.views, 'depth image')} of a {cfg.scene} of {sim.num_objects} objects "
            f"({cfg.objects}, seed {cfg.seed}{how}); the scene: {scene_path}"
        )
        return obs
    finally:
        sim.close()
