"""Study files: the load-case matrix of an operability study (``pipeline-fmu sweep``).

A study is a TOML file. Paths in it are relative to the study file. Units SI, angles in
degrees. Every problem raises :class:`StudyError` naming the file, the key, the value and
what was expected (the CLI prints it and exits with code 2)::

    [study]
    name = "scr_barge"                      # optional (default: the file's stem)
    description = "..."                     # optional
    scene = "../../models/scr_1000m_tuned.toml"   # the base scene (a tuned one, typically)

    [vessel]
    raos = "../data/barge_raos_headings.csv"  # RAO table per heading (pipeline_fmu.vessel)
    hangoff = [40.0, 10.0, 0.0]   # m, the line's hang-off point in vessel axes (x bow, y
                                  # port, z up) from the RAO phase origin
    heading = 0.0                 # deg, the vessel's bow from global +x (default 0)

    [sea]                         # optional: the irregular sea of every case
    gamma = 3.3                   # JONSWAP peak enhancement (default 3.3)
    components = 200              # wave components (default 200)

    [simulation]
    duration = 300.0              # s, simulated time of each case
    ramp = 20.0                   # s, smooth start of the vessel motion (default 20)
    window_start = 60.0           # s, key outputs over t >= window_start (default: ramp)
    time_step = 0.2               # s, optional: overrides the scene's [dynamics] time_step
    bodies = 100                  # optional: overrides the scene's [discretisation]

    [matrix]
    headings = [0, 30, 60]        # deg, wave headings relative to the vessel (the
                                  # direction the waves travel, from the bow to port)
    seeds = [1, 2]                # random seeds of the sea (default [0])
    current_scales = [1.0]        # factors on the scene's current profile (default [1])
    offsets = { mean = [0, 0], far = [50, 0] }   # vessel offsets [m, global x y] by name
                                                 # (default { mean = [0, 0] })
    [matrix.scatter]              # the sea states: Hs x Tp
    hs = [1.0, 2.0, 3.0]          # m
    tp = [6.0, 8.0, 10.0]         # s
    probability = [[...], ...]    # optional: one row per hs, one column per tp; cells
                                  # of probability 0 are not run
    [matrix.overrides.empty]      # optional named variants of the scene: dotted keys of
    "line.sections[0].contents_density" = 0.0   # the scene file, set to these values

    [limits]                      # optional: the allowed value of each key output
    top_tension_max = 2.6e6       # N   (upper limits: utilisation = value / limit)
    tension_min = 1.0e4           # N   (lower limits: utilisation = limit / value)

The matrix is the product of headings x sea states x offsets x current scales x
overrides x seeds, in that order (the case index counts through it). A case's sea is a
long-crested JONSWAP sea (Hs, Tp, gamma, components, seed) travelling at the case's
heading relative to the vessel; it replaces the scene's ``[waves]`` (the line and the
vessel see the same realisation). An offset moves the vessel, and with it the scene's top
end, by ``[dx, dy]``; the statics are solved for each case. The key outputs and their
senses are :data:`pipeline_fmu.sweep.case.OUTPUTS`.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import numbers
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ..errors import MISSING, type_name
from ..scene import SceneError, load_scene, scene_from_dict
from ..vessel import RaoTable, RaoTableError, read_rao_table
from .outputs import OUTPUTS, SENSES

PAYLOAD_FORMAT = 1
VIA = ("direct", "fmu")

ALLOWED: dict[str, tuple[str, ...]] = {
    "": ("study", "vessel", "sea", "simulation", "matrix", "limits"),
    "study": ("name", "description", "scene"),
    "vessel": ("raos", "hangoff", "heading"),
    "sea": ("gamma", "components"),
    "simulation": ("duration", "ramp", "window_start", "time_step", "bodies"),
    "matrix": ("headings", "seeds", "current_scales", "offsets", "scatter", "overrides"),
    "matrix.scatter": ("hs", "tp", "probability"),
    "limits": tuple(OUTPUTS),
}


class StudyError(ValueError):
    """A study file is wrong. ``str(err)`` is the user-facing message: file, key, value,
    what was expected."""

    def __init__(self, file: str | Path | None, key: str, value: object, expected: str):
        self.file = str(file) if file is not None else "<study>"
        self.key = key
        self.value = value
        self.expected = expected
        super().__init__(f"{self.file}: {key} = {value!r}: {expected}")


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


class _Reader:
    """One table of the study being read; every error names its full key."""

    def __init__(self, data: dict, path: str, file: str):
        self.data = data
        self.path = path
        self.file = file

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def fail(self, name: str, value: object, expected: str) -> NoReturn:
        raise StudyError(self.file, self.key(name), value, expected)

    def check_keys(self) -> None:
        allowed = ALLOWED[self.path]
        for name in self.data:
            if name not in allowed:
                close = difflib.get_close_matches(name, list(allowed), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else \
                    f"; allowed: {', '.join(allowed)}"
                self.fail(name, self.data[name], "unknown key" + hint)

    def get(self, name: str, default: object = MISSING) -> object:
        if name in self.data:
            return self.data[name]
        if default is MISSING:
            self.fail(name, MISSING, "missing required key")
        return default

    def table(self, name: str, required: bool = True) -> _Reader:
        value = self.get(name, MISSING if required else {})
        if not isinstance(value, dict):
            self.fail(name, value, f"expected a table, got {type_name(value)}")
        sub = _Reader(value, self.key(name), self.file)
        sub.check_keys()
        return sub

    def string(self, name: str, default: object = MISSING) -> str:
        value = self.get(name, default)
        if not isinstance(value, str):
            self.fail(name, value, f"expected a string, got {type_name(value)}")
        return value

    def number(self, name: str, default: object = MISSING, rule: str = "") -> float:
        value = self.get(name, default)
        return _number(self, name, value, rule)

    def integer(self, name: str, default: object = MISSING, minimum: int | None = None) -> int:
        value = self.get(name, default)
        if not isinstance(value, numbers.Integral) or isinstance(value, bool):
            self.fail(name, value, f"expected an integer, got {type_name(value)}")
        if minimum is not None and value < minimum:
            self.fail(name, value, f"must be at least {minimum}")
        return int(value)

    def numbers(self, name: str, default: object = MISSING, rule: str = "",
                integer: bool = False) -> list:
        value = self.get(name, default)
        if not isinstance(value, list) or not value:
            self.fail(name, value, "expected a non-empty array of "
                      + ("integers" if integer else "numbers"))
        out = []
        for i, v in enumerate(value):
            if integer:
                if not isinstance(v, numbers.Integral) or isinstance(v, bool) or v < 0:
                    self.fail(f"{name}[{i}]", v, "expected an integer >= 0")
                out.append(int(v))
            else:
                out.append(_number(self, f"{name}[{i}]", v, rule))
        for i, v in enumerate(out):
            if v in out[:i]:
                self.fail(f"{name}[{i}]", value[i], "given twice (each value of a matrix "
                          "axis must be different)")
        return out

    def path_to(self, name: str, base: Path) -> Path:
        text = self.string(name)
        path = (base / text) if not Path(text).is_absolute() else Path(text)
        if not path.is_file():
            self.fail(name, text, f"file not found (looked for {path})")
        return path


_RULES = {
    "": (lambda x: True, ""),
    "positive": (lambda x: x > 0.0, "must be positive (> 0)"),
    "non_negative": (lambda x: x >= 0.0, "must not be negative (>= 0)"),
}


def _number(r: _Reader, name: str, value: object, rule: str) -> float:
    if not _is_number(value):
        r.fail(name, value, f"expected a number, got {type_name(value)}")
    x = float(value)  # type: ignore[arg-type]
    if not math.isfinite(x):
        r.fail(name, value, "must be a finite number (not nan or inf)")
    test, phrase = _RULES[rule]
    if not test(x):
        r.fail(name, value, phrase)
    return x


# ----------------------------------------------------------------------------------------
# Scene overrides: dotted keys of the scene file
# ----------------------------------------------------------------------------------------

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def set_dotted(data: dict, dotted: str, value: object) -> None:
    """Set ``data[a][b][i][c] = value`` for ``dotted = "a.b[i].c"`` (the parent tables
    must exist; the last key may be new). ``KeyError``/``IndexError``/``ValueError`` with
    a message saying which part is wrong."""
    parts = dotted.split(".")
    node: Any = data
    for n, part in enumerate(parts):
        m = _PART.match(part)
        if not m:
            raise ValueError(f"{part!r} is not a key (keys are names, optionally with "
                             "[index], joined by dots)")
        name, index_text = m.group(1), m.group(2)
        indices = [int(i) for i in re.findall(r"\[(\d+)\]", index_text)]
        last = n == len(parts) - 1
        if not isinstance(node, dict):
            raise KeyError(f"{'.'.join(parts[:n])} is not a table")
        if last and not indices:
            node[name] = copy.deepcopy(value)
            return
        if name not in node:
            raise KeyError(f"the scene has no {'.'.join(parts[:n] + [name])}")
        node = node[name]
        for k, i in enumerate(indices):
            if not isinstance(node, list) or i >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise IndexError(f"{name}{''.join(f'[{j}]' for j in indices[:k + 1])} does "
                                 f"not exist ({name} has {size} entries)")
            if last and k == len(indices) - 1:
                node[i] = copy.deepcopy(value)
                return
            node = node[i]


# ----------------------------------------------------------------------------------------
# The study
# ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One load case: its place in the matrix (``index``), its inputs (``inputs``, the
    table's input columns) and the data a worker runs (``payload``). ``case_id`` is the
    content hash of the payload."""

    index: int
    case_id: str
    inputs: dict
    payload: dict


