"""The planar reduction (pipeline_fmu.plane, pipeline_fmu.tmm.planar): 3 unknowns per node
for a scene in one vertical plane.

* The reduced solve against an independent dense oracle (numpy, the full 6-DOF equations
  with the boundary rows assembled here) on random planar systems in random vertical
  planes, with every end type's basis; its out-of-plane increments are zero.
* Statics of scr_1000m and jlay_500m, also turned into a vertical plane that is not x-z:
  planar equals 3-D to 1e-8 (positions, tensions, bending moments, relative to their
  largest value), and the turned scenes equal the original ones.
* 20 s of dynamics under the 2 m / 10 s heave at 30 bodies: planar equals 3-D to 1e-8.
* Non-planar scenes (current, point load, tensioner axis, waves) and motions: detected
  under "auto", an error under "on" (SceneError naming discretisation.planar; ValueError
  for a motion table; StepFailure for a step).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu import load_scene, solve_statics
from pipeline_fmu.integrators import StepFailure
from pipeline_fmu.motion import TopMotion, TopState, load_motion
from pipeline_fmu.plane import motion_is_planar, planar_normal, scene_plane
from pipeline_fmu.rotations import euler_zyx, frame_from_axis
from pipeline_fmu.scene import SceneError, scene_from_dict
from pipeline_fmu.simulation import Simulation, simulate
from pipeline_fmu.tmm import ChainSystem, NotPlanarError, PlanarTMM, RiccatiTMM
from pipeline_fmu.tmm.planar import plane_basis, reduce_end, reduce_system
from pipeline_fmu.tmm.riccati import riccati_kernel

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
HEAVE = ROOT / "examples" / "data" / "heave_2m_10s.csv"
TOL = 1e-8


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| relative to max |b|."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


# ---------------------------------------------------------------------------------------
# (4) the reduced solve on random planar systems, against a dense oracle
# ---------------------------------------------------------------------------------------

def dense_oracle(s: ChainSystem) -> np.ndarray:
    """Solve the full 6-DOF equations densely: node equations sum_k K_k x - r + S x - s = 0,
    at each end rotated into its local basis, prescribed rows replaced by E^T x = val."""
    nb = s.Kb.shape[0]
    n = 6 * (nb + 1)
    A = np.zeros((n, n))
    b = np.zeros(n)
    for k in range(nb):
        A[6 * k:6 * k + 12, 6 * k:6 * k + 12] += s.Kb[k]
        b[6 * k:6 * k + 12] += s.rb[k]
    for k in range(nb + 1):
        A[6 * k:6 * k + 6, 6 * k:6 * k + 6] += s.Sn[k]
        b[6 * k:6 * k + 6] += s.sn[k]
    for node, E, fix, val in ((0, s.E0, s.fix0, s.val0), (nb, s.EN, s.fixN, s.valN)):
        rows = slice(6 * node, 6 * node + 6)
        A[rows] = E.T @ A[rows]
        b[rows] = E.T @ b[rows]
        for c in np.flatnonzero(fix):
            A[6 * node + c] = 0.0
            A[6 * node + c, rows] = E[:, c]
            b[6 * node + c] = val[c]
    return np.linalg.solve(A, b).reshape(nb + 1, 6)


def out_of_plane_basis(normal: np.ndarray) -> np.ndarray:
    """(6,3): translation along n, rotations about h and z."""
    T = plane_basis(normal)
    U = np.zeros((6, 3))
    U[:3, 0] = normal
    U[3:, 1] = T[:3, 0]
    U[3:, 2] = T[:3, 1]
    return U


def end_basis(kind: str, normal: np.ndarray, rng) -> tuple[np.ndarray, np.ndarray]:
    """(E, fix) of an end type with its directions in/out of the plane like the real ones
    (pinned: rotations along the node frame, tangent in the plane; tensioner: its axis)."""
    T = plane_basis(normal)
    ang = rng.uniform(0, 2 * np.pi)
    tangent = np.cos(ang) * T[:3, 0] + np.sin(ang) * T[:3, 1]
    Rt = frame_from_axis(tangent, normal)
    E = np.eye(6)
    fix = {"clamped": [1, 1, 1, 1, 1, 1], "pinned": [1, 1, 1, 1, 0, 0],
           "flexjoint": [1, 1, 1, 0, 0, 0], "tensioner": [0, 1, 1, 1, 1, 1],
           "free": [0, 0, 0, 0, 0, 0]}[kind]
    if kind == "pinned":
        E[3:, 3:] = Rt
    elif kind == "tensioner":
        E[:3, :3] = Rt
        E[3:, 3:] = Rt
    return E, np.array(fix, bool)


def random_planar_system(nb: int, normal: np.ndarray, top: str, bottom: str, seed: int
                         ) -> ChainSystem:
    """A ChainSystem whose in-plane and out-of-plane parts decouple (random, well
    conditioned, not symmetric) with in-plane right-hand sides and prescribed values."""
    rng = np.random.default_rng(seed)
    T = plane_basis(normal)
    U = out_of_plane_basis(normal)
    Tb = np.zeros((12, 6))
    Ub = np.zeros((12, 6))
    Tb[:6, :3], Tb[6:, 3:] = T, T
    Ub[:6, :3], Ub[6:, 3:] = U, U
    Kb = np.empty((nb, 12, 12))
    rb = np.empty((nb, 12))
    for k in range(nb):
        # a "beam-like" reduced block: stiffness [[K, -K], [-K, K]] plus a random part
        for P in (Tb, Ub):
            G = rng.standard_normal((6, 6))
            base = G @ G.T + 6 * np.eye(6)
            Kr = np.block([[base[:3, :3], -base[:3, :3]], [-base[:3, :3], base[:3, :3]]])
            Kr += 0.3 * rng.standard_normal((6, 6)) + 2.0 * np.eye(6)
            if P is Tb:
                Kb[k] = P @ Kr @ P.T
            else:
                Kb[k] += P @ Kr @ P.T
        rb[k] = Tb @ rng.standard_normal(6)
    Sn = np.empty((nb + 1, 6, 6))
    sn = np.empty((nb + 1, 6))
    for k in range(nb + 1):
        Sn[k] = T @ np.diag(rng.uniform(0, 1, 3)) @ T.T + U @ np.diag(rng.uniform(0, 1, 3)) @ U.T
        sn[k] = T @ rng.standard_normal(3)
    ends = []
    for kind in (top, bottom):
        E, fix = end_basis(kind, normal, rng)
        val = E.T @ (T @ rng.standard_normal(3))  # the local components of an in-plane move
        val[~fix] = rng.standard_normal(int((~fix).sum()))  # ignored by every solver
        ends.append((E, fix, val))
    (E0, f0, v0), (EN, fN, vN) = ends
    return ChainSystem(Kb=Kb, rb=rb, Sn=Sn, sn=sn, E0=E0, fix0=f0, val0=v0,
                       EN=EN, fixN=fN, valN=vN)


END_PAIRS = [("pinned", "pinned"), ("tensioner", "pinned"), ("clamped", "free"),
             ("flexjoint", "clamped"), ("free", "pinned"), ("pinned", "flexjoint")]


@pytest.mark.parametrize("top,bottom", END_PAIRS)
@pytest.mark.parametrize("seed", [0, 1])
def test_reduced_solve_matches_dense_oracle(top, bottom, seed):
    rng = np.random.default_rng(100 + seed)
    for normal in (np.array([0.0, -1.0, 0.0]),
                   np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a), 0.0])):
        s = random_planar_system(12, normal, top, bottom, seed)
        ref = dense_oracle(s)
        sol = PlanarTMM(normal).solve(s)
        assert rel(sol.x, ref) < 1e-11
        assert rel(RiccatiTMM().solve(s).x, ref) < 1e-11
        assert sol.backward_error < 1e-14  # of the full 6-DOF system
        # out-of-plane increments: zero (exactly when the plane is x-z)
        oop = sol.x @ out_of_plane_basis(normal)
        if normal[0] == 0.0:
            assert np.all(oop == 0.0)
        else:
            assert np.max(np.abs(oop)) <= 1e-15 * np.max(np.abs(sol.x))
        # the fused 3-DOF kernel equals the generic Riccati kernel on the reduced arrays
        T = plane_basis(normal)
        Kr, rr, Sr, sr = reduce_system(s.Kb, s.rb, s.Sn, s.sn, T)
        (E0, f0, v0), (EN, fN, vN) = (reduce_end(s.E0, s.fix0, s.val0, T),
                                      reduce_end(s.EN, s.fixN, s.valN, T))
        y = riccati_kernel(Kr, rr, Sr, sr, E0, f0, v0, EN, fN, vN)
        assert rel(sol.x, y @ T.T) < 1e-12
        # the interface forces of the full system are available as for any solver
        assert rel(sol.F[:-1], RiccatiTMM().solve(s).F[:-1]) < 1e-10


def test_non_planar_end_conditions_are_refused():
    normal = np.array([0.0, 1.0, 0.0])
    s = random_planar_system(5, normal, "pinned", "pinned", 3)
    moved = dataclasses.replace(s, val0=s.val0 + np.array([0, 1e-3, 0, 0, 0, 0]))
    with pytest.raises(NotPlanarError, match="prescribed motion leaves the plane"):
        PlanarTMM(normal).solve(moved)
    E = s.EN.copy()
    E[:3, :3] = euler_zyx(0.0, 0.0, 0.3)  # a tensioner basis turned about z, out of plane
    bad = dataclasses.replace(s, EN=E, fixN=np.array([0, 1, 1, 1, 1, 1], bool))
    with pytest.raises(NotPlanarError, match="mix in-plane and out-of-plane"):
        PlanarTMM(normal).solve(bad)


# ---------------------------------------------------------------------------------------
# (1) statics: planar equals 3-D, also in a turned plane
# ---------------------------------------------------------------------------------------

def turned(scene, angle: float):
    """The scene turned by ``angle`` [rad] about the vertical through the origin."""
    Rz = euler_zyx(0.0, 0.0, angle)
    turn = lambda v: None if v is None else tuple(float(c) for c in Rz @ np.asarray(v))  # noqa: E731
    env = scene.environment
    return dataclasses.replace(
        scene,
        top=dataclasses.replace(scene.top, position=turn(scene.top.position),
                                axis=turn(scene.top.axis)),
        bottom=dataclasses.replace(scene.bottom, position=turn(scene.bottom.position),
                                   axis=turn(scene.bottom.axis)),
        environment=dataclasses.replace(
            env, current_velocities=tuple(turn(v) for v in env.current_velocities)),
        point_loads=tuple(dataclasses.replace(p, force=turn(p.force), moment=turn(p.moment))
                          for p in scene.point_loads)), Rz


@pytest.fixture(scope="module")
def statics_pairs():
    out = {}
    for name in ("scr_1000m", "jlay_500m"):
        base = load_scene(MODELS / f"{name}.toml")
        for angle in (0.0, 0.7):
            scene, Rz = turned(base, angle)
            out[name, angle] = (solve_statics(scene, planar="on"),
                                solve_statics(scene, planar="off"), Rz)
    return out


@pytest.mark.parametrize("name", ["scr_1000m", "jlay_500m"])
@pytest.mark.parametrize("angle", [0.0, 0.7])
def test_statics_planar_equals_3d(statics_pairs, name, angle):
    p, f, Rz = statics_pairs[name, angle]
    assert p.planar and not f.planar
    assert p.solver == "riccati-planar" and f.solver == "riccati"
    errs = {"positions": rel(p.positions, f.positions), "tension": rel(p.tension, f.tension),
            "bending_moment": rel(p.bending_moment, f.bending_moment),
            "interface_force": rel(p.interface_force, f.interface_force)}
    print(f"\n{name} turned {np.degrees(angle):.0f} deg, planar vs 3-D:",
          {k: f"{v:.1e}" for k, v in errs.items()})
    assert max(errs.values()) < TOL, errs
    # the turned scene is the original one turned
    p0 = statics_pairs[name, 0.0][0]
    assert rel(p.positions @ Rz, p0.positions) < TOL
    assert rel(p.tension, p0.tension) < TOL
    assert rel(p.bending_moment, p0.bending_moment) < TOL


def test_auto_is_planar_for_the_bundled_planar_scenes():
    scene = load_scene(MODELS / "scr_1000m.toml")
    assert scene.discretisation.planar == "auto"
    assert solve_statics(scene, bodies=20).planar
    assert not solve_statics(scene, bodies=20, solver="banded").planar  # only riccati reduces
    with pytest.raises(ValueError, match="needs the riccati solver"):
        solve_statics(scene, bodies=20, solver="banded", planar="on")


# ---------------------------------------------------------------------------------------
# (2) dynamics: planar equals 3-D
# ---------------------------------------------------------------------------------------

def test_dynamics_planar_equals_3d():
    scene = load_scene(MODELS / "scr_1000m.toml")
    motion = load_motion(HEAVE)
    runs = {}
    for mode in ("on", "off"):
        st = solve_statics(scene, bodies=30, planar=mode)
        runs[mode] = simulate(dataclasses.replace(scene, discretisation=dataclasses.replace(
            scene.discretisation, planar=mode)), motion, duration=20.0, bodies=30, statics=st)
    p, f = runs["on"], runs["off"]
    assert p.extra["planar"] and not f.extra["planar"]
    assert np.array_equal(p.newton_iterations, f.newton_iterations)
    errs = {"position": rel(p.position, f.position), "tension": rel(p.tension, f.tension),
            "bending_moment": rel(p.bending_moment, f.bending_moment),
            "top_force": rel(p.top_force[:, :3], f.top_force[:, :3])}
    print("\nscr_1000m 30 bodies, 20 s heave, planar vs 3-D:",
          {k: f"{v:.1e}" for k, v in errs.items()})
    assert max(errs.values()) < TOL, errs
    assert np.all(p.position[:, :, 1] == 0.0)  # out-of-plane: exactly nothing
    # the heave moves the line: the comparison is not between two resting lines
    assert np.ptp(p.top_tension) > 0.05 * np.mean(p.top_tension)


@pytest.mark.parametrize("top,bottom", [("clamped", "free"), ("pinned", "pinned")])
def test_out_of_plane_right_hand_side_is_refused(top, bottom):
    """A right-hand side with an out-of-plane part has no planar answer: the reduced solve
    says so (NotPlanarError) instead of dropping that part; the planar one is accepted."""
    normal = np.array([np.sin(0.3), np.cos(0.3), 0.0])
    s = random_planar_system(8, normal, top, bottom, seed=3)
    PlanarTMM(normal).solve(s)  # planar: fine
    U = out_of_plane_basis(normal)
    rb = s.rb.copy()
    rb[4, 6:] += 1e-5 * np.max(np.abs(s.rb)) * (U @ np.array([1.0, 0.0, 0.0]))
    with pytest.raises(NotPlanarError, match="out-of-plane part"):
        PlanarTMM(normal).solve(dataclasses.replace(s, rb=rb))


def test_state_leaving_the_plane_goes_on_in_3d():
    """An out-of-plane initial velocity (a pluck) on a planar scene: under "auto" the
    simulation goes on in 3-D from the first step and equals a 3-D run; under "on" the
    step fails with a clear message and the state is unchanged."""
    scene = load_scene(MODELS / "scr_1000m.toml")
    top_still = None
    runs = {}
    for mode in ("auto", "off", "on"):
        sim = Simulation(scene, bodies=20, planar=mode)
        sim.state.vel[5:15, 1] = 0.05  # m/s out of the x-z plane
        top_still = TopState(sim.positions[0].copy(), np.eye(3), np.zeros(3), np.zeros(3))
        if mode == "on":
            before = sim.positions.copy()
            with pytest.raises(StepFailure, match="leaves the plane"):
                sim.step(0.0, 0.1, top_still)
            assert np.array_equal(sim.positions, before)
            continue
        assert sim.planar == (mode == "auto")
        for i in range(3):
            sim.step(0.1 * i, 0.1, top_still)
        assert not sim.planar
        runs[mode] = sim.positions.copy()
    assert np.max(np.abs(runs["auto"][:, 1])) > 1e-3  # it did move out of the plane
    assert rel(runs["auto"], runs["off"]) < 1e-12


# ---------------------------------------------------------------------------------------
# (3) non-planar scenes and motions
# ---------------------------------------------------------------------------------------

def scene_dict(**changes) -> dict:
    import tomllib
    with open(MODELS / "scr_1000m.toml", "rb") as fh:
        data = tomllib.load(fh)
    data["discretisation"] = {"bodies": 20}
    for key, value in changes.items():
        table, name = key.split(".")
        data.setdefault(table, {})[name] = value
    return data


NON_PLANAR = {
    "current": {"environment.current": [{"depth": 0.0, "velocity": [0.5, 0.3, 0.0]},
                                        {"depth": 1000.0, "velocity": [0.1, 0.0, 0.0]}]},
    "point_load_force": {".point_loads": None},
    "point_load_moment": {".point_loads": None},
    "waves": {"waves.type": "regular", "waves.height": 2.0, "waves.period": 8.0,
              "waves.direction": 30.0},
}


def non_planar_dict(case: str, planar: str) -> dict:
    data = scene_dict(**{k: v for k, v in NON_PLANAR[case].items() if not k.startswith(".")})
    if case == "point_load_force":
        data["point_loads"] = [{"node": 5, "force": [0.0, 1.0e3, 0.0]}]
    if case == "point_load_moment":
        data["point_loads"] = [{"node": 5, "moment": [1.0e3, 0.0, 0.0]}]
    data["discretisation"]["planar"] = planar
    return data


@pytest.mark.parametrize("case", sorted(NON_PLANAR))
def test_non_planar_scene_detected_and_refused(case):
    scene = scene_from_dict(non_planar_dict(case, "auto"), "np.toml")
    assert scene_plane(scene) is None
    assert planar_normal(scene) is None
    with pytest.raises(SceneError) as err:
        scene_from_dict(non_planar_dict(case, "on"), "np.toml")
    assert err.value.key == "discretisation.planar" and "not planar" in str(err.value)
    assert str(err.value).startswith("np.toml: discretisation.planar")
    # a scene built in code with planar = "on" fails at the solve with the same message
    on = dataclasses.replace(scene, discretisation=dataclasses.replace(
        scene.discretisation, planar="on"))
    with pytest.raises(SceneError, match="discretisation.planar"):
        solve_statics(on)


def test_in_plane_loads_stay_planar():
    data = scene_dict()
    data["point_loads"] = [{"node": 5, "force": [2e3, 0.0, -1e3], "moment": [0.0, 5e2, 0.0]}]
    data["environment"]["current"] = [{"depth": 0.0, "velocity": [0.5, 0.0, 0.0]},
                                      {"depth": 1000.0, "velocity": [-0.1, 0.0, 0.0]}]
    data["discretisation"]["planar"] = "on"
    scene = scene_from_dict(data, "p.toml")
    assert np.allclose(np.abs(scene_plane(scene)), [0, 1, 0])
    p, f = solve_statics(scene), solve_statics(scene, planar="off")
    assert p.planar and rel(p.positions, f.positions) < TOL
    assert rel(p.bending_moment, f.bending_moment) < TOL


def test_tensioner_axis_out_of_plane_is_not_planar():
    scene = load_scene(MODELS / "jlay_500m.toml")
    assert scene_plane(scene) is not None
    tilted = dataclasses.replace(scene, top=dataclasses.replace(
        scene.top, axis=tuple(np.array([-0.0871557427476582, 0.02, -0.9961946980917455])
                              / np.linalg.norm([-0.0871557427476582, 0.02,
                                                -0.9961946980917455]))))
    assert scene_plane(tilted) is None


def rolling_motion(roll: float) -> TopMotion:
    t = np.linspace(0.0, 2.0, 21)
    att = np.zeros((t.size, 3))
    att[:, 0] = roll * np.sin(np.pi * t)
    w = np.zeros((t.size, 3))
    w[:, 0] = roll * np.pi * np.cos(np.pi * t)
    return TopMotion(time=t, position=np.zeros((t.size, 3)), attitude=att,
                     velocity=np.zeros((t.size, 3)), angular_velocity=w, source="rolling")


def test_non_planar_motion():
    scene = load_scene(MODELS / "scr_1000m.toml")
    n = scene_plane(scene)
    assert motion_is_planar(load_motion(HEAVE), n)
    assert not motion_is_planar(rolling_motion(0.05), n)
    on = dataclasses.replace(scene, discretisation=dataclasses.replace(
        scene.discretisation, planar="on"))
    st = solve_statics(scene, bodies=20)
    # a motion table that leaves the plane: auto -> 3-D, on -> ValueError up front
    assert not Simulation(scene, bodies=20, statics=st, motion=rolling_motion(0.05)).planar
    with pytest.raises(ValueError, match="leaves the plane at row 0 .* angular velocity"):
        Simulation(on, bodies=20, statics=st, motion=rolling_motion(0.05))
    with pytest.raises(ValueError, match="leaves the plane"):
        simulate(on, rolling_motion(0.05), duration=0.2, bodies=20, statics=st)
    # a step that leaves the plane: on -> StepFailure, state unchanged
    sim = Simulation(on, bodies=20, statics=st, dt=0.1)
    assert sim.planar
    before = sim.positions.copy()
    off = TopState(position=np.array([0.0, 0.01, 0.0]), R=np.eye(3), velocity=np.zeros(3),
                   angular_velocity=np.zeros(3))
    with pytest.raises(StepFailure, match="planar = 'on' but the top end leaves the plane"):
        sim.step(0.0, 0.1, off)
    assert np.array_equal(sim.positions, before) and sim.time == 0.0
    rolled = TopState(position=np.zeros(3), R=euler_zyx(0.01, 0.0, 0.0), velocity=np.zeros(3),
                      angular_velocity=np.array([0.1, 0.0, 0.0]))
    with pytest.raises(StepFailure, match="angular velocity"):
        sim.step(0.0, 0.1, rolled)
    # auto: the simulation goes on in 3-D from the first step that leaves the plane
    auto = Simulation(scene, bodies=20, statics=st, dt=0.1)
    assert auto.planar
    still = TopState(position=np.zeros(3), R=np.eye(3), velocity=np.zeros(3),
                     angular_velocity=np.zeros(3))
    auto.step(0.0, 0.1, still)
    assert auto.planar
    auto.step(0.1, 0.1, off)
    assert not auto.planar and auto.integrator.solver.name == "riccati"
    assert abs(auto.positions[0, 1] - 0.01) < 1e-9  # it really moved out of the plane
