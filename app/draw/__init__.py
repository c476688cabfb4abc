"""Drawing components: each owns its scene handles (created once, updated in place, hidden or
removed as one), as viser's own ``ViserUrdf`` does. They draw what they are given and compute
nothing the library does not: the app's :class:`app.gui.GraspApp` hands them the session's state.

- :mod:`app.draw.cache`: which layers must be drawn again;
- :mod:`app.draw.hands`: the schematic hands of many grasps, as batched meshes;
- :mod:`app.draw.panda`: the Panda hand at one pose;
- :mod:`app.draw.quality`: the quality volume (points or a slice);
- :mod:`app.draw.contacts`: an attempt's recorded contacts;
- :mod:`app.draw.scene`: the table, the workspace, the simulated objects, the scan (cameras and
  the TSDF surface);
- :mod:`app.draw.motion`: a recorded motion on a timeline;
- :mod:`app.draw.plot`: the outcomes plot.
"""
