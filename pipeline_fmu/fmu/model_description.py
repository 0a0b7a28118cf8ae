"""modelDescription.xml post-processing and the OSP-IS ``OspModelDescription.xml``.

pythonfmu 0.7 writes a minimal model description (no units, no ModelStructure
dependencies, no InitialUnknowns). :func:`finish_model_description` rewrites it from the
one variable list of :func:`pipeline_fmu.fmu.variables.interface`:

* ``UnitDefinitions`` with SI base units for m, m/s, m/s2, rad, rad/s, N, N.m, s and a
  ``unit`` on every dimensional variable, a ``description`` on every variable;
* explicit causality / variability / initial in the combinations FMI 2.0 allows: inputs
  ``continuous`` with a start value and no ``initial`` (not allowed for inputs),
  parameters ``fixed``/``tunable`` with ``initial="exact"`` and a start value, outputs
  ``continuous`` (Integers ``discrete``) with ``initial="calculated"`` and no start;
* ``ModelStructure``: every output in ``Outputs`` and in ``InitialUnknowns`` with
  ``dependencies=""`` -- a co-simulation output at a communication point is a result of
  the steps before it, never a direct function of the current inputs, and the initial
  outputs are the static equilibrium;
* ``DefaultExperiment`` (start 0, the build's stop time, stepSize = the internal time
  step) and the ``CoSimulation`` capability flags;
* the ``guid``: a name-based UUID of the build's configuration and scene
  (:func:`pipeline_fmu.fmu.resources.fmu_guid`) instead of pythonfmu's random one, so that
  the running FMU knows its own GUID (it stamps and checks its states with it).

:func:`osp_model_description` writes the OSP-IS 1.0 variable groups of the top end.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from .variables import Var

# unit -> exponents of the SI base units (fmi2 BaseUnit attributes)
UNITS: dict[str, dict[str, int]] = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "s": {"s": 1},
}

COSIMULATION_FLAGS = {
    "needsExecutionTool": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "false",
}

# order of the children of fmiModelDescription in the FMI 2.0 schema
_ROOT_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions",
               "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables",
               "ModelStructure")

OSP_NAMESPACE = "https://open-simulation-platform.com/OspModelDescription/1.0.0"


class ModelDescriptionError(RuntimeError):
    """pythonfmu's model description does not match the adapter's interface."""


def _unit_element(tag: str, name: str) -> ET.Element:
    unit = ET.Element(tag, name=name)
    base = {"kg": 0, "m": 0, "s": 0, "A": 0, "K": 0, "mol": 0, "cd": 0, "rad": 0}
    base.update(UNITS[name])
    attrs = {k: str(v) for k, v in base.items() if v != 0}
    ET.SubElement(unit, "BaseUnit", attrs)
    return unit


def finish_model_description(xml: bytes, variables: list[Var], *, description: str,
                             stop_time: float, step_size: float,
                             guid: str | None = None) -> bytes:
    """The final modelDescription.xml (bytes, UTF-8) from pythonfmu's ``xml``; ``guid``
    replaces pythonfmu's random one (:func:`pipeline_fmu.fmu.resources.fmu_guid`, which the
    FMU computes again at run time to stamp and check its states)."""
    root = ET.fromstring(xml)
    if root.get("fmiVersion") != "2.0":
        raise ModelDescriptionError(f"expected an FMI 2.0 model description, got "
                                    f"fmiVersion={root.get('fmiVersion')!r}")
    root.set("description", description)
    root.set("variableNamingConvention", "structured")
    if guid is not None:
        root.set("guid", guid)
    cosim = root.find("CoSimulation")
    if cosim is None:
        raise ModelDescriptionError("the model description has no CoSimulation element")
    for key, value in COSIMULATION_FLAGS.items():
        cosim.set(key, value)

    svs = root.find("ModelVariables").findall("ScalarVariable")
    if [sv.get("name") for sv in svs] != [v.name for v in variables]:
        raise ModelDescriptionError("the FMU's variables differ from the adapter's "
                                    "interface (names or order)")
    used_units = []
    for k, (sv, var) in enumerate(zip(svs, variables)):
        if int(sv.get("valueReference")) != k:
            raise ModelDescriptionError(f"{var.name}: valueReference "
                                        f"{sv.get('valueReference')} != {k}")
        sv.set("description", var.description)
        sv.set("causality", var.causality)
        sv.set("variability", var.variability)
        if var.initial is None:
            sv.attrib.pop("initial", None)
        else:
            sv.set("initial", var.initial)
        typed = sv.find(var.type)
        if typed is None:
            raise ModelDescriptionError(f"{var.name}: expected a {var.type} element")
        if var.causality == "output":
            typed.attrib.pop("start", None)
        elif typed.get("start") is None:
            raise ModelDescriptionError(f"{var.name}: {var.causality} without a start value")
        if var.unit is not None:
            typed.set("unit", var.unit)
            if var.unit not in used_units:
                used_units.append(var.unit)

    units = ET.Element("UnitDefinitions")
    for name in UNITS:
        if name in used_units or name == "s":
            units.append(_unit_element("Unit", name))
    experiment = ET.Element("DefaultExperiment", startTime="0.0",
                            stopTime=repr(float(stop_time)), stepSize=repr(float(step_size)))
    structure = ET.Element("ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for k, var in enumerate(variables, start=1):
        if var.causality == "output":
            ET.SubElement(outputs, "Unknown", index=str(k), dependencies="")
            ET.SubElement(initial, "Unknown", index=str(k), dependencies="")

    children = {child.tag: child for child in root}
    children.update(UnitDefinitions=units, DefaultExperiment=experiment,
                    ModelStructure=structure)
    for child in list(root):
        root.remove(child)
    for tag in _ROOT_ORDER:
        if tag in children:
            root.append(children[tag])
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def osp_model_description(variables: list[Var]) -> bytes:
    """OSP-IS 1.0 ``OspModelDescription.xml`` of the top end (bytes, UTF-8):

    * ``LinearMechanicalPort`` ``top``: Force ``top_force`` (top.fx/fy/fz, outputs: the
      force of the pipe on the vessel) and LinearVelocity ``top_linear_velocity``
      (top.vx/vy/vz, inputs);
    * ``LinearMechanicalQuasiPort`` ``top_quasi``: the same force with LinearDisplacement
      ``top_position`` (top.x/y/z, inputs) for masters that exchange positions;
    * ``AngularMechanicalPort`` ``top_rotation``: Torque ``top_moment`` (top.mx/my/mz) and
      AngularVelocity ``top_angular_velocity`` (top.wx/wy/wz).

    Group names are unique in the file, as OSP-IS requires; units refer to the
    UnitDefinitions of the file (the same names as in modelDescription.xml)."""
    units = {v.name: v.unit for v in variables}
    ET.register_namespace("", OSP_NAMESPACE)

    def q(tag):
        return f"{{{OSP_NAMESPACE}}}{tag}"

    root = ET.Element(q("OspModelDescription"), version="1.0")
    defs = ET.SubElement(root, q("UnitDefinitions"))
    for name in ("m", "m/s", "rad/s", "N", "N.m"):
        unit = _unit_element(q("Unit"), name)
        unit[0].tag = q("BaseUnit")
        defs.append(unit)
    groups = ET.SubElement(root, q("VariableGroups"))

    def group(parent, tag, name, refs):
        g = ET.SubElement(parent, q(tag), name=name)
        for ref in refs:
            if ref not in units:
                raise ModelDescriptionError(f"OSP group {name}: no variable {ref}")
            ET.SubElement(g, q("Variable"), ref=ref, unit=units[ref])
        return g

    force = ("top.fx", "top.fy", "top.fz")
    # the schema fixes the order of the group kinds: ports after the plain groups
    port = ET.SubElement(groups, q("LinearMechanicalPort"), name="top")
    group(port, "Force", "top_force", force)
    group(port, "LinearVelocity", "top_linear_velocity", ("top.vx", "top.vy", "top.vz"))
    rot = ET.SubElement(groups, q("AngularMechanicalPort"), name="top_rotation")
    group(rot, "Torque", "top_moment", ("top.mx", "top.my", "top.mz"))
    group(rot, "AngularVelocity", "top_angular_velocity", ("top.wx", "top.wy", "top.wz"))
    quasi = ET.SubElement(groups, q("LinearMechanicalQuasiPort"), name="top_quasi")
    group(quasi, "Force", "top_quasi_force", force)
    group(quasi, "LinearDisplacement", "top_position", ("top.x", "top.y", "top.z"))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
