"""The build's check of a staged FMU, run by :func:`pipeline_fmu.fmu.build.build_fmu` in a
clean interpreter (``python -c <this file's text> STAGE IDENTIFIER``): the real slave
class from the staged folder, one communication step, a state round trip and a step out
of the plane (so that the planar and the 3-D kernels are compiled, and their numba cache
is written for the bundled sources). Prints one JSON line: ok, where pipeline_fmu was
imported from, the top tension and the FMU's log. Not bundled in the FMU."""
import json
import sys

stage, identifier = sys.argv[1], sys.argv[2]
sys.path.insert(0, stage)
module = __import__(identifier)
cls = getattr(module, identifier)
slave = cls(instance_name="build-check", resources=stage)
vr = {v.name: v.value_reference for v in slave.vars.values()}
slave.setup_experiment(0.0)
slave.enter_initialization_mode()
slave.exit_initialization_mode()
dt = slave.get_real([vr["solver.time_step"]])[0]
slave.set_real([vr["top.vz"]], [0.05])
ok = slave.do_step(0.0, 2.0 * dt)
state = slave._fmu_state_from_bytes(slave._fmu_state_to_bytes(slave._get_fmu_state()))
slave._set_fmu_state(state)
ok2 = slave.do_step(2.0 * dt, dt)
# a small roll rate: the line leaves its plane, so the 3-D kernels are compiled (and
# cached in the FMU) too
slave.set_real([vr["top.wx"]], [1e-4])
ok3 = slave.do_step(3.0 * dt, dt)
import pipeline_fmu  # noqa: E402 (the staged copy: its folder is first on sys.path)

errors = [m.msg for m in slave.log_queue if int(m.status) >= 2]  # discards
print(json.dumps({"ok": bool(ok and ok2 and ok3 and not errors),
                  "package": pipeline_fmu.__file__,
                  "top_tension": slave.get_real([vr["top_tension"]])[0],
                  "log": [m.msg for m in slave.log_queue]}))
