"""Vessel top-end motion: the prescribed pose and velocity of node 0 over time.

Frames and units
----------------
Global frame, right-handed, z up; SI units (m, s, rad, N). The attitude of the top end is
given by roll, pitch, yaw [rad], intrinsic z-y-x: ``R = Rz(yaw) Ry(pitch) Rx(roll)``
(:func:`pipeline_fmu.rotations.euler_zyx`); ``R`` maps top-end (body) components to global
components. The angular velocity ``w`` is the *spatial* (global-frame) angular velocity,
``dR/dt = w~ R``.

Euler rates and angular velocity
--------------------------------
Differentiating ``R = Rz Ry Rx`` gives ``dR/dt R^T = (yaw' e_z)~ + (pitch' Rz e_y)~ +
(roll' Rz Ry e_x)~``, so with ``c = cos, s = sin``, ``p = pitch``, ``y = yaw``::

    w = E(p, y) [roll', pitch', yaw'],   E = [[c(y) c(p), -s(y), 0],
                                              [s(y) c(p),  c(y), 0],
                                              [-s(p),      0,    1]]

``det E = cos(pitch)``; the inverse (rotate ``w`` by ``Rz(-yaw)`` first)::

    roll'  = (c(y) w_x + s(y) w_y) / c(p)
    pitch' = -s(y) w_x + c(y) w_y
    yaw'   = w_z + s(p) roll'

(:func:`angular_velocity_from_euler_rates`, :func:`euler_rates_from_angular_velocity`).
The inverse is singular at pitch = +-90 deg; tables must keep ``|cos(pitch)| >=``
:data:`GIMBAL_LIMIT`.

Motion tables (CSV)
-------------------
A header row with column names (any order), then one row per instant. Required columns
:data:`COLUMNS`; optional columns :data:`OPTIONAL` (the linear velocity ``top.vx, top.vy,
top.vz`` [m/s] and the spatial angular velocity ``top.wx, top.wy, top.wz`` [rad/s], each
group all-or-none, and ``tensioner.force`` [N]). Rows are numbered as in the file: the
header is row 1, the first data row is row 2. Every problem raises :class:`MotionError`
naming the file, the row and the column.

Velocities left out of a table are computed from the samples by one rule, see
:func:`derivative_from_samples`: ``numpy.gradient(x, t, edge_order=2)`` (second-order
central differences inside, second-order one-sided differences at both ends; exact for
quadratics). The angular velocity is the gradient of the (unwrapped) Euler angles mapped
by ``E``.

Interpolation (:meth:`TopMotion.sample`, :meth:`TopMotion.at`)
--------------------------------------------------------------
Between neighbouring samples ``i, i+1``: position by the cubic Hermite with the velocity
column as its end slopes, the velocity is that cubic's derivative; the Euler angles by the
cubic Hermite with end slopes ``E^-1 w`` (the Euler rates of the angular velocity column),
the angle differences taken the short way round (modulo 2 pi, so a yaw that wraps from +pi
to -pi turns through pi), the angular velocity is ``E`` times that cubic's derivative; the
tensioner force linearly. At a sample time the stored sample is returned exactly. Times
outside ``[time[0], time[-1]]`` raise ``ValueError``: a simulation must not run past its
motion table.
"""
from __future__ import annotations

import csv
import difflib
import io
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .errors import TableError
from .limits import (MAX_MOTION_BYTES, MAX_MOTION_ROWS, InputFileError, PlausibilityWarning,
                     read_regular_file)
from .results import atomic_write_text
from .rotations import euler_zyx, expm
from .rotations import log as _log_rotation

COLUMNS = ("time", "top.x", "top.y", "top.z", "top.roll", "top.pitch", "top.yaw")
OPTIONAL = ("top.vx", "top.vy", "top.vz", "top.wx", "top.wy", "top.wz", "tensioner.force")
VELOCITY_COLUMNS = ("top.vx", "top.vy", "top.vz")
ANGULAR_VELOCITY_COLUMNS = ("top.wx", "top.wy", "top.wz")
TENSIONER_COLUMN = "tensioner.force"
GIMBAL_LIMIT = 1.0e-3  # smallest allowed |cos(pitch)| (|pitch| <= ~89.94 deg)
STATIONARY_DURATION = 1.0e9  # s, default length of a stationary table (~32 years)

_TWO_PI = 2.0 * math.pi


class MotionError(TableError):
    """A motion table is wrong. ``str(err)`` names the file, the row (as in the file: the
    header is row 1, the first data row is row 2), the column and what is wrong. ``row``
    and ``column`` may be None for problems with the whole file."""

    UNNAMED = "<motion>"


