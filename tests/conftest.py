"""Session-wide test configuration.

The session ends as any Python process does: the FMU libraries loaded by the FMU tests
(fmpy, libcosim) are freed by their hosts and must not crash the interpreter's teardown
(tests/test_fmu_stress.py counts such crashes; README "The FMU's binary").
"""
from __future__ import annotations

import os
import tempfile

import pytest
from hypothesis import settings

# Hypothesis: the "ci" profile unless HYPOTHESIS_PROFILE names another. derandomize=True
# derives the examples from each test's name, so every machine and every run tries the same
# ones; database=None keeps no examples; deadline=None because a shared or slower CPU must not
# turn a slow example into a failure (the tests bound their own work). "explore" draws fresh
# random examples for a local hunt (HYPOTHESIS_PROFILE=explore). Hypothesis's own caches
# (constants, unicode tables) go to the temporary directory, not into the tree as
# .hypothesis/, unless HYPOTHESIS_STORAGE_DIRECTORY says where.
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY",
                      os.path.join(tempfile.gettempdir(), "pipeline_fmu-hypothesis"))
settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          print_blob=True)
settings.register_profile("explore", derandomize=False, database=None, deadline=None,
                          print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def scene_fmus(tmp_path_factory):
    """The stress harness's two scene FMUs, built once per session for the FMU host and
    stress tests (tests/test_fmu_hosts.py, tests/test_fmu_stress.py)."""
    from fmu_builds import stress_scene_fmus

    return stress_scene_fmus(tmp_path_factory.getbasetemp() / "stress_fmus")
