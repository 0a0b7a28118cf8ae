"""What a step leaves behind when it cannot be made (direct ``Simulation`` / ``simulate``).

* Rollback: whatever goes wrong inside a step - an exception from the linear solver or
  from the model's equations, on the first Newton iteration or a later one, a Ctrl-C -
  the simulation's state is exactly what it was before (arrays, time, outputs), and the
  next step from it equals a fresh simulation's step bit for bit (same process: exact by
  construction). Generalized-alpha and explicit RK4.
* A top end below the seabed at the end of a step: the FMU refuses it with "below the
  seabed" (fmu/slave.py) and simulate() checks the motion table before it starts; the
  stepping API (Simulation.step) must refuse it too, as a StepFailure that leaves the state
  unchanged.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu.integrators import StepFailure
from pipeline_fmu.integrators.generalized_alpha import NO_CONVERGENCE
from pipeline_fmu.motion import MotionError, TopMotion, TopState
from pipeline_fmu.scene import load_scene
from pipeline_fmu.simulation import Simulation, simulate
from pipeline_fmu.statics import solve_statics

ROOT = Path(__file__).resolve().parents[1]
RISER = ROOT / "models" / "scr_1000m.toml"


@functools.lru_cache(maxsize=None)
def riser():
    scene = load_scene(RISER)
    return scene, solve_statics(scene, bodies=20)


def heave_target(sim: Simulation, t: float) -> TopState:
    """The top end 0.2 m up at t (a small, smooth heave)."""
    z = 0.2 * math.sin(0.5 * t)
    return TopState(sim.statics.positions[0] + [0.0, 0.0, z], np.eye(3),
                    np.array([0.0, 0.0, 0.1 * math.cos(0.5 * t)]), np.zeros(3))


def snapshot(sim: Simulation) -> dict:
    st = sim.state
    return {"r": st.cfg.r.copy(), "R": st.cfg.R.copy(), "vel": st.vel.copy(),
            "acc": st.acc.copy(), "t": st.t,
            "ga_acc": None if getattr(st, "ga_acc", None) is None else st.ga_acc.copy(),
            "tension": sim.outputs().tension.copy(), "top_force": sim.top_force.copy()}


def assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if a[k] is None or b[k] is None:
            assert a[k] is None and b[k] is None, k
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


class Boom(Exception):
    """An error nobody expects (a bug, a library failure)."""


class Failing:
    """Wraps a callable; raises ``exc`` on its ``at``-th call. With ``first`` the first call
    returns ``first`` instead of calling through (a compiled Newton that reports no
    convergence, so that the integrator halves the step and calls it again)."""

    def __init__(self, fn, at: int, exc: BaseException, first=None):
        self.fn, self.at, self.exc, self.calls, self.first = fn, at, exc, 0, first

    def __call__(self, *args, **kwargs):
        self.calls += 1
        if self.calls == self.at:
            raise self.exc
        if self.calls == 1 and self.first is not None:
            return self.first
        return self.fn(*args, **kwargs)


# Generalized-alpha makes a step's whole Newton in one compiled call per substep
# (GeneralizedAlpha._single -> ga_newton; no Python between its iterations): "newton" fails
# that call, the first one, or (after a first call reporting no convergence, so the step
# is halved) the one after the first half-step has already succeeded into the
# integrator's buffers. Explicit RK4 makes 5 linear solves and 5 evaluations of the
# equations: "later" is the last.

ROLLBACK = {
    # name: (integrator, where, call number, exception)
    "ga_newton_first": ("generalized-alpha", "newton", 1, Boom("compiled Newton")),
    "ga_newton_after_half_step": ("generalized-alpha", "newton", 3,
                                  FloatingPointError("overflow")),
    "ga_memory_after_half_step": ("generalized-alpha", "newton", 3, MemoryError()),
    "ga_ctrl_c": ("generalized-alpha", "newton", 2, KeyboardInterrupt()),
    "explicit_solver": ("explicit", "solver", 2, Boom("linear solver")),
    "explicit_terms_later": ("explicit", "terms", 5, ZeroDivisionError("division")),
}


def make(integrator: str) -> Simulation:
    scene, statics = riser()
    if integrator == "explicit":
        est = Simulation(scene, bodies=20, integrator="explicit",
                         statics=statics).integrator.dt_estimate
        return Simulation(scene, bodies=20, integrator="explicit", statics=statics,
                          dt=0.5 * est)
    return Simulation(scene, bodies=20, statics=statics, dt=0.1)


@pytest.mark.parametrize("case", sorted(ROLLBACK))
def test_rollback_after_an_unexpected_exception(case):
    integrator, where, at, exc = ROLLBACK[case]
    sim, fresh = make(integrator), make(integrator)
    h = sim.dt
    for s in (sim, fresh):  # one good step first: the state is not the static one
        s.step(0.0, h, heave_target(s, h))
    before = snapshot(sim)
    if where == "solver":
        solver = sim.integrator.solver
        failing = Failing(solver.solve, at, exc)
        wrapper = type("FailingSolver", (), {"solve": staticmethod(failing),
                                            "name": solver.name})()
        sim.integrator.solver = wrapper
    elif where == "newton":
        failing = Failing(sim.integrator._single, at, exc,
                          first=NO_CONVERGENCE if at > 1 else None)
        sim.integrator._single = failing
    else:
        failing = Failing(sim.dyn.terms, at, exc)
        sim.dyn.terms = failing
    with pytest.raises(type(exc)):
        sim.step(h, h, heave_target(sim, 2 * h))
    assert failing.calls == at  # it failed where the table says, inside the step
    if where == "solver":
        sim.integrator.solver = solver
    elif where == "newton":
        del sim.integrator._single  # back to the method
    else:
        del sim.dyn.terms  # back to the method
    sim._outputs = None  # recompute the outputs from the state (not a cached copy)
    assert_same(snapshot(sim), before)
    # and the simulation goes on exactly as one that never failed
    a = sim.step(h, h, heave_target(sim, 2 * h))
    b = fresh.step(h, h, heave_target(fresh, 2 * h))
    assert a.newton_iterations == b.newton_iterations
    assert_same(snapshot(sim), snapshot(fresh))


# ----------------------------------------------------------------------------- seabed
@functools.lru_cache(maxsize=None)
def near_seabed():
    """The riser's pipe as a short line in 100 m of water, top end 5 m above the seabed
    (node 0 the lowest point), bottom end 30 m above it; 12 bodies."""
    scene = load_scene(RISER)
    chord = math.hypot(60.0, 25.0)
    scene = dataclasses.replace(
        scene, environment=dataclasses.replace(scene.environment, water_depth=100.0),
        top=dataclasses.replace(scene.top, position=(0.0, 0.0, -95.0)),
        bottom=dataclasses.replace(scene.bottom, position=(60.0, 0.0, -70.0)),
        sections=(dataclasses.replace(scene.sections[0], length=1.03 * chord),),
        discretisation=dataclasses.replace(scene.discretisation, bodies=12))
    return scene, solve_statics(scene)


def lowering(sim: Simulation, z_end: float, steps: int, dt: float) -> list[TopState]:
    """Top targets taking the top end straight down to z = ``z_end`` in ``steps`` equal
    steps of ``dt``."""
    r0 = sim.statics.positions[0]
    drop = r0[2] - z_end
    v = np.array([0.0, 0.0, -drop / (steps * dt)])
    return [TopState(r0 - [0.0, 0.0, drop * (i + 1) / steps], np.eye(3), v, np.zeros(3))
            for i in range(steps)]


@pytest.mark.parametrize("below", [1.0, 5.0])
def test_top_end_below_the_seabed_is_refused(below):
    scene, statics = near_seabed()
    seabed = -scene.environment.water_depth
    sim = Simulation(scene, statics=statics, dt=0.5)
    for i, top in enumerate(lowering(sim, seabed + 0.5, 9, 0.5)):  # to 0.5 m above it
        sim.step(0.5 * i, 0.5, top)
    assert sim.positions[0, 2] == pytest.approx(seabed + 0.5, abs=1e-9)
    before = snapshot(sim)
    under = TopState(sim.positions[0] - [0.0, 0.0, 0.5 + below], np.eye(3),
                     np.array([0.0, 0.0, -(0.5 + below) / 0.5]), np.zeros(3))
    with pytest.raises(StepFailure, match="below the seabed"):
        sim.step(0.5 * 9, 0.5, under)
    sim._outputs = None
    assert_same(snapshot(sim), before)


def test_top_end_down_to_the_seabed_is_fine():
    """The counterpart that holds today: lowered to 1 m above the seabed the line follows
    (top node on the target, finite tension), so the refusal above is about the seabed."""
    scene, statics = near_seabed()
    seabed = -scene.environment.water_depth
    sim = Simulation(scene, statics=statics, dt=0.5)
    for i, top in enumerate(lowering(sim, seabed + 1.0, 10, 0.5)):
        sim.step(0.5 * i, 0.5, top)
    assert sim.positions[0, 2] == pytest.approx(seabed + 1.0, abs=1e-9)
    assert np.all(np.isfinite(sim.outputs().tension))
    assert sim.outputs().tension[0] < 10.0 * statics.top_tension


def test_simulate_refuses_a_motion_below_the_seabed():
    """simulate() checks the table against the seabed before it starts (the top 1 m below
    it at t = 5 s): a MotionError naming the column, the first sample below and the
    seabed, not a failed step."""
    scene, statics = near_seabed()
    seabed = -scene.environment.water_depth
    z0 = statics.positions[0]
    t = np.linspace(0.0, 6.0, 61)
    drop = (z0[2] - seabed + 1.0) * np.clip(t / 5.0, 0.0, 1.0)  # 1 m below at t = 5 s
    pos = np.tile(z0, (t.size, 1))
    pos[:, 2] -= drop
    zero = np.zeros_like(pos)
    motion = TopMotion(t, pos, zero, np.gradient(pos, t, axis=0), zero, source="lowering")
    first = t[np.argmax(pos[:, 2] < seabed)]
    with pytest.raises(MotionError, match="below the seabed") as info:
        simulate(scene, motion, 6.0, dt=0.5, statics=statics)
    msg = str(info.value)
    assert "top.z" in msg and f"t = {first:g} s" in msg and f"{seabed:g}" in msg, msg
