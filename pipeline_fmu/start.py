"""Start configurations for the static Newton solver.

- ``catenary``: the elastic catenary (with seabed touchdown where the line reaches the
  seabed) through the two end points, evaluated at the nodes (seed paper, section 7); when
  the top is above the water and the bottom below it (and the scene's wetted loads are on),
  the two-weight catenary of :mod:`.catenary_two_weights`, dry weight above the surface and
  submerged weight below. Node
  frames follow the catenary tangent; the catenary tension gives the interface forces.
  A free end's scene position is taken as the estimate of where the end will hang.
- ``straight``: the unstretched line straight from the top, along the top axis when the top
  has one, else towards the bottom end; turned towards the horizontal just enough not to
  cut through the seabed. The bottom end is then walked to its position over the load
  increments (section 6 of the paper).

Both return the configuration and a function ``targets(lam)`` giving the prescribed end
poses at load factor lam, so that the ends arrive at their scene poses at lam = 1.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .catenary import solve_catenary
from .catenary_two_weights import solve_two_weight_catenary
from .chain import Configuration
from .line import LineModel
from .loads import CONTACT_SMOOTHING
from .rotations import expm, frame_from_axis, log

Pose = tuple[np.ndarray, np.ndarray | None]


@dataclass
class Start:
    kind: str
    cfg: Configuration
    targets: Callable[[float], tuple[Pose, Pose]]
    tension: np.ndarray | None = None  # (N+1,) catenary tension at the nodes [N]
    note: str = ""
    # Submerged weight per length (N,) the start is in equilibrium with, or None for no
    # load at all. Load increments go from it to the scene's loads (see load_path).
    base_weight: np.ndarray | None = None

    def load_path(self, model: LineModel, lam: float) -> tuple[float, np.ndarray, float]:
        """(scale of the applied loads, weight per length, scale of the tensioner force) at
        load factor lam. From a straight start every load grows from zero. From the
        catenary start the weight goes from the catenary's uniform weight to the sections'
        own weights and the tensioner holds its full tension (the catenary hangs in it),
        while current and point loads grow from zero with lam."""
        if self.base_weight is None:
            return lam, model.w_sub, lam
        if lam <= 0.0:
            return 0.0, model.w_sub, 1.0
        w = self.base_weight + lam * (model.w_sub - self.base_weight)
        return lam, w / lam, 1.0


def _frames(model: LineModel, tangents: np.ndarray) -> np.ndarray:
    R = np.empty((tangents.shape[0], 3, 3))
    for k, t in enumerate(tangents):
        R[k] = frame_from_axis(t, model.e2_hint)
    return R


def _apply_end_orientations(model: LineModel, R: np.ndarray) -> None:
    for k, end in ((0, model.top), (-1, model.bottom)):
        if end.orientation is not None and end.type in ("clamped", "tensioner", "flexjoint"):
            R[k] = end.orientation


def _curve(cat, s: np.ndarray):
    """The catenary at arc lengths s, continued straight along its end tangent past s = L."""
    L = cat.length
    st = cat.evaluate(np.minimum(s, L))
    beyond = s > L
    if np.any(beyond):
        pos = st.positions.copy()
        pos[beyond] += (s[beyond] - L)[:, None] * st.tangents[beyond]
        st = type(st)(s=s, positions=pos, tangents=st.tangents, tension=st.tension)
    return st


def _place_nodes(model: LineModel, cat):
    """Nodes on the catenary such that every body's chord equals its length stretched by
    the catenary tension. Nodes at the catenary's own arc lengths would leave each chord
    shorter than its arc (by about L k^2 h^2 / 24) and so put the whole suspended line in
    spurious compression; the shift this placement adds at the bottom end is closed by the
    first Newton step, which moves the end to its prescribed position."""
    st = _curve(cat, model.s)
    EA = model.props[:, 1]
    for _ in range(4):
        T = 0.5 * (st.tension[:-1] + st.tension[1:])
        target = model.L * (1.0 + T / EA)
        chord = np.linalg.norm(np.diff(st.positions, axis=0), axis=1)
        ds = np.diff(st.s) + (target - chord) / (1.0 + T / EA)
        s = np.concatenate([[0.0], np.cumsum(ds)])
        st = _curve(cat, s)
    return st


def _settle_on_seabed(model: LineModel, r: np.ndarray) -> None:
    """Sink the nodes lying on the seabed by their static penetration w / (k D), so that
    the seabed carries their weight from the first iteration on."""
    seabed = model.scene.environment.seabed
    if seabed is None or seabed.stiffness <= 0.0:
        return
    zb = model.seabed_z
    w_node = np.zeros(r.shape[0])
    w_node[:-1] += 0.5 * model.w_sub * model.L
    w_node[1:] += 0.5 * model.w_sub * model.L
    on = (r[:, 2] <= zb + 1e-6) & (w_node > 0.0)
    k = seabed.stiffness * model.node_diameter * model.node_length
    # inverse of the smoothed contact law of loads.contact_law
    p_eff = w_node[on] / k[on]
    d = CONTACT_SMOOTHING
    r[on, 2] = zb - np.where(p_eff < 0.5 * d, np.sqrt(2.0 * d * p_eff), p_eff + 0.5 * d)


def _fixed_targets(model: LineModel) -> Callable[[float], tuple[Pose, Pose]]:
    top = (model.top.position, model.top.orientation)
    bottom = (model.bottom.position, model.bottom.orientation)
    return lambda lam: (top, bottom)


def _two_weight_start(model: LineModel) -> Start | None:
    """The two-weight catenary start for a line whose top is above the calm water and whose
    bottom is below it, or None (not such a line, the wetted loads off, or no solution:
    the caller falls back to the one-weight catenary). Newton then starts with the
    scene's own weights: above the surface the dry weight (pipeline_fmu.waterline)."""
    env = model.scene.environment
    if env.medium != "water" or not env.partial_submergence:
        return None
    top, bottom = model.top.position, model.bottom.position
    if not top[2] > 0.0 > bottom[2]:
        return None
    L = model.length
    w_dry = float(np.sum(model.mass * env.gravity * model.L) / L)
    w_sub = float(np.sum(model.w_sub * model.L) / L)
    if w_dry <= 0.0 or w_dry == w_sub:
        return None
    EA = float(np.sum(model.props[:, 1] * model.L) / L)
    zb = model.seabed_z
    zb_use = float(zb) if np.isfinite(zb) and abs(bottom[2] - zb) < 1e-3 else None
    try:
        cat = solve_two_weight_catenary(top, bottom, L, w_dry, w_sub, EA, seabed_z=zb_use)
    except (ValueError, RuntimeError):
        return None
    state = _place_nodes(model, cat)
    r = np.ascontiguousarray(state.positions, dtype=float)
    _settle_on_seabed(model, r)
    R = _frames(model, state.tangents)
    _apply_end_orientations(model, R)
    return Start("catenary", Configuration(r, R), _fixed_targets(model), tension=state.tension,
                 note="two-weight catenary (dry above the water, submerged below)",
                 base_weight=np.array(model.w_sub, dtype=float))


