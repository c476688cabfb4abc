"""Regenerate the ``blocks`` object set: primitive shapes of our own design.

Run from anywhere: ``python scenes/make_blocks.py``. Writes ``scenes/blocks/*.urdf`` (and
an OBJ for each mesh shape). Sizes are before the x1.67 scene scale of the blocks set.
"""

from pathlib import Path

import numpy as np
import trimesh

OUT = Path(__file__).resolve().parent / "blocks"

URDF = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="{mass}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry>{geom}</geometry><material name="c"><color rgba="{rgba}"/></material></visual>
    <collision><geometry>{geom}</geometry></collision>
  </link>
</robot>
"""


def extrude_convex(pts: np.ndarray, length: float) -> trimesh.Trimesh:
    """Extrude a convex counter-clockwise 2-D polygon along z, centred on z = 0."""
    n = len(pts)
    v = np.r_[np.c_[pts, np.full(n, -length / 2)], np.c_[pts, np.full(n, length / 2)]]
    faces = []
    for i in range(1, n - 1):
        faces.append([0, i + 1, i])  # bottom, facing -z
        faces.append([n, n + i, n + i + 1])  # top, facing +z
    for i in range(n):
        j = (i + 1) % n
        faces.append([i, j, n + j])
        faces.append([i, n + j, n + i])
    m = trimesh.Trimesh(v, np.array(faces), process=True)
    trimesh.repair.fix_normals(m)
    return m


def prism(side: float, length: float) -> trimesh.Trimesh:
    """An equilateral triangular prism along x, centred at its centroid."""
    h = side * np.sqrt(3) / 2
    tri = np.array([[-side / 2, -h / 3], [side / 2, -h / 3], [0.0, 2 * h / 3]])
    return extrude_convex(tri, length)


def segment(radius: float, height: float, thickness: float) -> trimesh.Trimesh:
    """A circular segment (a disc cut by a chord) of the given height, extruded."""
    a = np.arccos(1 - height / radius)
    t = np.linspace(-a, a, 24)
    pts = np.c_[radius * np.sin(t), radius * np.cos(t) - (radius - height)]
    m = extrude_convex(pts[::-1], thickness)
    return m.apply_translation(-m.center_mass)


def main() -> None:
    OUT.mkdir(exist_ok=True)
    shapes = {
        "block_cube": ('<box size="0.03 0.03 0.03"/>', 0.020, "0.85 0.3 0.25 1"),
        "block_bar": ('<box size="0.03 0.06 0.03"/>', 0.035, "0.25 0.55 0.85 1"),
        "block_slab": ('<box size="0.025 0.05 0.04"/>', 0.030, "0.9 0.7 0.2 1"),
        "block_cylinder": ('<cylinder radius="0.015" length="0.06"/>', 0.025, "0.3 0.75 0.35 1"),
        "block_disc": ('<cylinder radius="0.022" length="0.025"/>', 0.022, "0.6 0.35 0.75 1"),
    }
    meshes = {
        "block_prism": (prism(0.04, 0.03), 0.020, "0.95 0.5 0.15 1"),
        "block_segment": (segment(0.03, 0.02, 0.03), 0.014, "0.2 0.7 0.7 1"),
    }
    for name, (mesh, mass, rgba) in meshes.items():
        assert mesh.is_watertight, name
        mesh.export(OUT / f"{name}.obj")
        shapes[name] = (f'<mesh filename="{name}.obj"/>', mass, rgba)
    for name, (geom, mass, rgba) in shapes.items():
        (OUT / f"{name}.urdf").write_text(URDF.format(name=name, mass=mass, geom=geom, rgba=rgba))
    print(f"wrote {len(shapes)} blocks to {OUT}")


if __name__ == "__main__":
    main()