@dataclass
class Study:
    """A parsed, validated study file (see the module docstring)."""

    file: Path
    name: str
    description: str
    scene_file: Path
    scene_data: dict  # the base scene as tomllib parsed it
    raos: RaoTable
    hangoff: tuple[float, float, float]
    vessel_heading: float
    gamma: float
    components: int
    duration: float
    ramp: float
    window_start: float
    time_step: float
    bodies: int | None
    headings: list[float]
    sea_states: list[tuple[float, float, float]]  # (hs, tp, probability or nan)
    hs_values: list[float]
    tp_values: list[float]
    seeds: list[int]
    current_scales: list[float]
    offsets: dict[str, tuple[float, float]]
    overrides: dict[str, dict[str, object]]
    limits: dict[str, float]
    text: str = ""
    _cases: list[Case] | None = field(default=None, repr=False)

    # -- the matrix ---------------------------------------------------------------------
    @property
    def n_cases(self) -> int:
        return (len(self.headings) * len(self.sea_states) * len(self.offsets)
                * len(self.current_scales) * len(self.overrides) * len(self.seeds))

    def cases(self, via: str = "direct") -> list[Case]:
        """Every case of the matrix, in index order (see the module docstring)."""
        if via not in VIA:
            raise ValueError(f"via must be one of {VIA}, got {via!r}")
        out = []
        axes = itertools.product(self.headings, self.sea_states, self.offsets.items(),
                                 self.current_scales, self.overrides.items(), self.seeds)
        tables = {h: self.raos.only(h).to_data() for h in self.headings}
        for index, (heading, (hs, tp, prob), (oname, off), cscale, (vname, over),
                    seed) in enumerate(axes):
            scene = case_scene(self.scene_data, over, off, cscale, hs, tp, self.gamma,
                               self.components, seed, self.vessel_heading + heading)
            raos = dict(tables[heading])
            raos.pop("source", None)
            payload = {
                "format": PAYLOAD_FORMAT,
                "scene": scene,
                "vessel": {"raos": raos, "hangoff": list(self.hangoff),
                           "heading": self.vessel_heading},
                "simulation": {"duration": self.duration, "ramp": self.ramp,
                               "window_start": self.window_start,
                               "time_step": self.time_step, "bodies": self.bodies},
                "via": via,
            }
            inputs = {"index": index, "heading": heading, "hs": hs, "tp": tp,
                      "gamma": self.gamma, "seed": seed, "offset": oname,
                      "offset_x": off[0], "offset_y": off[1], "current_scale": cscale,
                      "override": vname, "probability": prob, "duration": self.duration,
                      "window_start": self.window_start, "via": via}
            cid = case_hash(payload)
            inputs["case_id"] = cid
            out.append(Case(index=index, case_id=cid, inputs=inputs, payload=payload))
        return out

    def summary(self) -> dict:
        """What a report needs to read the table back (JSON-able)."""
        return {"name": self.name, "description": self.description, "file": str(self.file),
                "scene": str(self.scene_file), "raos": self.raos.source,
                "headings": self.headings, "hs": self.hs_values, "tp": self.tp_values,
                "sea_states": [list(s) for s in self.sea_states], "seeds": self.seeds,
                "current_scales": self.current_scales,
                "offsets": {k: list(v) for k, v in self.offsets.items()},
                "overrides": list(self.overrides), "limits": self.limits,
                "duration": self.duration, "window_start": self.window_start,
                "ramp": self.ramp, "time_step": self.time_step, "n_cases": self.n_cases}