def catenary_start(model: LineModel) -> Start:
    two = _two_weight_start(model)
    if two is not None:
        return two
    w = float(np.sum(model.w_sub * model.L) / model.length)
    if w <= 0.0:
        st = straight_start(model)
        st.note = "mean submerged weight <= 0: no catenary exists, started straight"
        return st
    EA = float(np.sum(model.props[:, 1] * model.L) / model.length)
    top = model.top.position
    bottom = model.bottom.position
    zb = model.seabed_z
    # the catenary knows the seabed only where the bottom end rests on it (touchdown case)
    zb_use = float(zb) if np.isfinite(zb) and abs(bottom[2] - zb) < 1e-3 else None
    try:
        cat = solve_catenary(top, bottom, model.length, w, EA=EA, seabed_z=zb_use)
    except ValueError as exc:
        st = straight_start(model)
        st.note = f"catenary start not possible ({exc}); started straight"
        return st
    state = _place_nodes(model, cat)
    r = np.ascontiguousarray(state.positions, dtype=float)
    _settle_on_seabed(model, r)
    R = _frames(model, state.tangents)
    _apply_end_orientations(model, R)
    return Start("catenary", Configuration(r, R), _fixed_targets(model), tension=state.tension,
                 base_weight=np.full(model.n_bodies, w))


def straight_direction(model: LineModel) -> np.ndarray:
    top, bottom = model.top, model.bottom
    if top.axis is not None:
        a = top.axis.copy()
    else:
        chord = bottom.position - top.position
        a = chord / np.linalg.norm(chord)
    zb = model.seabed_z
    L = model.length
    drop_room = top.position[2] - zb
    if np.isfinite(zb) and top.position[2] + L * a[2] < zb and drop_room < L:
        h = np.array([a[0], a[1], 0.0])
        if np.linalg.norm(h) < 1e-9:
            chord = bottom.position - top.position
            h = np.array([chord[0], chord[1], 0.0])
        if np.linalg.norm(h) < 1e-9:
            h = np.array([1.0, 0.0, 0.0])
        h /= np.linalg.norm(h)
        a = (np.sqrt(L**2 - drop_room**2) * h - drop_room * np.array([0.0, 0.0, 1.0])) / L
    return a


def straight_start(model: LineModel) -> Start:
    a = straight_direction(model)
    r = np.ascontiguousarray(model.top.position[None, :] + model.s[:, None] * a[None, :])
    R = _frames(model, np.repeat(a[None, :], r.shape[0], axis=0))
    _apply_end_orientations(model, R)
    top_pose = (model.top.position, model.top.orientation)
    b0 = r[-1].copy()
    b1 = model.bottom.position
    Rb0 = R[-1].copy()
    Rb1 = model.bottom.orientation
    if model.bottom.orientation is not None and model.bottom.type in ("clamped", "tensioner",
                                                                      "flexjoint"):
        Rb0 = frame_from_axis(a, model.e2_hint)
        R[-1] = Rb0
    rot = log(Rb1 @ Rb0.T) if Rb1 is not None else None

    def targets(lam: float) -> tuple[Pose, Pose]:
        pos = b0 + lam * (b1 - b0)
        Rt = expm(lam * rot) @ Rb0 if rot is not None else None
        return top_pose, (pos, Rt)

    return Start("straight", Configuration(r, R), targets)


STARTS = {"catenary": catenary_start, "straight": straight_start}


def start_configuration(model: LineModel, kind: str) -> Start:
    try:
        return STARTS[kind](model)
    except KeyError:
        raise ValueError(f"unknown start {kind!r}; choose 'catenary' or 'straight'") from None
