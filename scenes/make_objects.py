"""Regenerate the ``everyday`` object sets: procedural household objects of our own.

    python scenes/make_objects.py

Writes ``scenes/everyday/{train,test}/*.urdf`` with one visual OBJ each. Kinds: boxes,
cans, bottles, bowls, mugs, tools (hammer / spatula shapes) and L-brackets. Convex
objects collide as one primitive or hull; concave ones (bowls, mugs, tools, brackets) are
decomposed by construction into convex primitives (one <collision> element per part), so
no decomposition tool is needed at run time. Every object has at least one side that
fits the 8 cm gripper (most under 6 cm). The split is by object (seeded): 51 train, 16 test.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

OUT = Path(__file__).resolve().parent / "everyday"
DENSITY = 400.0  # kg / m^3

HEADER = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="{mass:.4f}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="{name}.obj"/></geometry><material name="c"><color rgba="{rgba}"/></material></visual>
{collisions}
  </link>
</robot>
"""


def _rpy(R: np.ndarray) -> str:
    from scipy.spatial.transform import Rotation

    return " ".join(f"{a:.6f}" for a in Rotation.from_matrix(R).as_euler("xyz"))


class Part:
    """A convex collision primitive and its visual mesh (both in the object frame)."""

    def __init__(self, kind: str, size, T: np.ndarray | None = None) -> None:
        self.kind, self.size = kind, tuple(float(s) for s in size)
        self.T = np.eye(4) if T is None else T
        if kind == "box":
            m = trimesh.creation.box(extents=self.size)
        else:  # cylinder: (radius, length) along z
            m = trimesh.creation.cylinder(radius=self.size[0], height=self.size[1], sections=32)
        self.mesh = m.apply_transform(self.T)

    def urdf(self) -> str:
        xyz = " ".join(f"{v:.6f}" for v in self.T[:3, 3])
        if self.kind == "box":
            geom = '<box size="{:.5f} {:.5f} {:.5f}"/>'.format(*self.size)
        else:
            geom = f'<cylinder radius="{self.size[0]:.5f}" length="{self.size[1]:.5f}"/>'
        return f'    <collision><origin xyz="{xyz}" rpy="{_rpy(self.T[:3, :3])}"/><geometry>{geom}</geometry></collision>'


def T(xyz=(0, 0, 0), rz: float = 0.0, rx: float = 0.0) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler("zx", [rz, rx]).as_matrix()
    m[:3, 3] = xyz
    return m


def box(rng):
    a = rng.uniform(0.025, 0.055)
    b, c = rng.uniform(0.04, 0.09, 2)
    return [Part("box", (a, b, c))]


def can(rng):
    return [Part("cyl", (rng.uniform(0.02, 0.034), rng.uniform(0.06, 0.11)))]


def bottle(rng):
    r, h = rng.uniform(0.018, 0.03), rng.uniform(0.08, 0.12)
    rn, hn = rng.uniform(0.008, 0.012), rng.uniform(0.025, 0.04)
    return [Part("cyl", (r, h)), Part("cyl", (rn, hn), T((0, 0, h / 2 + hn / 2)))]


def ring(rng, r, h, t, n, z0=0.0):
    parts = []
    chord = 2 * r * np.tan(np.pi / n) + t
    for k in range(n):
        a = 2 * np.pi * k / n
        parts.append(Part("box", (t, chord, h), T((r * np.cos(a), r * np.sin(a), z0), rz=a)))
    return parts


def bowl(rng):
    r, h, t = rng.uniform(0.045, 0.06), rng.uniform(0.03, 0.045), 0.006
    parts = [Part("cyl", (r * 0.65, t), T((0, 0, -h / 2 + t / 2)))]
    n = 12
    chord = 2 * (r * 0.85) * np.tan(np.pi / n) + t
    for k in range(n):
        a = 2 * np.pi * k / n
        rr = 0.82 * r
        parts.append(
            Part(
                "box", (t, chord, h), T((rr * np.cos(a), rr * np.sin(a), 0.0), rz=a) @ T(rx=0.0) @ _tilt(0.35)
            )
        )
    return parts


def _tilt(angle):
    from scipy.spatial.transform import Rotation

    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler("y", -angle).as_matrix()
    return m


def mug(rng):
    r, h, t = rng.uniform(0.03, 0.04), rng.uniform(0.07, 0.1), 0.005
    parts = ring(rng, r, h, t, 12)
    parts.append(Part("cyl", (r, t), T((0, 0, -h / 2 + t / 2))))
    hw = rng.uniform(0.018, 0.025)
    parts.append(Part("box", (0.008, 0.012, h * 0.6), T((r + hw, 0, 0))))
    parts.append(Part("box", (hw, 0.012, 0.008), T((r + hw / 2, 0, h * 0.3))))
    parts.append(Part("box", (hw, 0.012, 0.008), T((r + hw / 2, 0, -h * 0.3))))
    return parts


def tool(rng):
    L, w = rng.uniform(0.12, 0.18), rng.uniform(0.018, 0.028)
    head = (rng.uniform(0.025, 0.04), rng.uniform(0.05, 0.08), rng.uniform(0.02, 0.035))
    return [
        Part("box", (w, L, w * 0.8)),
        Part("box", head, T((0, L / 2 + head[0] / 2 - 0.005, 0), rz=np.pi / 2)),
    ]


def bracket(rng):
    a, b, t, d = (
        rng.uniform(0.06, 0.1),
        rng.uniform(0.05, 0.08),
        rng.uniform(0.012, 0.02),
        rng.uniform(0.025, 0.045),
    )
    return [Part("box", (a, t, d), T((a / 2, t / 2, 0))), Part("box", (t, b, d), T((t / 2, b / 2 + t, 0)))]


KINDS = {"box": box, "can": can, "bottle": bottle, "bowl": bowl, "mug": mug, "tool": tool, "bracket": bracket}
COLOURS = [
    "0.85 0.3 0.25 1",
    "0.25 0.55 0.85 1",
    "0.9 0.7 0.2 1",
    "0.3 0.75 0.35 1",
    "0.6 0.35 0.75 1",
    "0.95 0.5 0.15 1",
    "0.2 0.7 0.7 1",
    "0.5 0.5 0.5 1",
]


def make(name: str, parts: list[Part], rgba: str, folder: Path) -> None:
    mesh = trimesh.util.concatenate([p.mesh for p in parts])
    c = mesh.bounds.mean(axis=0)  # centre the object on its bounding box
    for p in parts:
        p.T = T(-c) @ p.T
        p.mesh.apply_translation(-c)
    mesh.apply_translation(-c)
    volume = sum(p.mesh.volume for p in parts)
    mass = float(np.clip(DENSITY * volume, 0.02, 0.4))
    mesh.export(folder / f"{name}.obj")
    (folder / f"{name}.urdf").write_text(
        HEADER.format(name=name, mass=mass, rgba=rgba, collisions="\n".join(p.urdf() for p in parts))
    )


def main() -> None:
    rng = np.random.default_rng(2024)
    for split, per_kind in (("train", 7), ("test", 2)):
        folder = OUT / split
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.glob("*"):
            old.unlink()
        n = 0
        for kind, fn in KINDS.items():
            for i in range(per_kind if kind not in ("box", "can") else per_kind + 1):
                make(f"ev_{kind}_{split}_{i:02d}", fn(rng), COLOURS[n % len(COLOURS)], folder)
                n += 1
        print(f"{split}: {n} objects in {folder}")


if __name__ == "__main__":
    main()
