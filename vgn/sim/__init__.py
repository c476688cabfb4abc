"""The PyBullet backend. PyBullet is imported here first, with its build banner silenced
(:mod:`vgn.sim.quiet`)."""

from vgn.sim.quiet import c_output_silenced

with c_output_silenced():
    import pybullet  # noqa: F401
