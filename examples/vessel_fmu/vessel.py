"""BargeVessel: a small FMI 2.0 co-simulation vessel for the pipe FMU (pythonfmu slave).

Outputs the pose and velocity of the riser hang-off point on a 100 m box barge with exactly
the pipe FMU's top-end input names::

    top.x top.y top.z top.roll top.pitch top.yaw          [m, rad]
    top.vx top.vy top.vz top.wx top.wy top.wz             [m/s, rad/s]

(global frame, z up; roll/pitch/yaw intrinsic z-y-x; spatial angular velocity; see
``pipeline_fmu/motion.py``). The motion is the committed RAO time series
``barge_jonswap_hs3_tp9.csv`` (1800 s at 0.1 s, JONSWAP Hs 3 m Tp 9 s, made by
``examples/barge_motion.py``), bundled in the FMU's resources and interpolated exactly as
``pipeline_fmu.motion.TopMotion`` does: cubic Hermite with the velocity columns as end slopes
(positions), with the Euler rates of the angular velocity as end slopes (angles), the sample
itself at a sample time. A step that would end after the last sample (1800 s) is refused:
``do_step`` returns False, which pythonfmu reports as fmi2Discard with the terminate flag
set (fmpy then stops at the table's end).

Optional two-way coupling (parameter ``coupling.enabled``, default false): Real inputs
``top.fx top.fy top.fz`` [N] are the force of the pipe on the vessel. The barge answers
the vertical force with a linear heave oscillator

    m zeta'' + b zeta' + c zeta = top.fz(t) - top.fz(t0)

(``coupling.mass`` = barge mass + heave added mass at the heave natural frequency,
``coupling.damping`` = BEM radiation damping there, ``coupling.stiffness`` = rho g A_wp;
defaults from the ``#`` header of the bundled ``barge_raos.csv``), driven by the vertical
force *relative to its value at the first communication point* t0, so that the static pipe
weight does not sink the barge. zeta and zeta' are added to ``top.z`` and ``top.vz`` (the
heave of the hang-off point; the pitch and roll responses to the pipe force are neglected)
and are also the outputs ``coupling.heave`` / ``coupling.heave_rate``. The input is held
constant over each communication step and the oscillator is advanced by the exact
zero-order-hold solution (matrix exponential), so a constant force change F settles to
exactly zeta = F / c. ``top.fx`` and ``top.fy`` are accepted (so that a master can connect
all three force outputs of the pipe) but do not act.
"""
from __future__ import annotations

import cmath
import math
from pathlib import Path

import numpy as np
from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

MOTION_FILE = "barge_jonswap_hs3_tp9.csv"
RAO_FILE = "barge_raos.csv"

POSE = ("top.x", "top.y", "top.z", "top.roll", "top.pitch", "top.yaw")
RATES = ("top.vx", "top.vy", "top.vz", "top.wx", "top.wy", "top.wz")
FORCES = ("top.fx", "top.fy", "top.fz")
_TWO_PI = 2.0 * math.pi


def _find(resources: str | None, name: str) -> Path:
    """A bundled resource file; next to this script (or in ../data) when run unpacked."""
    here = Path(__file__).resolve().parent
    for folder in ([Path(resources)] if resources else []) + [here, here.parent / "data"]:
        path = folder / name
        if path.is_file():
            return path
    raise FileNotFoundError(f"{name} not found in the FMU resources ({resources})")


def read_rao_meta(path: Path) -> dict[str, str]:
    """The ``# key = value`` header lines of the RAO table."""
    meta = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        key, sep, value = line[1:].partition("=")
        if sep:
            meta[key.strip()] = value.strip()
    return meta


class MotionTable:
    """The hang-off motion CSV with TopMotion's Hermite interpolation (numpy only)."""

    def __init__(self, path: Path):
        with open(path, encoding="utf-8") as fh:
            header = [c.strip() for c in fh.readline().split(",")]
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        col = {name: data[:, k] for k, name in enumerate(header)}
        self.time = col["time"]
        self.position = np.column_stack([col[c] for c in POSE[:3]])
        self.attitude = np.column_stack([col[c] for c in POSE[3:]])
        self.velocity = np.column_stack([col[c] for c in RATES[:3]])
        self.omega = np.column_stack([col[c] for c in RATES[3:]])
        self.rates = np.array([_euler_rates(a, w) for a, w in zip(self.attitude, self.omega)])

    @property
    def start(self) -> float:
        return float(self.time[0])

    @property
    def stop(self) -> float:
        return float(self.time[-1])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """position, attitude, velocity, angular velocity at time t (inside the table)."""
        time = self.time
        i = int(np.searchsorted(time, t, side="right")) - 1
        i = min(max(i, 0), time.size - 2)
        t0, t1 = float(time[i]), float(time[i + 1])
        for k, tk in ((i, t0), (i + 1, t1)):
            if t == tk:
                return (self.position[k].copy(), self.attitude[k].copy(),
                        self.velocity[k].copy(), self.omega[k].copy())
        h = t1 - t0
        s = (t - t0) / h
        pos, vel = _hermite(s, h, self.position[i], self.position[i + 1] - self.position[i],
                            self.velocity[i], self.velocity[i + 1])
        a0 = self.attitude[i]
        delta = np.mod(self.attitude[i + 1] - a0 + math.pi, _TWO_PI) - math.pi
        att, att_rate = _hermite(s, h, a0, delta, self.rates[i], self.rates[i + 1])
        return pos, att, vel, _angular_velocity(att, att_rate)


