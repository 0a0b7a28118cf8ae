"""The FMUs that several test files share, built once per session (the fixture
``scene_fmus`` in conftest.py), and the loader of the example scripts that build them."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load_example(name: str) -> ModuleType:
    """The example script ``examples/<name>.py`` as a module (one instance per session)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def stress_scene_fmus(folder: Path) -> dict[str, Path]:
    """The stress harness's two scene FMUs ({"A": path, "B": path};
    examples/fmu_stress.py), built in ``folder`` when missing."""
    return load_example("fmu_stress").build_fmus(folder)
