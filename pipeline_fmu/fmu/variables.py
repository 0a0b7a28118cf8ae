"""The FMU's variables: the one list of inputs, parameters and outputs, in value-reference
order (:func:`interface`), from which the slave registers its variables
(:mod:`pipeline_fmu.fmu.slave`) and the build writes modelDescription.xml
(:mod:`pipeline_fmu.fmu.model_description`). SI units, global frame, z up."""
from __future__ import annotations

from dataclasses import dataclass

# limits of one call (see pipeline_fmu.fmu.slave's docstring), named in the variables' descriptions
MAX_SUBSTEPS = 1000  # internal steps per doStep
MIN_TIME_STEP = 1e-5  # solver.time_step [s]
MAX_TIME_STEP = 10.0
MAX_CURRENT_SCALE = 10.0
MAX_TOP_SPEED = 20.0  # m/s: top.v*, and the mean speed of the top end over a step
MAX_TOP_RATE = 2.0  # rad/s: top.w*, and the mean rate of turn over a step
MAX_YAW = 1000.0  # rad (|roll|, |pitch| <= pi)
MAX_TENSIONER_FACTOR = 100.0  # tensioner.force <= this x the scene's tension

INPUTS = ("top.x", "top.y", "top.z", "top.roll", "top.pitch", "top.yaw",
          "top.vx", "top.vy", "top.vz", "top.wx", "top.wy", "top.wz", "tensioner.force")
MOTION_INPUTS = INPUTS[:12]
TIME_STEP, RHO_INF, CURRENT_SCALE = "solver.time_step", "solver.rho_inf", "current.speed_scale"
PARAMETERS = (TIME_STEP, RHO_INF, CURRENT_SCALE)
NODE_FIELDS = ("x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "fx", "fy", "fz",
               "mx", "my", "mz", "tension", "bending_moment")
COUNTERS = ("solver.newton_iterations", "solver.substeps")

_HOLD_POSITION = ("held input (MoorDyn's coupling, continuous): over a communication step "
                  "[t, t+h] the top end moves from where the last step left it to "
                  "top.x/y/z + top.vx/vy/vz * h, arriving with velocity top.vx/vy/vz")
_HOLD_ATTITUDE = ("held input (MoorDyn's coupling, continuous): over a communication step "
                  "[t, t+h] the attitude turns from where the last step left it to "
                  "expm(h [top.wx/wy/wz]x) R(top.roll, top.pitch, top.yaw)")


@dataclass(frozen=True)
class Var:
    """One FMI variable of the interface (in value-reference order)."""

    name: str
    type: str  # "Real" or "Integer"
    causality: str  # "input", "parameter" or "output"
    variability: str  # "continuous", "discrete", "fixed" or "tunable"
    initial: str | None  # "exact", "calculated" or None (not allowed for inputs)
    unit: str | None
    description: str


# ----------------------------------------------------------------------------------------
# Interface: the one list of variables (slave registration and model description)
# ----------------------------------------------------------------------------------------

def input_names(config: dict) -> tuple[str, ...]:
    """The inputs of a scene's FMU: the 12 motion inputs, and ``tensioner.force`` for a
    tensioner top end only."""
    return INPUTS if config["top_type"] == "tensioner" else MOTION_INPUTS


