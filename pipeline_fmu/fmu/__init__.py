"""The FMI 2.0 co-simulation FMU of a scene.

What runs inside the FMU (bundled with the runtime part of the package):

* :mod:`pipeline_fmu.fmu.slave` -- the adapter: FMI calls onto one
  :class:`~pipeline_fmu.simulation.Simulation` (the FMI contract is its docstring);
* :mod:`pipeline_fmu.fmu.variables` -- the one list of variables, in value-reference order;
* :mod:`pipeline_fmu.fmu.resources` -- the bundled configuration and static equilibrium,
  the FMU's GUID and the digests;
* :mod:`pipeline_fmu.fmu.state` -- saved FMU states and their plain-data serialisation.

What builds it (not bundled):

* :mod:`pipeline_fmu.fmu.build` -- ``build_fmu`` (``python build_fmu.py``,
  ``pipeline-fmu build``), from the templates in ``templates/`` (the slave script and the
  build's check of the staged FMU);
* :mod:`pipeline_fmu.fmu.model_description` -- modelDescription.xml post-processing and
  the OSP-IS ``OspModelDescription.xml``;
* :mod:`pipeline_fmu.fmu.native` -- the FMU's Linux binary (``csrc/fmi2_python.c``).
"""
