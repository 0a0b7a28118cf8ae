"""The scenes on which the time step is compared with the step as it was before it was
compiled (issue 11): statics and 20 s of dynamics of the riser, the J-lay and the lazy wave,
through the public API only (``solve_statics``, ``simulate``), so that the same function
runs on any version of the code.

- ``riser_planar``: models/scr_1000m.toml, 40 bodies, dt 0.1 s, the 2 m / 10 s heave
  (planar: 3 unknowns per node);
- ``riser_flexjoint_3d``: the same riser with a flexjoint top (axis along the static top
  tangent, 2e6 N.m/rad), planar off, under the heave (no vessel rotation);
- ``jlay_barge``: models/jlay_500m.toml, 60 bodies, dt 0.1 s, the first 20 s of the barge
  hang-off motion (6 DOF: tensioner axis turned by the vessel, seabed friction, 3-D);
- ``lazy_wave_loads``: models/lazy_wave.toml, 60 bodies, dt 0.1 s, heave, with a current
  profile partly across the plane, a regular wave (3 m, 9 s, 20 deg), Rayleigh damping
  (a = 0.02 /s, b = 0.002 s) and a point load at node 30 (3-D).

``python tests/step_cases.py`` writes tests/data/step_reference.npz with the results of the
code it runs on: the statics, samples of the motion every SAMPLE_EVERY steps, the Newton
iterations of every step and the five key outputs (pipeline_fmu.key_outputs) over
t >= KEY_FROM. The committed file was written by the package of main at 3ef1e3f (the
pre-change Python step, with main's flexjoint fix and line types; its ``commit`` entry),
run as ``PYTHONPATH=<checkout of 3ef1e3f> python tests/step_cases.py`` with ROOT and
REFERENCE pointed at that checkout. It equals the one the package of 1e8e051 (the last
commit before the compiled step) wrote bit for bit, apart from what main changed on
purpose: the flexjoint riser's top force (the joint's spring moment is now in the
reaction, 2.3e-3 of its largest value) and the lazy wave (its buoyancy modules are now
given as a line type: positions move by 8.6e-7, tensions by 2.9e-6).

The four scenes hang off at z = 0 and the heave lifts the top out of the water, where since
issue 12 the bodies near the surface get their wetted loads (pipeline_fmu.waterline): a
change of the physics, not of the step. So that this comparison stays about the step, the
cases run the model the reference was written by, every body fully submerged
(``[environment] partial_submergence = false``, on code that has the key); the wetted
model on these scenes is measured in docs/waterline.md.
"""
from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "tests" / "data" / "step_reference.npz"
DURATION = 20.0
SAMPLE_EVERY = 20  # steps between stored samples (2 s at dt 0.1 s)
KEY_FROM = 5.0  # s: key outputs over t >= KEY_FROM
CASES = ("riser_planar", "riser_flexjoint_3d", "jlay_barge", "lazy_wave_loads")


def case_setup(name: str):
    """(scene, bodies, motion) of one case, in the fully submerged model of the reference
    (module docstring)."""
    sc, bodies, motion = _case_setup(name)
    if "partial_submergence" in {f.name for f in dataclasses.fields(sc.environment)}:
        sc = dataclasses.replace(sc, environment=dataclasses.replace(
            sc.environment, partial_submergence=False))
    return sc, bodies, motion


def _case_setup(name: str):
    from pipeline_fmu.motion import load_motion
    from pipeline_fmu.scene import End, PointLoad, Waves, load_scene

    heave = load_motion(ROOT / "examples" / "data" / "heave_2m_10s.csv")
    if name == "riser_planar":
        sc = load_scene(ROOT / "models" / "scr_1000m.toml")
        sc = dataclasses.replace(sc, dynamics=dataclasses.replace(sc.dynamics, time_step=0.1))
        return sc, 40, heave
    if name == "riser_flexjoint_3d":
        from pipeline_fmu.statics import solve_statics

        sc = load_scene(ROOT / "models" / "scr_1000m.toml")
        st = solve_statics(sc, bodies=40)
        axis = tuple(float(a) for a in st.orientations[0][:, 0])
        top = End(type="flexjoint", position=sc.top.position, axis=axis, stiffness=2.0e6)
        sc = dataclasses.replace(
            sc, top=top,
            discretisation=dataclasses.replace(sc.discretisation, planar="off"),
            dynamics=dataclasses.replace(sc.dynamics, time_step=0.1))
        return sc, 40, heave
    if name == "jlay_barge":
        sc = load_scene(ROOT / "models" / "jlay_500m.toml")
        sc = dataclasses.replace(
            sc, discretisation=dataclasses.replace(sc.discretisation, bodies=60,
                                                   max_body_length=None),
            dynamics=dataclasses.replace(sc.dynamics, time_step=0.1))
        return sc, 60, load_motion(ROOT / "examples" / "data" / "barge_jonswap_hs3_tp9.csv")
    if name == "lazy_wave_loads":
        sc = load_scene(ROOT / "models" / "lazy_wave.toml")
        env = dataclasses.replace(sc.environment, current_depths=(0.0, 500.0, 1000.0),
                                  current_velocities=((0.6, 0.2, 0.0), (0.3, 0.1, 0.0),
                                                      (0.1, 0.0, 0.0)))
        sc = dataclasses.replace(
            sc, environment=env,
            waves=Waves(type="regular", height=3.0, period=9.0, direction=np.radians(20.0)),
            point_loads=(PointLoad(node=30, force=(1.0e3, 0.0, -2.0e4)),),
            discretisation=dataclasses.replace(sc.discretisation, planar="off"),
            dynamics=dataclasses.replace(sc.dynamics, time_step=0.1, rayleigh_mass=0.02,
                                         rayleigh_stiffness=0.002))
        return sc, 60, heave
    raise KeyError(name)


def run_case(name: str) -> dict[str, np.ndarray]:
    """Statics and DURATION s of dynamics of one case, as arrays (samples every
    SAMPLE_EVERY steps and the Newton iterations of every step)."""
    from pipeline_fmu.key_outputs import KEYS, key_outputs
    from pipeline_fmu.simulation import simulate
    from pipeline_fmu.statics import solve_statics

    sc, bodies, motion = case_setup(name)
    st = solve_statics(sc, bodies=bodies)
    res = simulate(sc, motion, DURATION, bodies=bodies, statics=st)
    sel = slice(None, None, SAMPLE_EVERY)
    td = np.where(np.isfinite(res.touchdown), res.touchdown, -1.0)
    ko = key_outputs(res, KEY_FROM)
    return {
        "key_outputs": np.array([getattr(ko, k) for k in KEYS]),
        "statics_positions": st.positions, "statics_orientations": st.orientations,
        "statics_tension": st.tension, "statics_bending_moment": st.bending_moment,
        "time": res.time[sel], "position": res.position[sel], "velocity": res.velocity[sel],
        "tension": res.tension[sel], "bending_moment": res.bending_moment[sel], "top_force": res.top_force[sel],
        "touchdown": td[sel], "newton_iterations": res.newton_iterations,
        "planar": np.array(bool(res.extra.get("planar", False))),
    }


def main() -> int:
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    out = {"commit": np.array(commit)}
    for name in CASES:
        print(f"{name} ...", flush=True)
        for key, value in run_case(name).items():
            out[f"{name}/{key}"] = np.asarray(value)
    REFERENCE.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(REFERENCE, **out)
    print(f"wrote {REFERENCE} (commit {commit})")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