# ----------------------------------------------------------------------------------------
# Kinematics: Euler rates <-> spatial angular velocity, attitude matrices, the gradient rule
# ----------------------------------------------------------------------------------------

def angular_velocity_from_euler_rates(attitude: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Spatial angular velocity ``w`` [rad/s, global] from the Euler angle rates.

    ``attitude`` (..., 3): roll, pitch, yaw [rad] (intrinsic z-y-x); ``rates`` (..., 3):
    roll', pitch', yaw' [rad/s]. ``w = yaw' e_z + pitch' Rz(yaw) e_y + roll' Rz(yaw)
    Ry(pitch) e_x``, so that ``d/dt euler_zyx(...) = w~ R``."""
    a = np.asarray(attitude, dtype=float)
    r = np.asarray(rates, dtype=float)
    cp, sp = np.cos(a[..., 1]), np.sin(a[..., 1])
    cy, sy = np.cos(a[..., 2]), np.sin(a[..., 2])
    dr, dp, dy = r[..., 0], r[..., 1], r[..., 2]
    return np.stack([cy * cp * dr - sy * dp, sy * cp * dr + cy * dp, -sp * dr + dy], axis=-1)


def euler_rates_from_angular_velocity(attitude: np.ndarray,
                                      angular_velocity: np.ndarray) -> np.ndarray:
    """Euler angle rates roll', pitch', yaw' [rad/s] from the spatial angular velocity
    ``w`` [rad/s, global]; the inverse of :func:`angular_velocity_from_euler_rates`.
    Singular at ``cos(pitch) = 0`` (gimbal lock)."""
    a = np.asarray(attitude, dtype=float)
    w = np.asarray(angular_velocity, dtype=float)
    cp, sp = np.cos(a[..., 1]), np.sin(a[..., 1])
    cy, sy = np.cos(a[..., 2]), np.sin(a[..., 2])
    droll = (cy * w[..., 0] + sy * w[..., 1]) / cp
    dpitch = -sy * w[..., 0] + cy * w[..., 1]
    dyaw = w[..., 2] + sp * droll
    return np.stack([droll, dpitch, dyaw], axis=-1)


def attitude_matrices(attitude: np.ndarray) -> np.ndarray:
    """``euler_zyx`` over a stack: (..., 3) roll, pitch, yaw [rad] -> (..., 3, 3)."""
    a = np.asarray(attitude, dtype=float)
    cr, sr = np.cos(a[..., 0]), np.sin(a[..., 0])
    cp, sp = np.cos(a[..., 1]), np.sin(a[..., 1])
    cy, sy = np.cos(a[..., 2]), np.sin(a[..., 2])
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def derivative_from_samples(time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The one rule for velocities a table leaves out: ``numpy.gradient(values, time,
    axis=0, edge_order=2)`` -- second-order central differences on the (possibly uneven)
    time grid inside, second-order one-sided differences at the two ends; exact for
    quadratics. With only two samples it is the slope between them."""
    t = np.asarray(time, dtype=float)
    x = np.asarray(values, dtype=float)
    return np.gradient(x, t, axis=0, edge_order=2 if t.size >= 3 else 1)


def angular_velocity_from_samples(time: np.ndarray, attitude: np.ndarray) -> np.ndarray:
    """Spatial angular velocity [rad/s] from sampled Euler angles: the gradient rule of
    :func:`derivative_from_samples` on the angles (unwrapped, so a yaw that wraps from +pi
    to -pi is not a jump), mapped by :func:`angular_velocity_from_euler_rates`."""
    a = np.asarray(attitude, dtype=float)
    rates = derivative_from_samples(time, np.unwrap(a, axis=0))
    return angular_velocity_from_euler_rates(a, rates)


# ----------------------------------------------------------------------------------------
# States and tables
# ----------------------------------------------------------------------------------------

def _frozen_array(value: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    a = np.array(value, dtype=float)  # a copy: the caller's array stays theirs
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (no nan or inf)")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class TopState:
    """Pose and velocity of the top end at one instant (global frame, z up, SI).

    ``position`` (3,) [m]; ``R`` (3, 3) attitude, body-to-global; ``velocity`` (3,) [m/s];
    ``angular_velocity`` (3,) [rad/s], spatial (``dR/dt = w~ R``); ``tensioner_force`` [N]
    or None when the table has no tensioner column."""

    position: np.ndarray
    R: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    tensioner_force: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen_array(self.position, (3,), "position"))
        object.__setattr__(self, "R", _frozen_array(self.R, (3, 3), "R"))
        object.__setattr__(self, "velocity", _frozen_array(self.velocity, (3,), "velocity"))
        object.__setattr__(self, "angular_velocity",
                           _frozen_array(self.angular_velocity, (3,), "angular_velocity"))
        if self.tensioner_force is not None:
            object.__setattr__(self, "tensioner_force", float(self.tensioner_force))

    def held(self, tau: float) -> TopState:
        """The state ``tau`` [s] later under the co-simulation input hold: constant linear
        and angular velocity, ``position + velocity tau`` and ``R <- expm(tau w~) R``
        (spatial rotation); velocities and tensioner force unchanged."""
        tau = float(tau)
        phi = np.ascontiguousarray(tau * self.angular_velocity, dtype=np.float64)
        return TopState(position=self.position + tau * self.velocity,
                        R=expm(phi) @ self.R, velocity=self.velocity,
                        angular_velocity=self.angular_velocity,
                        tensioner_force=self.tensioner_force)


def continuous_hold(start: TopState | None, inp: TopState, h: float):
    """The co-simulation input hold over a communication step of size h [s]: the top end
    arrives where the held input puts it, ``inp.held(h)`` = (x + v h, expm(h w~) R), with
    the input's velocity, and gets there along the cubic Hermite path from where the
    previous step left it (``start``: its pose and velocity; None = the input itself).
    Returns tau -> TopState for 0 < tau <= h.

    With consistent inputs (x_next = x + v h, constant v) this is exactly MoorDyn's hold,
    x + v tau. It differs in between when the vessel accelerates: restarting each step at
    the new input position makes the prescribed position jump by a h^2 / 2 at every
    communication point, and the linear path kinks the velocity there; a steel pipe
    answers both with axial shocks (EA / L_body per metre of jump, m c per m/s of kink,
    c ~ 5 km/s) that have nothing to do with the vessel. The Hermite path is continuous in
    position and velocity, and the communication-point states are those of the hold."""
    end = inp.held(h)
    if start is None:
        return inp.held
    p0 = np.asarray(start.position, float)
    v0 = np.asarray(start.velocity, float)
    w0 = np.asarray(start.angular_velocity, float)
    R0 = np.asarray(start.R, float)
    p1, v1, w1 = end.position, end.velocity, end.angular_velocity
    rot = _log_rotation(end.R @ R0.T)  # spatial rotation over the step

    def at(tau: float) -> TopState:
        s = float(tau) / h
        pos, vel = hermite(s, h, p0, p1 - p0, v0, v1)
        psi, omega = hermite(s, h, 0.0, rot, w0, w1)  # rotation vector from R0
        return TopState(position=pos, R=expm(np.ascontiguousarray(psi)) @ R0, velocity=vel,
                        angular_velocity=omega, tensioner_force=inp.tensioner_force)

    return at


class TopSamples(NamedTuple):
    """:meth:`TopMotion.sample` at m times: arrays with a leading axis of length m."""

    time: np.ndarray  # (m,) s
    position: np.ndarray  # (m, 3) m
    attitude: np.ndarray  # (m, 3) roll, pitch, yaw [rad]
    R: np.ndarray  # (m, 3, 3)
    velocity: np.ndarray  # (m, 3) m/s
    angular_velocity: np.ndarray  # (m, 3) rad/s, spatial
    tensioner_force: np.ndarray | None  # (m,) N, or None


def hermite(s, h, x0, dx, v0, v1):
    """Cubic Hermite on [0, 1] (s) over an interval of length h [s]: value ``x0 + h01 dx +
    h (h10 v0 + h11 v1)`` with ``dx = x1 - x0``, and its time derivative; the arguments
    broadcast (a column ``s[:, None]`` against rows of vectors). Exact at s = 0 (x0, v0) by
    construction."""
    one = 1.0 - s
    h01 = s * s * (3.0 - 2.0 * s)
    h10 = s * one * one
    h11 = s * s * (s - 1.0)
    d01 = 6.0 * s * one
    d10 = one * (1.0 - 3.0 * s)
    d11 = s * (3.0 * s - 2.0)
    value = x0 + h01 * dx + h * (h10 * v0 + h11 * v1)
    rate = d01 * dx / h + d10 * v0 + d11 * v1
    return value, rate


@dataclass(frozen=True, eq=False)
class TopMotion:
    """A table of top-end motion over time (global frame, z up, SI); see the module
    docstring for the interpolation.

    ``time`` (n,) [s], strictly increasing, n >= 2; ``position`` (n, 3) [m]; ``attitude``
    (n, 3) roll, pitch, yaw [rad], intrinsic z-y-x; ``velocity`` (n, 3) [m/s];
    ``angular_velocity`` (n, 3) [rad/s], spatial; ``tensioner_force`` (n,) [N] or None;
    ``source`` says where the table came from (a file path, a generator)."""

    time: np.ndarray
    position: np.ndarray
    attitude: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    tensioner_force: np.ndarray | None = None
    source: str = ""
    rows: tuple[int, ...] | None = None  # each sample's row in its file (header = row 1)

    def __post_init__(self) -> None:
        t = np.array(self.time, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ValueError(f"time must be a 1-D array of at least 2 instants, got shape "
                             f"{t.shape}")
        n = t.size
        t = _frozen_array(t, (n,), "time")
        if not np.all(np.diff(t) > 0.0):
            k = int(np.argmin(np.diff(t) > 0.0)) + 1
            raise ValueError(f"time must be strictly increasing: time[{k}] = "
                             f"{float(t[k])!r} <= time[{k - 1}] = {float(t[k - 1])!r}")
        object.__setattr__(self, "time", t)
        for name in ("position", "attitude", "velocity", "angular_velocity"):
            object.__setattr__(self, name, _frozen_array(getattr(self, name), (n, 3), name))
        if self.tensioner_force is not None:
            object.__setattr__(self, "tensioner_force",
                               _frozen_array(self.tensioner_force, (n,), "tensioner_force"))
        cos_pitch = np.abs(np.cos(self.attitude[:, 1]))
        if np.any(cos_pitch < GIMBAL_LIMIT):
            k = int(np.argmax(cos_pitch < GIMBAL_LIMIT))
            raise ValueError(f"pitch[{k}] = {float(self.attitude[k, 1])!r} rad is at the "
                             f"z-y-x Euler singularity (|cos(pitch)| < {GIMBAL_LIMIT})")
        rates = euler_rates_from_angular_velocity(self.attitude, self.angular_velocity)
        rates.setflags(write=False)
        object.__setattr__(self, "_euler_rates", rates)

    # -- basic properties ---------------------------------------------------------------
    def row(self, k: int) -> int | None:
        """The file row of sample ``k`` (header = row 1), None when not from a file."""
        if self.rows is None:
            return None
        return self.rows[k]

    def check_covers(self, t_end: float) -> None:
        """:class:`MotionError` unless the table runs at least to ``t_end`` [s]."""
        last = float(self.time[-1])
        if t_end > last + 1e-9 * max(1.0, abs(last)):
            raise MotionError(self.source or None, self.row(self.time.size - 1), "time",
                              f"the table ends at t = {last!r} s but the run needs it up "
                              f"to t = {t_end!r} s ({t_end - float(self.time[0]):.6g} s from "
                              f"its start); extend the table or shorten the run")

    def check_above(self, z_min: float, times: np.ndarray, what: str) -> None:
        """:class:`MotionError` if the top end goes below ``z_min`` [m] at a table row or
        on the interpolated path at ``times`` [s] (``what`` names z_min in the message)."""
        z = self.position[:, 2]
        below = np.flatnonzero(z < z_min)
        if below.size:
            k = int(below[0])
            raise MotionError(self.source or None, self.row(k), "top.z",
                              f"{float(z[k])!r} m at t = {float(self.time[k])!r} s is below "
                              f"{what} (z = {z_min!r} m)")
        t = np.asarray(times, float)
        z_path = self.sample(t).position[:, 2]
        below = np.flatnonzero(z_path < z_min)
        if below.size:
            i = int(below[0])
            k = int(np.clip(np.searchsorted(self.time, t[i]) - 1, 0, self.time.size - 2))
            rows = ("" if self.rows is None else
                    f" (between rows {self.row(k)} and {self.row(k + 1)})")
            raise MotionError(self.source or None, self.row(k + 1), "top.z",
                              f"the interpolated path reaches z = {float(z_path[i]):.6g} m at "
                              f"t = {float(t[i]):.6g} s{rows}, below {what} (z = {z_min!r} "
                              "m): the cubic between the rows overshoots; give velocities or "
                              "more rows")

    @property
    def duration(self) -> float:
        """Length of the table, ``time[-1] - time[0]`` [s]."""
        return float(self.time[-1] - self.time[0])

    @property
    def euler_rates(self) -> np.ndarray:
        """(n, 3) roll', pitch', yaw' [rad/s] at the samples (``E^-1 w``): the slopes the
        attitude Hermite uses."""
        return self._euler_rates  # type: ignore[attr-defined]

    # -- construction -------------------------------------------------------------------
    @classmethod
    def stationary(cls, position: tuple[float, float, float] | np.ndarray,
                   attitude: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
                   duration: float = STATIONARY_DURATION,
                   tensioner_force: float | None = None) -> TopMotion:
        """A top end at rest at ``position`` [m] with ``attitude`` (roll, pitch, yaw
        [rad]) over ``[0, duration]`` [s] (two samples, zero velocities), with a constant
        ``tensioner_force`` [N] if given."""
        duration = float(duration)
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"duration must be positive and finite, got {duration!r}")
        zeros = np.zeros((2, 3))
        force = None if tensioner_force is None else np.full(2, float(tensioner_force))
        return cls(time=np.array([0.0, duration]),
                   position=np.tile(np.asarray(position, dtype=float), (2, 1)),
                   attitude=np.tile(np.asarray(attitude, dtype=float), (2, 1)),
                   velocity=zeros, angular_velocity=zeros, tensioner_force=force,
                   source="stationary")

    # -- interpolation ------------------------------------------------------------------
    def _check_times(self, t: np.ndarray) -> None:
        t0, tn = float(self.time[0]), float(self.time[-1])
        bad = ~((t >= t0) & (t <= tn))  # also catches nan
        if np.any(bad):
            first = float(t[bad][0])
            raise ValueError(f"time {first!r} s is outside the motion table "
                             f"{self.source or '<motion>'}, which covers [{t0!r}, {tn!r}] s; "
                             "the simulation must not run past the table")

    def sample(self, times: np.ndarray | float) -> TopSamples:
        """The interpolated motion at many times [s] (any shape, flattened to (m,)); every
        time must lie in ``[time[0], time[-1]]`` (``ValueError`` otherwise)."""
        t = np.atleast_1d(np.asarray(times, dtype=float)).ravel()
        self._check_times(t)
        n = self.time.size
        i = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, n - 2)
        t0, t1 = self.time[i], self.time[i + 1]
        h = t1 - t0
        s = (t - t0) / h
        sc, hc = s[:, None], h[:, None]
        position, velocity = hermite(sc, hc, self.position[i],
                                     self.position[i + 1] - self.position[i],
                                     self.velocity[i], self.velocity[i + 1])
        a0 = self.attitude[i]
        delta = np.mod(self.attitude[i + 1] - a0 + math.pi, _TWO_PI) - math.pi
        rates = self.euler_rates
        attitude, attitude_rate = hermite(sc, hc, a0, delta, rates[i], rates[i + 1])
        omega = angular_velocity_from_euler_rates(attitude, attitude_rate)
        force = None
        if self.tensioner_force is not None:
            f0 = self.tensioner_force[i]
            force = f0 + s * (self.tensioner_force[i + 1] - f0)
        # at a sample time, the sample itself (the cubic gives it up to round-off)
        for k, hit in ((i, t == t0), (i + 1, t == t1)):
            if np.any(hit):
                position[hit] = self.position[k[hit]]
                velocity[hit] = self.velocity[k[hit]]
                attitude[hit] = self.attitude[k[hit]]
                omega[hit] = self.angular_velocity[k[hit]]
                if force is not None:
                    force[hit] = self.tensioner_force[k[hit]]  # type: ignore[index]
        return TopSamples(time=t, position=position, attitude=attitude,
                          R=attitude_matrices(attitude), velocity=velocity,
                          angular_velocity=omega, tensioner_force=force)

    def at(self, t: float) -> TopState:
        """The top-end state at time ``t`` [s] (see :meth:`sample`); ``R`` is
        ``euler_zyx`` of the interpolated angles. ``ValueError`` if ``t`` is outside
        ``[time[0], time[-1]]``."""
        smp = self.sample(float(t))
        roll, pitch, yaw = smp.attitude[0]
        force = None if smp.tensioner_force is None else float(smp.tensioner_force[0])
        return TopState(position=smp.position[0], R=euler_zyx(roll, pitch, yaw),
                        velocity=smp.velocity[0], angular_velocity=smp.angular_velocity[0],
                        tensioner_force=force)

    # -- output -------------------------------------------------------------------------
    def columns(self) -> tuple[str, ...]:
        """The column names :meth:`to_csv` writes: :data:`COLUMNS`, the six velocity
        columns, and ``tensioner.force`` if the table has one."""
        names = COLUMNS + VELOCITY_COLUMNS + ANGULAR_VELOCITY_COLUMNS
        return names + ((TENSIONER_COLUMN,) if self.tensioner_force is not None else ())

    def to_csv(self, path: str | Path) -> Path:
        """Write the table as CSV (header of exactly :meth:`columns`, values ``%.17g`` so
        that :func:`load_motion` reads back the same floats), atomically: a temporary file
        in the same folder is moved over ``path`` with ``os.replace``."""
        path = Path(path)
        parts = [self.time[:, None], self.position, self.attitude, self.velocity,
                 self.angular_velocity]
        if self.tensioner_force is not None:
            parts.append(self.tensioner_force[:, None])
        table = np.hstack(parts)
        out = io.StringIO()
        out.write(",".join(self.columns()) + "\n")
        for row in table:
            out.write(",".join("%.17g" % x for x in row) + "\n")
        atomic_write_text(path, out.getvalue())
        return path