# A copy of pipeline_fmu.motion.hermite (and, below, of its Euler-rate conversions): the
# vessel FMU bundles this one file and runs on numpy alone, without pipeline_fmu installed.
# tests/test_vessel_fmu.py checks that it interpolates as pipeline_fmu.motion.TopMotion does.
def _hermite(s, h, x0, dx, v0, v1):
    one = 1.0 - s
    h01 = s * s * (3.0 - 2.0 * s)
    h10 = s * one * one
    h11 = s * s * (s - 1.0)
    d01 = 6.0 * s * one
    d10 = one * (1.0 - 3.0 * s)
    d11 = s * (3.0 * s - 2.0)
    return x0 + h01 * dx + h * (h10 * v0 + h11 * v1), d01 * dx / h + d10 * v0 + d11 * v1


def _angular_velocity(a, r):
    cp, sp = math.cos(a[1]), math.sin(a[1])
    cy, sy = math.cos(a[2]), math.sin(a[2])
    return np.array([cy * cp * r[0] - sy * r[1], sy * cp * r[0] + cy * r[1], -sp * r[0] + r[2]])


def _euler_rates(a, w):
    cp, sp = math.cos(a[1]), math.sin(a[1])
    cy, sy = math.cos(a[2]), math.sin(a[2])
    droll = (cy * w[0] + sy * w[1]) / cp
    return np.array([droll, -sy * w[0] + cy * w[1], w[2] + sp * droll])


