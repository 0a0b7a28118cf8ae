"""Vessel motion from RAOs: the 6-DOF motion of the riser hang-off point in an irregular sea.

A vessel is a table of first-order motion RAOs (response amplitude operators) per wave
heading and frequency, and the hang-off point of the line on it. In a sea given as a
:class:`~pipeline_fmu.waves.WaveField` (the same field that loads the line, so that the
line and the vessel see one wave realisation: one seed, one set of phases), each wave
component drives each rigid-body dof through the RAO at its frequency and heading; the sum
gives the vessel's motion and the motion of the hang-off point
(:func:`hangoff_motion`, a :class:`~pipeline_fmu.motion.TopMotion` the simulation and the
FMU take as they are).

Frames and conventions
----------------------
*Vessel axes*: x forward (bow), y to port, z up; origin at the RAO phase origin (for the
bundled barge, the centre of the waterplane). *Global frame*: z up, z = 0 at mean water
level (the scene's frame). The vessel's mean position puts the hang-off point at its mean
global position (the scene's top end) with the vessel's bow at ``heading`` [deg] from
global +x towards +y (0: the vessel lies along global x).

*Wave heading* [deg]: the direction the waves travel, relative to the vessel, from +x (bow)
towards +y (port): 180 = head seas (waves running from bow to stern), 0 = following seas,
90 = waves travelling to port (beam seas from starboard). A wave component travelling in
global direction b has the vessel-relative heading ``degrees(b) - heading``.

*RAO phase*: with the time factor e^{-i w t} (capytaine's): a wave component whose
elevation at the phase origin is ``a cos(-w t + p)`` gives the dof response
``a |X| cos(-w t + p + phase)``. Translations surge, sway, heave in m per m of wave
amplitude, rotations roll, pitch, yaw in rad per m, at the table's ``reference point``
(vessel axes; the centre of gravity for the barge). The rotations are the z-y-x Euler
angles of the vessel relative to its mean attitude (equal to the small rotation angles of
the linear theory).

RAO table CSV
-------------
Lines starting with ``#`` are metadata, ``# key = value`` (kept in :attr:`RaoTable.meta`);
two keys are read: ``reference_point_m = x y z`` (the point the RAOs are given at, vessel
axes, m; default ``0 0 0``) and, for a table without a ``heading`` column,
``heading_deg``. Then a header row and one row per (heading, frequency)::

    heading,omega,surge_amp,surge_phase,sway_amp,sway_phase,heave_amp,heave_phase,
    roll_amp,roll_phase,pitch_amp,pitch_phase,yaw_amp,yaw_phase

``heading`` [deg] (in [0, 360); the column may be left out for a one-heading table),
``omega`` [rad/s] strictly increasing within a heading and the same frequencies for every
heading, ``<dof>_amp`` >= 0 (m/m or rad/m), ``<dof>_phase`` [rad]. Rows are numbered as in
the file (the first line is line 1). Every problem raises :class:`RaoTableError` naming the
file, the line, the column and what is wrong.

Interpolation (:meth:`RaoTable.interpolate`): linear in frequency, real and imaginary parts
separately, held at the end values outside the table's frequencies (conservative above
the last frequency, where a vessel's response falls off); between two table headings,
linear in heading (complex), periodic over 360 deg; a one-heading table answers for its
own heading only.

The hang-off point (:func:`hangoff_motion`)
-------------------------------------------
With ``u`` the translations and ``R_v = R(roll, pitch, yaw)`` the rotation of the vessel at
the RAO reference point (vessel axes), ``r = hangoff - reference_point`` and ``Q =
Rz(heading)``::

    top.x/y/z          = mean + Q [u + (R_v - I) r]
    top.roll/pitch/yaw = roll, pitch, heading + yaw     (global attitude R = Q R_v)
    top.vx/vy/vz       = Q u' + w x (Q R_v r)
    top.wx/wy/wz       = w = E(pitch, heading + yaw) [roll', pitch', yaw']

(:func:`pipeline_fmu.motion.angular_velocity_from_euler_rates`). The motion is ramped up
over the first ``ramp`` seconds, motion and velocity multiplied by ``f = s^3 (6 s^2 - 15 s
+ 10)``, ``s = t / ramp`` (velocity ``f' x + f x'``), so the record starts at rest at the
static equilibrium. The synthesis uses elementwise numpy only (no BLAS reductions), so
the same table and sea give the same motion bit for bit on any machine with the same libm.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import TableError
from .motion import TopMotion, angular_velocity_from_euler_rates, attitude_matrices
from .results import atomic_write_text
from .waves import WaveField, jonswap_spectrum

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
RAO_COLUMNS = ("heading", "omega") + tuple(f"{d}_{q}" for d in DOFS for q in ("amp", "phase"))
REFERENCE_POINT_KEY = "reference_point_m"
HEADING_KEY = "heading_deg"
HEADING_MATCH = 1e-9  # deg: a heading this close to a table heading is that heading


class RaoTableError(TableError):
    """An RAO table is wrong. ``str(err)`` names the file, the line (as in the file), the
    column and what is wrong; ``line`` and ``column`` may be None."""

    UNNAMED = "<rao table>"
    ROW = "line"

    @property
    def line(self) -> int | None:
        """The line of the file (1 = the first)."""
        return self.row


def _wrap_degrees(h) -> np.ndarray:
    """Headings [deg] into [0, 360)."""
    out = np.mod(np.asarray(h, dtype=float), 360.0)
    return np.where(out >= 360.0, 0.0, out)  # mod can round -1e-17 up to 360


@dataclass(frozen=True, eq=False)
class RaoTable:
    """First-order motion RAOs: ``rao`` (n_headings, n_omega, 6) complex at ``headings``
    (n_headings,) [deg, increasing in [0, 360)] and ``omega`` (n_omega,) [rad/s], dofs in
    the order :data:`DOFS`, at ``reference_point`` (3,) [m, vessel axes]. ``meta`` holds
    the ``# key = value`` lines of the file (strings)."""

    headings: np.ndarray
    omega: np.ndarray
    rao: np.ndarray
    reference_point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    meta: dict[str, str] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        h = np.array(self.headings, dtype=float, ndmin=1)
        w = np.array(self.omega, dtype=float, ndmin=1)
        x = np.array(self.rao, dtype=complex)
        p = np.array(self.reference_point, dtype=float)
        if x.shape != (h.size, w.size, 6):
            raise ValueError(f"rao must have shape (headings, omega, 6) = "
                             f"({h.size}, {w.size}, 6), got {x.shape}")
        if p.shape != (3,):
            raise ValueError(f"reference_point must have 3 components, got {p.shape}")
        if not (np.all(np.isfinite(h)) and np.all(np.isfinite(w))
                and np.all(np.isfinite(x)) and np.all(np.isfinite(p))):
            raise ValueError("an RAO table must be finite (no nan or inf)")
        if np.any(h < 0.0) or np.any(h >= 360.0) or np.any(np.diff(h) <= 0.0):
            raise ValueError("headings must be increasing, in [0, 360) deg")
        if w.size < 1 or np.any(w <= 0.0) or np.any(np.diff(w) <= 0.0):
            raise ValueError("omega must be positive and strictly increasing")
        for name, a in (("headings", h), ("omega", w), ("rao", x), ("reference_point", p)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "meta", dict(self.meta))

    def meta_float(self, key: str) -> float:
        return float(self.meta[key])

    def at(self, heading: float) -> np.ndarray:
        """(n_omega, 6) complex RAOs at the vessel-relative wave ``heading`` [deg]: the
        table's own values at a table heading (within :data:`HEADING_MATCH`), else linear in heading between the two
        neighbouring headings (periodic over 360 deg). ``ValueError`` for another heading
        than its own in a one-heading table."""
        h = float(_wrap_degrees(heading))
        hs = self.headings
        near = np.abs((hs - h + 180.0) % 360.0 - 180.0) <= HEADING_MATCH
        hit = np.flatnonzero(near)
        if hit.size:
            return self.rao[hit[0]].copy()
        if hs.size == 1:
            raise ValueError(f"{self.source or 'the RAO table'} has RAOs for heading "
                             f"{hs[0]:g} deg only, not for {h:g} deg")
        j = int(np.searchsorted(hs, h))  # hs[j-1] < h < hs[j] (cyclically)
        lo, hi = hs[j - 1], hs[j % hs.size]
        span = (hi - lo) % 360.0
        s = ((h - lo) % 360.0) / span
        return (1.0 - s) * self.rao[j - 1] + s * self.rao[j % hs.size]

    def interpolate(self, omega, heading) -> np.ndarray:
        """(m, 6) complex RAOs at frequencies ``omega`` (m,) [rad/s] and vessel-relative
        headings ``heading`` [deg] (a number, or (m,)): linear in w, real and imaginary
        parts separately, held at the end values outside the table."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        hdg = np.broadcast_to(_wrap_degrees(heading), w.shape)
        out = np.empty(w.shape + (6,), dtype=complex)
        for h in np.unique(hdg):
            sel = hdg == h
            X = self.at(float(h))
            for j in range(6):
                out[sel, j] = (np.interp(w[sel], self.omega, X[:, j].real)
                               + 1j * np.interp(w[sel], self.omega, X[:, j].imag))
        return out

    def only(self, heading: float) -> RaoTable:
        """A one-heading table at ``heading`` [deg] (interpolated as :meth:`at` does)."""
        h = float(_wrap_degrees(heading))
        return RaoTable(headings=[h], omega=self.omega, rao=self.at(h)[None],
                        reference_point=self.reference_point, meta=self.meta,
                        source=self.source)

    def to_data(self) -> dict:
        """Plain lists (JSON-able, exact floats) for shipping a table as data."""
        return {"headings": self.headings.tolist(), "omega": self.omega.tolist(),
                "rao_real": self.rao.real.tolist(), "rao_imag": self.rao.imag.tolist(),
                "reference_point": self.reference_point.tolist(), "source": self.source}

    @classmethod
    def from_data(cls, data: dict) -> RaoTable:
        rao = np.asarray(data["rao_real"], float) + 1j * np.asarray(data["rao_imag"], float)
        return cls(headings=data["headings"], omega=data["omega"], rao=rao,
                   reference_point=data["reference_point"], source=data.get("source", ""))


# ----------------------------------------------------------------------------------------
# Reading and writing tables
# ----------------------------------------------------------------------------------------

def read_rao_table(path: str | Path) -> RaoTable:
    """Read an RAO table CSV (see the module docstring). Raises :class:`RaoTableError`
    naming the file, line and column on any problem."""
    path = Path(path)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise RaoTableError(file, None, None, "file not found") from None
    except UnicodeDecodeError as exc:
        raise RaoTableError(file, None, None, f"not valid UTF-8 text: {exc}") from None
    except OSError as exc:
        raise RaoTableError(file, None, None, f"cannot read file: {exc.strerror}") from None
    meta: dict[str, str] = {}
    header: list[str] | None = None
    header_line = 0
    rows: list[tuple[int, list[float]]] = []
    for number, cells in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not cells or not "".join(cells).strip():
            continue
        if cells[0].lstrip().startswith("#"):
            key, sep, value = ",".join(cells).lstrip()[1:].partition("=")
            if sep:
                meta[key.strip()] = value.strip()
            continue
        if header is None:
            header = [c.strip() for c in cells]
            header_line = number
            _check_rao_header(file, number, header)
            continue
        if len(cells) != len(header):
            raise RaoTableError(file, number, None, f"the row has {len(cells)} cells but the "
                                f"header has {len(header)} columns")
        values = []
        for name, cell in zip(header, cells):
            try:
                x = float(cell)
            except ValueError:
                raise RaoTableError(file, number, name,
                                    f"{cell.strip()!r} is not a number") from None
            if not math.isfinite(x):
                raise RaoTableError(file, number, name, f"{cell.strip()!r}: values must be "
                                    "finite")
            if name.endswith("_amp") and x < 0.0:
                raise RaoTableError(file, number, name, f"{x!r}: an amplitude must not be "
                                    "negative")
            if name == "omega" and x <= 0.0:
                raise RaoTableError(file, number, name, f"{x!r}: frequencies must be > 0")
            values.append(x)
        rows.append((number, values))
    if header is None:
        raise RaoTableError(file, None, None, "no header row; expected the columns "
                            + ",".join(RAO_COLUMNS))
    if not rows:
        raise RaoTableError(file, header_line, None, "no data rows")
    col = {name: k for k, name in enumerate(header)}
    if "heading" not in col:
        if HEADING_KEY not in meta:
            raise RaoTableError(file, header_line, "heading", "no heading column and no "
                                f"'# {HEADING_KEY} = ...' line: the table's heading is "
                                "unknown")
        try:
            fixed = float(meta[HEADING_KEY])
        except ValueError:
            raise RaoTableError(file, None, None, f"# {HEADING_KEY} = {meta[HEADING_KEY]!r} "
                                "is not a number") from None
    reference = np.zeros(3)
    if REFERENCE_POINT_KEY in meta:
        try:
            reference = np.array([float(v) for v in meta[REFERENCE_POINT_KEY].split()])
        except ValueError:
            reference = np.zeros(0)
        if reference.shape != (3,) or not np.all(np.isfinite(reference)):
            raise RaoTableError(file, None, None, f"# {REFERENCE_POINT_KEY} = "
                                f"{meta[REFERENCE_POINT_KEY]!r}: expected three numbers "
                                "x y z [m]")
    groups: dict[float, list[tuple[int, list[float]]]] = {}
    for number, values in rows:
        h = float(_wrap_degrees(values[col["heading"]] if "heading" in col else fixed))
        groups.setdefault(h, []).append((number, values))
    headings = sorted(groups)
    omega = None
    rao = np.empty((len(headings), len(next(iter(groups.values()))), 6), dtype=complex)
    for i, h in enumerate(headings):
        group = groups[h]
        w = np.array([v[col["omega"]] for _, v in group])
        for k in range(1, w.size):
            if not w[k] > w[k - 1]:
                raise RaoTableError(file, group[k][0], "omega", f"{w[k]!r} is not above the "
                                    f"previous frequency {w[k - 1]!r} of heading {h:g}: "
                                    "frequencies must increase within a heading")
        if omega is None:
            omega = w
        elif w.size != omega.size or np.any(w != omega):
            bad = next((k for k in range(min(w.size, omega.size)) if w[k] != omega[k]),
                       min(w.size, omega.size) - 1)
            raise RaoTableError(file, group[min(bad, len(group) - 1)][0], "omega",
                                f"heading {h:g} has other frequencies ({w.size}) than heading "
                                f"{headings[0]:g} ({omega.size}); every heading needs the "
                                "same frequencies")
        for j, dof in enumerate(DOFS):
            amp = np.array([v[col[f"{dof}_amp"]] for _, v in group])
            phase = np.array([v[col[f"{dof}_phase"]] for _, v in group])
            rao[i, :, j] = amp * np.exp(1j * phase)
    return RaoTable(headings=headings, omega=omega, rao=rao, reference_point=reference,
                    meta=meta, source=file)


def _check_rao_header(file: str, line: int, header: list[str]) -> None:
    required = RAO_COLUMNS[1:]
    for name in header:
        if name not in RAO_COLUMNS:
            raise RaoTableError(file, line, name, "unknown column; expected "
                                + ",".join(RAO_COLUMNS))
        if header.count(name) > 1:
            raise RaoTableError(file, line, name, "column given twice")
    for name in required:
        if name not in header:
            raise RaoTableError(file, line, name, "missing column (required: "
                                + ",".join(required) + "; heading optional)")


def rao_table_text(table: RaoTable) -> str:
    """The table as CSV text (``%.10g``; amplitude and phase ``atan2``)."""
    meta = dict(table.meta)
    meta[REFERENCE_POINT_KEY] = " ".join("%.10g" % x for x in table.reference_point)
    meta.pop(HEADING_KEY, None)
    lines = [f"# {k} = {v}" for k, v in meta.items()]
    lines.append(",".join(RAO_COLUMNS))
    for i, h in enumerate(table.headings):
        for k, w in enumerate(table.omega):
            cells = ["%.10g" % h, "%.10g" % w]
            for x in table.rao[i, k]:
                cells += ["%.10g" % abs(x), "%.10g" % math.atan2(x.imag, x.real)]
            lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def write_rao_table(table: RaoTable, path: str | Path) -> Path:
    """Write ``table`` as CSV (see :func:`rao_table_text`), atomically."""
    path = Path(path)
    atomic_write_text(path, rao_table_text(table))
    return path


# ----------------------------------------------------------------------------------------
# Motion synthesis
# ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Vessel:
    """RAOs, the hang-off point ``hangoff`` (3,) [m, vessel axes from the RAO phase
    origin] and the vessel ``heading`` [deg]: its bow (+x) from global +x towards +y."""

    raos: RaoTable
    hangoff: tuple[float, float, float]
    heading: float = 0.0

    def rotation(self) -> tuple[float, float]:
        """(cos, sin) of the vessel heading (exactly (1, 0) at heading 0)."""
        if self.heading == 0.0:
            return 1.0, 0.0
        a = math.radians(self.heading)
        return math.cos(a), math.sin(a)

    def to_global(self, v: np.ndarray) -> np.ndarray:
        """Vessel-axes vectors (..., 3) in global components (``Rz(heading) v``)."""
        v = np.asarray(v, dtype=float)
        if self.heading == 0.0:
            return v.copy()
        c, s = self.rotation()
        out = v.copy()
        out[..., 0] = c * v[..., 0] - s * v[..., 1]
        out[..., 1] = s * v[..., 0] + c * v[..., 1]
        return out

    def phase_origin(self, hangoff_global) -> np.ndarray:
        """Mean global position of the RAO phase origin when the hang-off point's mean
        global position is ``hangoff_global`` [m]."""
        return np.asarray(hangoff_global, dtype=float) - self.to_global(self.hangoff)

    def relative_heading(self, direction) -> np.ndarray:
        """Vessel-relative headings [deg, in [0, 360)] of wave directions [rad, global]."""
        return _wrap_degrees(np.degrees(np.asarray(direction, dtype=float)) - self.heading)


def smooth_ramp(t, ramp: float) -> tuple[np.ndarray, np.ndarray]:
    """``f = s^3 (6 s^2 - 15 s + 10)``, ``s = min(t / ramp, 1)``, and ``df/dt`` [1/s];
    ``ramp`` [s] (0: no ramp, f = 1)."""
    t = np.asarray(t, dtype=float)
    if ramp <= 0.0:
        return np.ones_like(t), np.zeros_like(t)
    s = np.clip(t / ramp, 0.0, 1.0)
    f = s**3 * (6.0 * s**2 - 15.0 * s + 10.0)
    df = np.where(s < 1.0, 30.0 * s**2 * (s - 1.0) ** 2 / ramp, 0.0)
    return f, df


def rao_point_motion(vessel: Vessel, waves: WaveField, t, hangoff_global=(0.0, 0.0, 0.0),
                     ramp: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The 6-DOF motion (nt, 6) at the RAO reference point in vessel axes (surge, sway,
    heave [m], roll, pitch, yaw [rad]) and its time derivative at times ``t`` (nt,) [s],
    in ``waves`` (global frame), the vessel's mean position putting the hang-off point
    at ``hangoff_global``; ramped over ``ramp`` [s] (see the module docstring).
    Elementwise numpy only, so the result is bit-for-bit reproducible."""
    origin = vessel.phase_origin(hangoff_global)
    b = waves.direction
    phase = waves.phase + waves.k * (origin[0] * np.cos(b) + origin[1] * np.sin(b))
    X = vessel.raos.interpolate(waves.omega, vessel.relative_heading(b))  # (m, 6)
    c = waves.amplitude[:, None] * X * np.exp(1j * phase)[:, None]  # complex amplitudes
    t = np.asarray(t, dtype=float)
    x = np.zeros((t.size, 6))
    v = np.zeros((t.size, 6))
    for i in range(waves.n_components):
        theta = -waves.omega[i] * t
        cos_t, sin_t = np.cos(theta), np.sin(theta)
        re, im = c[i].real, c[i].imag  # Re(c e^{i theta}) = re cos - im sin
        x += cos_t[:, None] * re[None, :] - sin_t[:, None] * im[None, :]
        w = waves.omega[i]  # d/dt Re(c e^{-i w t}) = w (re sin + im cos)
        v += w * (sin_t[:, None] * re[None, :] + cos_t[:, None] * im[None, :])
    f, df = smooth_ramp(t, ramp)
    return f[:, None] * x, df[:, None] * x + f[:, None] * v