# ----------------------------------------------------------------------------------------
# Reading tables
# ----------------------------------------------------------------------------------------

def _check_header(file: str, header: list[str]) -> None:
    known = COLUMNS + OPTIONAL
    seen: set[str] = set()
    for name in header:
        if name not in known:
            close = difflib.get_close_matches(name, list(known), n=1)
            hint = (f"; did you mean {close[0]!r}?" if close
                    else f"; known columns: {', '.join(known)}")
            raise MotionError(file, 1, name, "unknown column" + hint)
        if name in seen:
            raise MotionError(file, 1, name, "column given twice")
        seen.add(name)
    for name in COLUMNS:
        if name not in seen:
            raise MotionError(file, 1, name, "missing required column (required: "
                              + ", ".join(COLUMNS) + ")")
    for group, what in ((VELOCITY_COLUMNS, "velocity"),
                        (ANGULAR_VELOCITY_COLUMNS, "angular velocity")):
        given = [c for c in group if c in seen]
        if given and len(given) < len(group):
            missing = next(c for c in group if c not in seen)
            raise MotionError(file, 1, missing,
                              f"incomplete: {', '.join(given)} given without {missing}; give "
                              f"all of the {what} columns {', '.join(group)} or none")


# Magnitudes beyond which a cell is not a vessel motion (and the derived velocities or the
# interpolation would overflow): column -> (limit, unit, reason).
_EXTENT = (1e6, "m", "beyond 1000 km the model's flat seabed and uniform gravity do not hold")
_BOUNDS = {
    "time": (1e10, "s", "over 300 years"),
    "top.x": _EXTENT, "top.y": _EXTENT, "top.z": _EXTENT,
    "top.roll": (1e4, "rad", "angles are in radians; that is over 1500 turns"),
    "top.pitch": (1e4, "rad", "angles are in radians; that is over 1500 turns"),
    "top.yaw": (1e4, "rad", "angles are in radians; that is over 1500 turns"),
    "top.vx": (1e3, "m/s", "three times the speed of sound in air"),
    "top.vy": (1e3, "m/s", "three times the speed of sound in air"),
    "top.vz": (1e3, "m/s", "three times the speed of sound in air"),
    "top.wx": (1e3, "rad/s", "160 turns a second"),
    "top.wy": (1e3, "rad/s", "160 turns a second"),
    "top.wz": (1e3, "rad/s", "160 turns a second"),
    "tensioner.force": (1e10, "N", "a million tonnes; the largest tensioners hold ~1e7 N"),
}
MIN_ROW_SPACING = 1e-6  # s: rows closer than this are one instant to the interpolation
ATTITUDE_PLAUSIBLE = 0.5  # rad: a vessel that rolls, pitches or yaws more is suspect


