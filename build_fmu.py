"""Build the FMI 2.0 co-simulation FMU of a scene.

    python build_fmu.py SCENE.toml -o FILE.fmu [--nodes all|every:K|0,10,20] [--name NAME]
                        [--bodies N] [--stop-time T] [--quiet]
                        [--tune MOTION.csv [--tolerance 1%]]

Writes FILE.fmu and FILE_OspModelDescription.xml. Exit codes: 0 built, 1 the build failed
(no FMU written), 2 bad input (scene file, arguments). Same as ``pipeline-fmu build``;
the logic is in :mod:`pipeline_fmu.fmu.build`, the arguments in
:func:`pipeline_fmu.cli.build_main`.

``--tune MOTION.csv`` first runs the tuner (``pipeline-fmu tune``) and builds the FMU from
the tuned scene, which is written next to the FMU as ``<scene stem>_tuned.toml``. The same
in two steps::

    pipeline-fmu tune x.toml --motion MOTION.csv -o x_tuned.toml && python build_fmu.py x_tuned.toml -o x.fmu
"""
from __future__ import annotations

import sys

from pipeline_fmu.cli import build_main

if __name__ == "__main__":
    sys.exit(build_main(prog="build_fmu.py"))