def heave_zoh(m: float, b: float, c: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold step of m x'' + b x' + c x = u over h: [x, x'] <- Phi [x, x']
    + Gamma u, with Phi = exp(A h), Gamma = A^-1 (Phi - I) [0, 1/m] (Cayley-Hamilton:
    exp(A h) = e^{sigma h} ((cosh(mu h) - sigma sinh(mu h)/mu) I + sinh(mu h)/mu A),
    sigma = -b/(2m), mu^2 = sigma^2 - c/m)."""
    A = np.array([[0.0, 1.0], [-c / m, -b / m]])
    sigma = -b / (2.0 * m)
    mu = cmath.sqrt(sigma * sigma - c / m)
    z = mu * h
    if abs(z) < 1e-4:
        sinhc = h * (1.0 + z * z / 6.0 + z**4 / 120.0)  # sinh(mu h) / mu
        cosh = 1.0 + z * z / 2.0 + z**4 / 24.0
    else:
        sinhc = cmath.sinh(z) / mu
        cosh = cmath.cosh(z)
    e = math.exp(sigma * h)
    p = (e * (cosh - sigma * sinhc)).real
    q = (e * sinhc).real
    Phi = p * np.eye(2) + q * A
    A_inv = np.array([[-b / c, -m / c], [1.0, 0.0]])  # inverse of A
    Gamma = A_inv @ (Phi - np.eye(2)) @ np.array([0.0, 1.0 / m])
    return Phi, Gamma


class BargeVessel(Fmi2Slave):
    author = "pipeline_fmu examples"
    description = ("Barge hang-off point motion (RAO time series, JONSWAP Hs 3 m Tp 9 s) for "
                   "the pipe FMU's top end, with an optional linear heave response to the "
                   "pipe's vertical force")
    license = "MIT"
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1800.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._table = MotionTable(_find(self.resources, MOTION_FILE))
        meta = read_rao_meta(_find(self.resources, RAO_FILE))
        self._values: dict[str, float] = {name: 0.0 for name in POSE + RATES + FORCES}
        self._values["coupling.heave"] = 0.0
        self._values["coupling.heave_rate"] = 0.0
        self.coupling_enabled = False
        self.coupling_mass = float(meta["mass_kg"]) + float(meta["heave_added_mass_kg"])
        self.coupling_damping = float(meta["heave_damping_Ns_per_m"])
        self.coupling_stiffness = (float(meta["rho"]) * float(meta["g"])
                                   * float(meta["waterplane_area_m2"]))
        self._start_time = self._table.start
        self._fz_ref: float | None = None
        self._heave = np.zeros(2)
        self._zoh: dict[float, tuple[np.ndarray, np.ndarray]] = {}

        for name, desc in zip(POSE + RATES, (
                "hang-off point x (global)", "hang-off point y (global)",
                "hang-off point z (global, z up)", "roll (intrinsic z-y-x)",
                "pitch (intrinsic z-y-x)", "yaw (intrinsic z-y-x)",
                "hang-off point velocity x", "hang-off point velocity y",
                "hang-off point velocity z", "spatial angular velocity x",
                "spatial angular velocity y", "spatial angular velocity z")):
            self._register_value(name, Fmi2Causality.output, Fmi2Variability.continuous, desc)
        self._register_value("coupling.heave", Fmi2Causality.output,
                             Fmi2Variability.continuous,
                             "heave response to the pipe force change (0 if coupling off)")
        self._register_value("coupling.heave_rate", Fmi2Causality.output,
                             Fmi2Variability.continuous, "rate of coupling.heave")
        for name, axis in zip(FORCES, "xyz"):
            self._register_value(name, Fmi2Causality.input, Fmi2Variability.continuous,
                                 f"force of the pipe on the vessel, {axis} (global)"
                                 + ("; only fz acts (heave coupling)" if axis == "z" else
                                    "; not used"), settable=True)
        self.register_variable(Boolean(
            "coupling.enabled", causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed,
            description="two-way coupling: heave response to top.fz - top.fz(t0)",
            getter=lambda: self.coupling_enabled,
            setter=lambda v: setattr(self, "coupling_enabled", bool(v))))
        for name, attr, desc in (
                ("coupling.mass", "coupling_mass", "barge mass + heave added mass"),
                ("coupling.damping", "coupling_damping", "heave damping"),
                ("coupling.stiffness", "coupling_stiffness",
                 "heave hydrostatic stiffness rho g A_wp")):
            self.register_variable(Real(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=desc, getter=lambda a=attr: getattr(self, a),
                setter=lambda v, a=attr: setattr(self, a, float(v))))
        self._update_outputs(self._start_time)

    # -- helpers ------------------------------------------------------------------------
    def _register_value(self, name, causality, variability, description, settable=False):
        setter = (lambda v, n=name: self._values.__setitem__(n, float(v))) if settable else None
        self.register_variable(Real(name, causality=causality, variability=variability,
                                    description=description,
                                    getter=lambda n=name: self._values[n], setter=setter))

    def _update_outputs(self, t: float) -> None:
        pos, att, vel, omega = self._table.at(t)
        if self.coupling_enabled:
            pos[2] += self._heave[0]
            vel[2] += self._heave[1]
        for k, name in enumerate(POSE[:3]):
            self._values[name] = float(pos[k])
        for k, name in enumerate(POSE[3:]):
            self._values[name] = float(att[k])
        for k, name in enumerate(RATES[:3]):
            self._values[name] = float(vel[k])
        for k, name in enumerate(RATES[3:]):
            self._values[name] = float(omega[k])
        on = self.coupling_enabled
        self._values["coupling.heave"] = float(self._heave[0]) if on else 0.0
        self._values["coupling.heave_rate"] = float(self._heave[1]) if on else 0.0

    # -- FMI ----------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time, tolerance):
        self._start_time = float(start_time)

    def exit_initialization_mode(self):
        t = self._start_time
        if not (self._table.start <= t <= self._table.stop):
            self.log(f"start time {t} s is outside the motion table "
                     f"[{self._table.start}, {self._table.stop}] s", Fmi2Status.error)
            raise ValueError("start time outside the motion table")
        if self.coupling_enabled and not (self.coupling_mass > 0.0
                                          and self.coupling_stiffness > 0.0
                                          and self.coupling_damping >= 0.0):
            self.log("coupling.mass and coupling.stiffness must be positive and "
                     "coupling.damping non-negative", Fmi2Status.error)
            raise ValueError("bad coupling parameters")
        self._fz_ref = None
        self._heave = np.zeros(2)
        self._update_outputs(t)

    def do_step(self, current_time, step_size):
        t_new = current_time + step_size
        if t_new > self._table.stop + 1e-9 * max(1.0, abs(self._table.stop)):
            self.log(f"t = {t_new} s is past the end of the motion table "
                     f"({self._table.stop} s)", Fmi2Status.error)
            return False
        t_new = min(t_new, self._table.stop)
        if self.coupling_enabled:
            fz = self._values["top.fz"]
            if self._fz_ref is None:
                self._fz_ref = fz  # the vertical force at the first communication point
            key = float(step_size)
            if key not in self._zoh:
                if len(self._zoh) > 64:
                    self._zoh.clear()
                self._zoh[key] = heave_zoh(self.coupling_mass, self.coupling_damping,
                                           self.coupling_stiffness, key)
            Phi, Gamma = self._zoh[key]
            self._heave = Phi @ self._heave + Gamma * (fz - self._fz_ref)
        self._update_outputs(t_new)
        return True