def _parse_rows(file: str, reader: Any,
                header: list[str]) -> tuple[list[int], np.ndarray]:
    """The data rows of a ``csv.reader`` as floats, and each row's number in the file."""
    rows: list[int] = []
    values: list[list[float]] = []
    bounds = [_BOUNDS[name] for name in header]
    for cells in reader:
        row = reader.line_num
        if len(cells) <= 1 and not "".join(cells).strip():
            continue  # a blank line
        if len(rows) >= MAX_MOTION_ROWS:
            raise MotionError(file, row, None, f"more than {MAX_MOTION_ROWS} data rows (28 h "
                              "at 0.1 s); split the table or sample it more coarsely")
        if len(cells) != len(header):
            column = header[len(cells)] if len(cells) < len(header) else None
            raise MotionError(file, row, column, f"the row has {len(cells)} cells but the "
                              f"header has {len(header)} columns")
        numbers = []
        for name, cell in zip(header, cells):
            text = cell.strip()
            if not text:
                raise MotionError(file, row, name, "empty cell; expected a number")
            try:
                x = float(text)
            except ValueError:
                raise MotionError(file, row, name,
                                  f"{text!r} is not a number") from None
            if not math.isfinite(x):
                raise MotionError(file, row, name,
                                  f"{text!r}: values must be finite (not nan or inf)")
            limit, unit, why = bounds[len(numbers)]
            if abs(x) > limit:
                raise MotionError(file, row, name, f"{text!r}: must be at most {limit:g} "
                                  f"{unit} in magnitude: {why}")
            numbers.append(x)
        rows.append(row)
        values.append(numbers)
    return rows, np.array(values, dtype=float).reshape(len(values), len(header))


