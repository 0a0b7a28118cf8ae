"""Linear systems with known behaviour, shared by the tests and the example studies.

:func:`taut_beam` is the tensioned beam of the transfer-matrix accuracy study
(tests/test_tmm.py) and of the stability map (examples/stability_map.py): the classic TMM
loses its digits on it as exp(L/lambda), lambda = sqrt(EI/T), and the Riccati TMM does not.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .chain import Configuration, newton_system, static_terms
from .line import build_line
from .scene import Scene, scene_from_dict
from .tmm import ChainSystem


def taut_beam(ratio: float, bodies: int, ends: tuple[str, str] = ("clamped", "clamped"),
              L: float = 100.0, T: float = 1e5, EA: float = 1e9) -> ChainSystem:
    """Straight horizontal beam in air along +x, stretched to tension T [N] by its end
    positions (uniform strain T/EA), EI = T (L/ratio)^2 so that L/lambda = ratio; L [m],
    EA [N]. Negligible weight (1 g/m); the right-hand side is a lateral load instead: 1 N/m
    in -z and a 10 N point force in +y at a quarter of the span (the straight stretched
    state is in equilibrium, so its own residual is round-off). ``ends``: the top and
    bottom end types (a clamped end's axis points into the beam)."""
    EI = T * (L / ratio) ** 2
    x_end = L * (1.0 + T / EA)
    data = {
        "scene": {"name": "taut_beam"},
        "environment": {"medium": "air", "gravity": 9.81},
        "line": {"sections": [{"length": L, "EA": EA, "EI": EI, "GJ": EI / 1.3,
                               "mass_per_length": 1e-3, "outer_diameter": 0.1}]},
        "top": {"type": ends[0], "position": [0.0, 0.0, 0.0]},
        "bottom": {"type": ends[1], "position": [x_end, 0.0, 0.0]},
        "discretisation": {"bodies": bodies},
    }
    if ends[0] == "clamped":
        data["top"]["axis"] = [1.0, 0.0, 0.0]
    if ends[1] == "clamped":
        data["bottom"]["axis"] = [-1.0, 0.0, 0.0]
    m = build_line(scene_from_dict(data))
    r = np.zeros((bodies + 1, 3))
    r[:, 0] = np.linspace(0.0, x_end, bodies + 1)
    cfg = Configuration(r, np.repeat(np.eye(3)[None], bodies + 1, axis=0))
    terms = static_terms(m, cfg)
    if np.max(np.abs(terms.g[:, 0] + T)) > 1e-9 * T:
        raise AssertionError("the beam does not carry the tension T")
    s = newton_system(m, terms, np.zeros(6), np.zeros(6), cfg=cfg)
    sn = np.zeros_like(s.sn)
    sn[:, 2] = -L / bodies
    sn[bodies // 4, 1] = 10.0
    return dataclasses.replace(s, rb=np.zeros_like(s.rb), sn=sn)


ROD_LENGTH, ROD_DIAMETER, ROD_MASS = 20.0, 0.2, 100.0  # m, m, kg/m
ROD_DRAG_TANGENTIAL = 0.008  # axial drag coefficient [-] (acts only when the rod moves)


def vertical_rod(z_top: float, bodies: int, partial_submergence: bool = True) -> Scene:
    """The waterline checks' rod: vertical, ROD_LENGTH long, pinned at its top z_top [m]
    (global, z up, z = 0 the still-water level), free at its bottom, in 100 m of water,
    straight statics start, dt 0.1 s. ``partial_submergence`` False: every body fully
    submerged wherever it is."""
    data = {
        "scene": {"name": "rod"},
        "environment": {"water_depth": 100.0, "partial_submergence": partial_submergence},
        "line": {"sections": [{"length": ROD_LENGTH, "outer_diameter": ROD_DIAMETER,
                               "EA": 1.0e9, "EI": 1.0e5, "GJ": 1.0e5,
                               "mass_per_length": ROD_MASS,
                               "drag_tangential": ROD_DRAG_TANGENTIAL}]},
        "top": {"type": "pinned", "position": [0.0, 0.0, z_top]},
        "bottom": {"type": "free", "position": [0.0, 0.0, z_top - ROD_LENGTH]},
        "discretisation": {"bodies": bodies},
        "statics": {"start": "straight"},
        "dynamics": {"time_step": 0.1},
    }
    return scene_from_dict(data)
