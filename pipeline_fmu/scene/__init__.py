"""Scene files: the one input a user writes.

A scene is a TOML file (``models/*.toml``). Units are SI throughout. The global frame
has z up and z = 0 at mean water level; the seabed is the plane z = -water_depth.
Node 0 is the top (vessel) end, node N the bottom end.

``load_scene(path)`` parses and validates a file into the frozen dataclasses of
:mod:`~pipeline_fmu.scene.model`. Every problem is reported as a :class:`SceneError`
naming the file, the key (with its table path), the bad value and what was expected.

The package: ``model`` (the dataclasses), ``schema`` (allowed keys, value rules, the
table reader), ``parse`` (the readers, ``load_scene``), ``checks`` (whole-scene checks and
plausibility warnings), ``write`` (``scene_to_dict``, ``write_scene``). Every public name
is importable from ``pipeline_fmu.scene``.
"""
from __future__ import annotations

from ..errors import SceneError
from ..grading import (DEFAULT_BODIES, body_counts, body_counts_uniform, node_count,
                       resolve_node)
from .checks import (GRAVITY, MAX_PLAUSIBLE_DIAMETER, MIN_SLENDERNESS, PIPE_DENSITY,
                     PIPE_MODULUS, WATER_DENSITY)
from .model import (Discretisation, DynamicsSettings, END_TYPES, End, Environment, GRADINGS,
                    INTEGRATORS, PLANAR_MODES, PointLoad, STARTS, Scene, Seabed, Section,
                    STRETCHING_ALIASES, STRETCHING_METHODS, StaticsSettings, WAVE_TYPES,
                    Waves)
from .parse import MAX_DESCRIPTION, MAX_NAME, load_scene, scene_from_dict
from .schema import (ALLOWED_KEYS, AXIS_REQUIRED, DEFAULT_POISSON, DIRECT_KEYS, GAMMA_RANGE,
                     GEOMETRY_KEYS, JONSWAP_WAVE_KEYS, MEDIA, REACH_STRETCH, REGULAR_WAVE_KEYS,
                     SEABED_TOLERANCE, SECTION_COMMON_KEYS, WATER_ONLY_KEYS, pipe_properties)
from .write import dumps_toml, scene_to_dict, write_scene

__all__ = ["ALLOWED_KEYS", "AXIS_REQUIRED", "DEFAULT_BODIES", "DEFAULT_POISSON", "DIRECT_KEYS", "Discretisation",
           "DynamicsSettings", "END_TYPES", "End", "Environment", "GAMMA_RANGE", "GEOMETRY_KEYS",
           "GRADINGS", "GRAVITY", "INTEGRATORS", "JONSWAP_WAVE_KEYS", "MAX_DESCRIPTION",
           "MAX_NAME", "MAX_PLAUSIBLE_DIAMETER", "MEDIA", "MIN_SLENDERNESS", "PIPE_DENSITY",
           "PIPE_MODULUS", "PLANAR_MODES", "PointLoad", "REACH_STRETCH", "REGULAR_WAVE_KEYS",
           "SEABED_TOLERANCE", "SECTION_COMMON_KEYS", "STARTS", "Scene", "SceneError", "Seabed",
           "STRETCHING_ALIASES", "STRETCHING_METHODS", "Section", "StaticsSettings", "WATER_DENSITY", "WATER_ONLY_KEYS", "WAVE_TYPES", "Waves",
           "body_counts", "body_counts_uniform", "dumps_toml", "load_scene", "node_count",
           "pipe_properties", "resolve_node", "scene_from_dict", "scene_to_dict", "write_scene"]