def load_motion(path: str | Path) -> TopMotion:
    """Read a motion table (CSV, see the module docstring: SI units, global frame z up,
    roll/pitch/yaw intrinsic z-y-x, spatial angular velocity). Velocities the table leaves
    out are computed by :func:`derivative_from_samples` / :func:`angular_velocity_from_samples`.
    Raises :class:`MotionError` naming the file, row and column on any problem."""
    path = Path(path)
    file = str(path)
    try:
        text = read_regular_file(path, MAX_MOTION_BYTES, "motion table").decode("utf-8-sig")
        lines = text.count("\n")
        if lines > 2 * MAX_MOTION_ROWS:  # refuse before parsing (the parse counts exactly)
            raise MotionError(file, None, None, f"{lines} lines; a table has at most "
                              f"{MAX_MOTION_ROWS} data rows (28 h at 0.1 s); split it or "
                              "sample it more coarsely")
        reader = csv.reader(io.StringIO(text, newline=""))
        try:
            header = [name.strip() for name in next(reader)]
        except StopIteration:
            raise MotionError(file, 1, None, "empty file; expected a header row with "
                              "the column names " + ", ".join(COLUMNS)) from None
        _check_header(file, header)
        rows, table = _parse_rows(file, reader, header)
    except FileNotFoundError:
        raise MotionError(file, None, None, "file not found") from None
    except InputFileError as exc:
        raise MotionError(file, None, None, str(exc)) from None
    except UnicodeDecodeError as exc:
        raise MotionError(file, None, None, f"not valid UTF-8 text: {exc}") from None
    except csv.Error as exc:
        raise MotionError(file, None, None, f"not valid CSV: {exc}") from None
    except OSError as exc:
        raise MotionError(file, None, None, f"cannot read file: {exc.strerror}") from None

    if len(rows) < 2:
        row = rows[0] if rows else 1
        raise MotionError(file, row, "time", f"{len(rows)} data row(s); at least 2 are needed "
                          "to span a time range")
    col = {name: table[:, k] for k, name in enumerate(header)}
    time = col["time"]
    for k in range(1, time.size):
        if not time[k] > time[k - 1]:
            raise MotionError(file, rows[k], "time",
                              f"{float(time[k])!r} s is not after the previous row's "
                              f"{float(time[k - 1])!r} s; time must be strictly increasing")
        if time[k] - time[k - 1] < MIN_ROW_SPACING:
            raise MotionError(file, rows[k], "time",
                              f"{float(time[k])!r} s is only {float(time[k] - time[k - 1])!r} "
                              f"s after the previous row; rows must be at least "
                              f"{MIN_ROW_SPACING:g} s apart (closer rows are one instant to "
                              "the velocities derived from them)")
    for k, pitch in enumerate(col["top.pitch"]):
        if abs(math.cos(pitch)) < GIMBAL_LIMIT:
            raise MotionError(file, rows[k], "top.pitch",
                              f"{float(pitch)!r} rad is at the z-y-x Euler singularity "
                              f"(pitch = +-90 deg; |cos(pitch)| must be >= {GIMBAL_LIMIT})")

    def stack(names: tuple[str, ...]) -> np.ndarray:
        return np.column_stack([col[c] for c in names])

    position = stack(COLUMNS[1:4])
    attitude = stack(COLUMNS[4:7])
    velocity = (stack(VELOCITY_COLUMNS) if VELOCITY_COLUMNS[0] in col
                else derivative_from_samples(time, position))
    omega = (stack(ANGULAR_VELOCITY_COLUMNS) if ANGULAR_VELOCITY_COLUMNS[0] in col
             else angular_velocity_from_samples(time, attitude))
    for derived, names, values in (("velocity", VELOCITY_COLUMNS, velocity),
                                   ("angular velocity", ANGULAR_VELOCITY_COLUMNS, omega)):
        bad = np.argwhere(~np.isfinite(values) | (np.abs(values) > _BOUNDS[names[0]][0]))
        if bad.size:
            k, c = (int(i) for i in bad[0])
            limit, unit, _ = _BOUNDS[names[c]]
            raise MotionError(file, rows[k], names[c], f"the {derived} derived from the rows "
                              f"around this one is {float(values[k, c])!r} {unit}, beyond "
                              f"{limit:g} {unit}: the samples jump; give the velocity "
                              "columns or smoother rows")
    motion = TopMotion(time=time, position=position, attitude=attitude, velocity=velocity,
                       angular_velocity=omega, tensioner_force=col.get(TENSIONER_COLUMN),
                       source=file, rows=tuple(rows))
    _warn_attitude(motion)
    return motion