def case_hash(payload: dict) -> str:
    """Content hash of a case's inputs: sha256 of its canonical JSON (sorted keys, exact
    float reprs), first 16 hex digits."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def case_scene(base: dict, override: dict, offset: tuple[float, float], current_scale: float,
               hs: float, tp: float, gamma: float, components: int, seed: int,
               direction: float) -> dict:
    """The scene dict of one case: ``base`` with the ``override`` keys set, the top end
    moved by ``offset`` [m], the current profile scaled and the waves replaced by the
    case's JONSWAP sea travelling in global ``direction`` [deg]."""
    data = copy.deepcopy(base)
    for key, value in override.items():
        set_dotted(data, key, value)
    top = data.get("top")
    if isinstance(top, dict) and isinstance(top.get("position"), list) and (offset[0]
                                                                            or offset[1]):
        pos = list(top["position"])
        pos[0] = float(pos[0]) + offset[0]
        pos[1] = float(pos[1]) + offset[1]
        top["position"] = pos
    env = data.get("environment")
    if isinstance(env, dict) and isinstance(env.get("current"), list) and current_scale != 1.0:
        env["current"] = [dict(row, velocity=[current_scale * float(v)
                                              for v in row["velocity"]])
                          if isinstance(row, dict) and isinstance(row.get("velocity"), list)
                          else row for row in env["current"]]
    data["waves"] = {"type": "jonswap", "significant_height": hs, "peak_period": tp,
                     "gamma": gamma, "direction": float(direction),
                     "components": components, "seed": seed}
    return data


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (see the module docstring). Raises
    :class:`StudyError` for every problem of the study file itself and for a base scene
    or RAO table that cannot be read (naming that file)."""
    path = Path(path)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except FileNotFoundError:
        raise StudyError(file, "<file>", file, "file not found") from None
    except UnicodeDecodeError as exc:
        raise StudyError(file, "<file>", file, f"not valid UTF-8 text: {exc}") from None
    except OSError as exc:
        raise StudyError(file, "<file>", file, f"cannot read file: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(file, "<file>", file, f"not valid TOML: {exc}") from None
    base = path.resolve().parent
    root = _Reader(data, "", file)
    root.check_keys()
    head = root.table("study")
    scene_file = head.path_to("scene", base)
    try:
        scene = load_scene(scene_file)
        with open(scene_file, "rb") as fh:
            scene_data = tomllib.load(fh)
    except SceneError as exc:
        raise StudyError(file, "study.scene", head.data["scene"],
                         f"the scene does not load: {exc}") from None
    if scene.environment.medium != "water":
        head.fail("scene", head.data["scene"], "the scene must be in water (a sea needs it)")

    ves = root.table("vessel")
    try:
        raos = read_rao_table(ves.path_to("raos", base))
    except RaoTableError as exc:
        raise StudyError(file, "vessel.raos", ves.data["raos"], str(exc)) from None
    hangoff = ves.get("hangoff")
    if not isinstance(hangoff, list) or len(hangoff) != 3:
        ves.fail("hangoff", hangoff, "expected [x, y, z] in metres (vessel axes: x bow, "
                 "y port, z up, from the RAO phase origin)")
    hangoff = tuple(_number(ves, f"hangoff[{i}]", v, "") for i, v in enumerate(hangoff))
    vessel_heading = ves.number("heading", 0.0)

    sea = root.table("sea", required=False)
    gamma = sea.number("gamma", 3.3)
    if not 1.0 <= gamma <= 7.0:
        sea.fail("gamma", sea.data["gamma"], "must be in [1, 7] (the range of the "
                 "DNV-RP-C205 JONSWAP normalisation)")
    components = sea.integer("components", 200, minimum=1)

    sim = root.table("simulation")
    duration = sim.number("duration", rule="positive")
    ramp = sim.number("ramp", 20.0, "non_negative")
    window_start = sim.number("window_start", ramp, "non_negative")
    if window_start >= duration:
        sim.fail("window_start", window_start, f"must be before the end of the run "
                 f"(duration = {duration:g} s)")
    if ramp > duration:
        sim.fail("ramp", ramp, f"must not be longer than the run (duration = {duration:g} s)")
    time_step = sim.number("time_step", scene.dynamics.time_step, "positive")
    steps = round(duration / time_step)
    if steps < 1 or abs(steps * time_step - duration) > 1e-9 * duration:
        sim.fail("duration", duration, f"must be a whole number of time steps "
                 f"(time_step = {time_step:g} s)")
    bodies = sim.integer("bodies", None, minimum=1) if "bodies" in sim.data else None

    mat = root.table("matrix")
    headings = [float(np.mod(h, 360.0)) for h in mat.numbers("headings")]
    for i, h in enumerate(headings):
        if h in headings[:i]:
            mat.fail(f"headings[{i}]", mat.data["headings"][i], "the same heading as an "
                     "earlier one (modulo 360)")
        if raos.headings.size == 1 and h != raos.headings[0]:
            mat.fail(f"headings[{i}]", mat.data["headings"][i],
                     f"the RAO table {raos.source} has heading {raos.headings[0]:g} deg only")
    seeds = mat.numbers("seeds", [0], integer=True)
    current_scales = mat.numbers("current_scales", [1.0], "non_negative")
    if any(c != 1.0 for c in current_scales) and not scene.environment.current_depths:
        mat.fail("current_scales", mat.data["current_scales"], "the scene has no current "
                 "profile to scale ([[environment.current]])")
    offsets = _offsets(mat)
    sea_states, hs_values, tp_values = _scatter(mat.table("scatter"))
    overrides = _overrides(mat, scene_data, scene_file)
    limits = _limits(root.table("limits", required=False), scene)

    study = Study(file=path, name=head.string("name", path.stem),
                  description=head.string("description", ""), scene_file=scene_file,
                  scene_data=scene_data, raos=raos, hangoff=hangoff,
                  vessel_heading=vessel_heading, gamma=gamma, components=components,
                  duration=duration, ramp=ramp, window_start=window_start,
                  time_step=time_step, bodies=bodies, headings=headings,
                  sea_states=sea_states, hs_values=hs_values, tp_values=tp_values,
                  seeds=seeds, current_scales=current_scales, offsets=offsets,
                  overrides=overrides, limits=limits, text=text)
    _check_first_scene(study, file)
    return study


def _offsets(mat: _Reader) -> dict[str, tuple[float, float]]:
    value = mat.get("offsets", {"mean": [0.0, 0.0]})
    if not isinstance(value, dict) or not value:
        mat.fail("offsets", value, "expected a table of named offsets, e.g. { mean = [0, 0],"
                 " far = [50, 0] } (metres, global x and y)")
    out = {}
    for name, v in value.items():
        if not isinstance(v, list) or len(v) != 2:
            mat.fail(f"offsets.{name}", v, "expected [dx, dy] in metres (global frame)")
        xy = tuple(_number(mat, f"offsets.{name}[{i}]", c, "") for i, c in enumerate(v))
        if xy in out.values():
            mat.fail(f"offsets.{name}", v, "the same offset as an earlier one")
        out[name] = xy
    return out


def _scatter(sc: _Reader) -> tuple[list[tuple[float, float, float]], list[float], list[float]]:
    hs = sc.numbers("hs", rule="positive")
    tp = sc.numbers("tp", rule="positive")
    prob = sc.get("probability", None)
    if prob is None:
        return [(h, t, math.nan) for h in hs for t in tp], hs, tp
    if not isinstance(prob, list) or len(prob) != len(hs):
        sc.fail("probability", prob, f"expected {len(hs)} rows (one per hs value), each of "
                f"{len(tp)} numbers (one per tp value)")
    states = []
    for i, row in enumerate(prob):
        if not isinstance(row, list) or len(row) != len(tp):
            sc.fail(f"probability[{i}]", row, f"expected {len(tp)} numbers (one per tp value)")
        for j, p in enumerate(row):
            x = _number(sc, f"probability[{i}][{j}]", p, "non_negative")
            if x > 0.0:
                states.append((hs[i], tp[j], x))
    if not states:
        sc.fail("probability", prob, "every cell is 0: no sea state to run")
    return states, hs, tp


def _overrides(mat: _Reader, scene_data: dict, scene_file: Path) -> dict[str, dict]:
    value = mat.get("overrides", None)
    if value is None:
        return {"base": {}}
    if not isinstance(value, dict) or not value:
        mat.fail("overrides", value, "expected named tables of scene keys, e.g. "
                 "[matrix.overrides.empty] with \"line.sections[0].contents_density\" = 0.0")
    out = {}
    for name, keys in value.items():
        if not isinstance(keys, dict):
            mat.fail(f"overrides.{name}", keys, "expected a table of dotted scene keys and "
                     "their values")
        for key, v in keys.items():
            if isinstance(v, dict):
                mat.fail(f"overrides.{name}.{key}", v, "expected a value; write the dotted "
                         "key in quotes, e.g. \"top.tension\" = 1e6")
            data = copy.deepcopy(scene_data)
            try:
                set_dotted(data, key, v)
            except (KeyError, IndexError, ValueError) as exc:
                mat.fail(f"overrides.{name}.{key}", v, f"not a key of the scene "
                         f"{scene_file}: {exc.args[0]}")
        data = copy.deepcopy(scene_data)
        for key, v in keys.items():
            set_dotted(data, key, v)
        try:
            scene_from_dict(data, scene_file)
        except SceneError as exc:
            mat.fail(f"overrides.{name}", keys, f"gives a bad scene: {exc}")
        out[name] = dict(keys)
    return out


def _limits(lim: _Reader, scene) -> dict[str, float]:
    out = {}
    for key, value in lim.data.items():
        x = _number(lim, key, value, "")
        if SENSES[key] == "lower" and not x > 0.0:
            lim.fail(key, value, "a lower limit must be positive (utilisation = limit / "
                     "value); for 'no compression' give a small positive tension")
        if SENSES[key] == "upper" and not x > 0.0:
            lim.fail(key, value, "an upper limit must be positive (utilisation = value / "
                     "limit)")
        if key == "stroke_max" and scene.top.type != "tensioner":
            lim.fail(key, value, f"the scene's top end is {scene.top.type!r}, not a "
                     "tensioner: it has no stroke")
        out[key] = x
    return out


def _check_first_scene(study: Study, file: str) -> None:
    """The scene of every offset x current x variant combination validates (with the first
    heading and sea state: the sea does not change what a scene file may hold), so that a
    bad combination is an error now, not a failed case later."""
    h, (hs, tp, _), seed = study.headings[0], study.sea_states[0], study.seeds[0]
    for oname, off in study.offsets.items():
        for cscale in study.current_scales:
            for vname, over in study.overrides.items():
                data = case_scene(study.scene_data, over, off, cscale, hs, tp, study.gamma,
                                  study.components, seed, study.vessel_heading + h)
                try:
                    scene_from_dict(data, study.scene_file)
                except SceneError as exc:
                    raise StudyError(file, f"matrix.offsets.{oname}", list(off),
                                     f"with current scale {cscale:g} and variant {vname!r} "
                                     f"gives a bad scene: {exc}") from None