def interface(config: dict) -> list[Var]:
    """Every variable of the FMU, in value-reference order: inputs, parameters, the top
    outputs, the per-node outputs (:data:`NODE_FIELDS` per exported node) and the two
    Integer solver outputs."""
    tensioner = config["top_type"] == "tensioner"
    v: list[Var] = []

    def inp(name, unit, text):
        v.append(Var(name, "Real", "input", "continuous", None, unit, text))

    xyz = ("x", "y", "z")
    for c in xyz:
        inp(f"top.{c}", "m", f"Global {c} of the top end (vessel hang-off point, absolute "
                             f"position) at the start of the communication step; "
                             f"{_HOLD_POSITION}")
    for c, what in (("roll", "roll (about x)"), ("pitch", "pitch (about y)"),
                    ("yaw", "yaw (about z)")):
        bound = "|yaw| <= 1000" if c == "yaw" else "|angle| <= pi"
        inp(f"top.{c}", "rad", f"Vessel {what} at the start of the communication step, "
                               f"intrinsic z-y-x Euler angle (R = Rz(yaw) Ry(pitch) "
                               f"Rx(roll)), {bound}; the top end turns with R(t) R(0)^T "
                               f"from its static orientation; {_HOLD_ATTITUDE}")
    for c in xyz:
        inp(f"top.v{c}", "m/s", f"Global {c} velocity of the top end, held constant over "
                                f"each communication step (|v| <= {MAX_TOP_SPEED:g} m/s); "
                                f"{_HOLD_POSITION}")
    for c in xyz:
        inp(f"top.w{c}", "rad/s", f"Global {c} component of the vessel's spatial angular "
                                  f"velocity (dR/dt = [w]x R), held constant over each "
                                  f"communication step (|w| <= {MAX_TOP_RATE:g} rad/s); "
                                  f"{_HOLD_ATTITUDE}")
    if tensioner:
        inp("tensioner.force", "N", "Tensioner force [N] pulling the pipe end out along "
                                    "the tensioner axis (towards the vessel), held "
                                    "constant over each communication step")

    v.append(Var(TIME_STEP, "Real", "parameter", "fixed", "exact", "s",
                 f"Internal time step of the integrator, in [{MIN_TIME_STEP:g}, "
                 f"{MAX_TIME_STEP:g}] s: a communication step of size h is split into "
                 f"ceil(h/dt) internal steps (at most {MAX_SUBSTEPS}), the last one "
                 f"shorter"))
    rho_text = ("Spectral radius at infinite frequency of the generalized-alpha "
                "integrator, in [0, 1] (1: no numerical damping)")
    if config["integrator"] != "generalized-alpha":
        rho_text += f"; ignored by this scene's {config['integrator']} integrator"
    v.append(Var(RHO_INF, "Real", "parameter", "fixed", "exact", None, rho_text))
    cur_text = (f"Factor on the scene's current velocity profile, |scale| <= "
                f"{MAX_CURRENT_SCALE:g}, applied from the next doStep (the start state is "
                f"the static equilibrium with the scene's current)")
    if not config["has_current"]:
        cur_text += "; this scene has no current, so it has no effect"
    v.append(Var(CURRENT_SCALE, "Real", "parameter", "tunable", "exact", None, cur_text))

    def out(name, unit, text):
        v.append(Var(name, "Real", "output", "continuous", "calculated", unit, text))

    for c in xyz:
        out(f"top.f{c}", "N", f"Global {c} component of the force the pipe exerts on the "
                              f"vessel at the top end")
    for c in xyz:
        out(f"top.m{c}", "N.m", f"Global {c} component of the moment the pipe exerts on "
                                f"the vessel at the top end")
    out("top_tension", "N", "Effective tension at the top end (node 0): magnitude of the "
                            "top support force")
    if tensioner:
        out("top.stroke", "m", "Tensioner stroke: slide of the pipe end along the "
                               "tensioner axis relative to the vessel point top.x/y/z, "
                               "positive when pipe is paid out")
    out("touchdown.arc_length", "m", "Arc length from the top end to the touchdown point "
                                     "(first node in seabed contact); -1 when no node "
                                     "touches the seabed")
    out("waterline.arc_length", "m", "Arc length from the top end to the first crossing of "
                                     "the instantaneous water surface going down the line "
                                     "(the scene's waves, or z = 0 in calm water); -1 when "
                                     "the line does not cross it (wholly under water, or in "
                                     "air)")
    out("max_bending_moment", "N.m", "Largest bending moment over all nodes of the line")
    s = config["arc_length"]
    n_last = config["n_bodies"]
    for i in config["nodes"]:
        where = f"node {i} (arc length {s[i]:.6g} m from the top)"
        if i == 0:
            below = "the pipe exerts on the vessel (node 0, the line below it acting on " \
                    "the top support: equal to top.fx/fy/fz, top.mx/my/mz)"
        elif i == n_last:
            below = "the bottom support exerts on the line (node N, the last node)"
        else:
            below = f"the line below node {i} exerts on the line above it"
        for c in xyz:
            out(f"node[{i}].{c}", "m", f"Global {c} position of {where}")
        for c in xyz:
            out(f"node[{i}].v{c}", "m/s", f"Global {c} velocity of {where}")
        for c in xyz:
            out(f"node[{i}].a{c}", "m/s2", f"Global {c} acceleration of {where}")
        for c in xyz:
            out(f"node[{i}].f{c}", "N", f"Global {c} component of the force {below}, at "
                                        f"{where}")
        for c in xyz:
            out(f"node[{i}].m{c}", "N.m", f"Global {c} component of the moment {below}, "
                                          f"at {where}")
        out(f"node[{i}].tension", "N", f"Effective tension at {where}")
        out(f"node[{i}].bending_moment", "N.m", f"Bending moment at {where}")
    v.append(Var(COUNTERS[0], "Integer", "output", "discrete", "calculated",
                 None, "Newton iterations of the last communication step (sum over its "
                       "internal steps)"))
    v.append(Var(COUNTERS[1], "Integer", "output", "discrete", "calculated", None,
                 "Internal integrator steps of the last communication step, including "
                 "step halvings"))
    return v