def _warn_attitude(motion: TopMotion) -> None:
    """A :class:`~pipeline_fmu.limits.PlausibilityWarning` for attitude angles beyond
    :data:`ATTITUDE_PLAUSIBLE`: a vessel's roll and pitch stay within a few degrees of level
    and its yaw within a few degrees of its mean heading (the heading itself may be any)."""
    a = motion.attitude
    for c, name in enumerate(COLUMNS[4:7]):
        if c < 2:
            k = int(np.argmax(np.abs(a[:, c])))
            amplitude, what = abs(float(a[k, c])), "from level"
        else:
            k = int(np.argmax(a[:, c]))
            amplitude, what = 0.5 * float(np.ptp(a[:, c])), "about its mean (half its range)"
        if amplitude > ATTITUDE_PLAUSIBLE:
            warnings.warn(PlausibilityWarning(
                f"{motion.source}, row {motion.row(k)}, column {name!r}: swings {amplitude:.6g}"
                f" rad ({math.degrees(amplitude):.4g} deg) {what}, more than a vessel moves "
                f"({ATTITUDE_PLAUSIBLE} rad): angles are in radians; degrees given as radians? "
                f"({amplitude:.6g} deg would be {math.radians(amplitude):.4g} rad)"),
                stacklevel=3)
            return


