"""Looking at a design from outside the library: the robot of a scenario file exported for
another program (:mod:`.export`: URDF, MJCF for MuJoCo's viewer) and the browser app of
``reorient explore`` (:mod:`.session`: the live template prediction, no GUI code;
:mod:`.app`: its Panel page).

A face-level layer like ``scenarios`` and ``cli``: it reads scenario files and runs
scenarios; nothing below it imports it (``tools/check_layers.py``).
"""