def hangoff_motion(vessel: Vessel, waves: WaveField, duration: float, dt: float,
                   hangoff_global=(0.0, 0.0, 0.0), ramp: float = 0.0,
                   source: str = "") -> TopMotion:
    """The hang-off point's motion table over ``[0, duration]`` [s], sampled every ``dt``
    [s] (``duration`` a whole number of ``dt``), about its mean global position
    ``hangoff_global`` [m] (see the module docstring for the kinematics)."""
    duration, dt = float(duration), float(dt)
    if not (dt > 0.0 and math.isfinite(dt) and duration > 0.0 and math.isfinite(duration)):
        raise ValueError(f"duration {duration!r} s and dt {dt!r} s must be positive")
    n = int(round(duration / dt))
    if n < 1 or abs(n * dt - duration) > 1e-9 * duration:
        raise ValueError(f"duration {duration!r} s is not a whole number of dt {dt!r} s")
    t = np.arange(n + 1) * dt
    x, xdot = rao_point_motion(vessel, waves, t, hangoff_global, ramp)
    r = np.asarray(vessel.hangoff, dtype=float) - vessel.raos.reference_point  # from it
    attitude, rates = x[:, 3:], xdot[:, 3:].copy()
    if vessel.heading != 0.0:
        attitude = attitude.copy()
        attitude[:, 2] += math.radians(vessel.heading)
    R = attitude_matrices(attitude)  # global attitude Rz(heading) R_v
    Rr = np.einsum("nij,j->ni", R, r)  # global components of R r
    omega = angular_velocity_from_euler_rates(attitude, rates)
    position = vessel.to_global(x[:, :3]) + Rr - vessel.to_global(r)
    mean = np.asarray(hangoff_global, dtype=float)
    if np.any(mean != 0.0):
        position = mean + position
    velocity = vessel.to_global(xdot[:, :3]) + np.cross(omega, Rr)
    return TopMotion(time=t, position=position, attitude=attitude, velocity=velocity,
                     angular_velocity=omega, source=source or "pipeline_fmu.vessel")


def response_spectrum(raos: RaoTable, heading: float, omega, Hs: float, Tp: float,
                      gamma: float = 3.3) -> np.ndarray:
    """One-sided response spectra (n, 6) [unit^2 s/rad] of the six dofs at the RAO
    reference point in a long-crested JONSWAP sea (:func:`~pipeline_fmu.waves.
    jonswap_spectrum`) from the vessel-relative ``heading`` [deg], at ``omega`` (n,)
    [rad/s]: ``S_j(w) = |X_j(w)|^2 S(w)`` with the wave spectrum per rad/s, ``S(w) =
    S(f) / (2 pi)``."""
    w = np.asarray(omega, dtype=float)
    S = jonswap_spectrum(w / (2.0 * math.pi), Hs, Tp, gamma) / (2.0 * math.pi)
    X = raos.interpolate(w, heading)
    return np.abs(X) ** 2 * S[:, None]