# ----------------------------------------------------------------------------------------
# Generators
# ----------------------------------------------------------------------------------------

def regular_heave(amplitude: float = 2.0, period: float = 10.0, ramp: float = 10.0,
                  duration: float = 120.0, dt: float = 0.01,
                  position: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> TopMotion:
    """Regular heave of the top end about ``position`` [m]:
    ``z(t) = z0 + A f(t) sin(2 pi t / T)`` with the smooth ramp ``f = s^3 (6 s^2 - 15 s +
    10)``, ``s = min(t / ramp, 1)`` (``f = 1`` for ``ramp = 0``), sampled every ``dt`` [s]
    on ``[0, duration]`` (``duration`` must be a whole number of ``dt``). ``vz`` is the
    exact derivative; x, y, attitude and the other velocities stay constant/zero; no
    tensioner column. ``amplitude`` A [m], ``period`` T [s], ``ramp`` [s]."""
    amplitude, period, ramp = float(amplitude), float(period), float(ramp)
    duration, dt = float(duration), float(dt)
    for name, value, ok in (("amplitude", amplitude, math.isfinite(amplitude)),
                            ("period", period, period > 0.0),
                            ("ramp", ramp, ramp >= 0.0),
                            ("duration", duration, duration > 0.0),
                            ("dt", dt, dt > 0.0)):
        if not (ok and math.isfinite(value)):
            raise ValueError(f"regular_heave: {name} = {value!r} must be finite and "
                             f"{'non-negative' if name == 'ramp' else 'positive'}")
    steps = round(duration / dt)
    if steps < 1 or abs(steps * dt - duration) > 1e-9 * duration:
        raise ValueError(f"regular_heave: duration = {duration!r} s is not a whole number "
                         f"of dt = {dt!r} s")
    t = np.linspace(0.0, duration, steps + 1)
    omega = _TWO_PI / period
    if ramp > 0.0:
        s = np.minimum(t / ramp, 1.0)
        f = s**3 * (6.0 * s**2 - 15.0 * s + 10.0)
        df = np.where(t < ramp, 30.0 * s**2 * (s - 1.0) ** 2 / ramp, 0.0)
    else:
        f, df = np.ones_like(t), np.zeros_like(t)
    p0 = np.asarray(position, dtype=float)
    pos = np.tile(p0, (t.size, 1))
    pos[:, 2] += amplitude * f * np.sin(omega * t)
    vel = np.zeros_like(pos)
    vel[:, 2] = amplitude * (df * np.sin(omega * t) + f * omega * np.cos(omega * t))
    zeros = np.zeros_like(pos)
    return TopMotion(time=t, position=pos, attitude=zeros, velocity=vel,
                     angular_velocity=zeros, tensioner_force=None,
                     source=f"regular_heave(amplitude={amplitude!r}, period={period!r}, "
                            f"ramp={ramp!r}, duration={duration!r}, dt={dt!r})")
