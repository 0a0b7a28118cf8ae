"""The files an FMU bundles beside the package (its resources folder): the build
configuration (:data:`CONFIG_FILE`), the static equilibrium solved at build time
(:data:`STATICS_FILE`), and the identities derived from them: the FMU's GUID, the scene
digest that stamps its states, the digest of the bundled package's sources."""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import uuid
from pathlib import Path

import numpy as np

CONFIG_FILE = "pipeline_fmu_config.json"
STATICS_FILE = "pipeline_fmu_statics.npz"
CONFIG_FORMAT = 1
GUID_NAMESPACE = uuid.UUID("3f0c2b8e-5d1a-4c7e-9a43-6b2f1e0d9c57")


def read_config(resources: str | Path) -> dict:
    path = Path(resources) / CONFIG_FILE
    config = json.loads(path.read_text(encoding="utf-8"))
    if config.get("format") != CONFIG_FORMAT:
        raise ValueError(f"{path}: unsupported configuration format "
                         f"{config.get('format')!r} (expected {CONFIG_FORMAT})")
    return config


def config_text(config: dict) -> str:
    """The configuration file's text (what :func:`fmu_guid` hashes)."""
    return json.dumps(config, indent=1)


def fmu_guid(config_bytes: bytes, scene_bytes: bytes) -> str:
    """The FMU's GUID: a name-based UUID of its configuration file and its scene file (the
    configuration holds the package digest, the discretisation and the exported nodes),
    so that the same build inputs give the same GUID and any change gives another."""
    h = hashlib.sha256(config_bytes)
    h.update(b"\0")
    h.update(scene_bytes)
    return str(uuid.uuid5(GUID_NAMESPACE, h.hexdigest()))


def scene_digest(scene_bytes: bytes, bodies: int) -> bytes:
    """sha256 of the scene file and the number of bodies (the state's "scene hash")."""
    h = hashlib.sha256(scene_bytes)
    h.update(f"\0bodies={int(bodies)}".encode())
    return h.digest()


def statics_to_npz(result) -> bytes:
    """A :class:`~pipeline_fmu.results.StaticResult` as .npz bytes: every array field as an
    array, the other fields as JSON (lists of arrays are left out)."""
    arrays, meta = {}, {}
    for f in dataclasses.fields(result):
        value = getattr(result, f.name)
        if isinstance(value, np.ndarray):
            arrays[f.name] = value
        elif isinstance(value, list) and value and isinstance(value[0], np.ndarray):
            continue
        else:
            meta[f.name] = value
    buf = io.BytesIO()
    np.savez(buf, __meta__=np.array(json.dumps(meta, default=_json_default)), **arrays)
    return buf.getvalue()


def statics_from_npz(path: str | Path):
    """The :class:`~pipeline_fmu.results.StaticResult` saved by :func:`statics_to_npz`."""
    from ..results import StaticResult

    with np.load(path, allow_pickle=False) as data:
        fields = {k: np.array(data[k]) for k in data.files if k != "__meta__"}
        fields.update(json.loads(str(data["__meta__"])))
    known = {f.name for f in dataclasses.fields(StaticResult)}
    return StaticResult(**{k: v for k, v in fields.items() if k in known})


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot store {type(value).__name__} in JSON")


def package_digest(folder: str | Path) -> str:
    """sha256 over the relative paths and contents of the ``.py`` files of a package
    folder (``__pycache__`` excluded): identifies the code an FMU runs."""
    folder = Path(folder)
    h = hashlib.sha256()
    for path in sorted(folder.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        h.update(path.relative_to(folder).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()
