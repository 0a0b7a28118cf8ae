"""The key outputs of a riser or pipelay simulation, and their errors against a reference.

One definition shared by the tuning command (``pipeline-fmu tune``) and the
accuracy-vs-speed study (``examples/accuracy_vs_speed.py``), so that "within 1 %" means
the same thing in both:

- ``top_tension_max`` / ``top_tension_min``: peak and minimum top tension [N];
- ``bending_moment_max``: the largest bending moment anywhere along the line [N.m];
- ``touchdown_excursion``: max - min of the touchdown point's arc length [m]
  (nan without seabed contact);
- ``top_tension_rms``: the RMS of the dynamic top tension, T(t) - mean(T) [N]. The RMS of
  T itself is dominated by the static tension and would hide every dynamic error.

All over the window t >= ``t_from`` (the start-up transient excluded). The error of an
output is |value - reference| / |reference| in %, so each is a relative error of the
quantity an engineer reads off the run.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

KEYS = ("top_tension_max", "top_tension_min", "bending_moment_max", "touchdown_excursion",
        "top_tension_rms")


@dataclass(frozen=True)
class KeyOutputs:
    top_tension_max: float  # N
    top_tension_min: float  # N
    bending_moment_max: float  # N.m
    touchdown_excursion: float  # m (nan without contact)
    top_tension_rms: float  # N, about the mean

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def key_outputs_from_series(time: np.ndarray, top_tension: np.ndarray,
                            bending_moment: np.ndarray, touchdown: np.ndarray,
                            t_from: float = 0.0) -> KeyOutputs:
    """Key outputs from plain arrays: ``time`` (n,), ``top_tension`` (n,) [N],
    ``bending_moment`` (n, nodes) or (n,) [N.m], ``touchdown`` (n,) arc length [m], nan or
    -1 where there is no contact (a peer code's series works as well as ours)."""
    sel = np.asarray(time) >= t_from - 1e-12
    if not np.any(sel):
        raise ValueError(f"no samples at t >= {t_from}")
    T = np.asarray(top_tension, float)[sel]
    bm = np.asarray(bending_moment, float)[sel]
    td = np.asarray(touchdown, float)[sel]
    td = td[np.isfinite(td) & (td >= 0.0)]  # nan or -1: no seabed contact
    return KeyOutputs(
        top_tension_max=float(np.max(T)),
        top_tension_min=float(np.min(T)),
        bending_moment_max=float(np.nanmax(bm)),
        touchdown_excursion=float(td.max() - td.min()) if td.size else float("nan"),
        top_tension_rms=float(np.sqrt(np.mean((T - T.mean()) ** 2))),
    )


def key_outputs(result, t_from: float = 0.0) -> KeyOutputs:
    """Key outputs of a :class:`~pipeline_fmu.simulation.SimulationResult`."""
    return key_outputs_from_series(result.time, result.top_tension, result.bending_moment,
                                   result.touchdown, t_from)


def relative_errors(value: KeyOutputs | Mapping[str, float],
                    reference: KeyOutputs | Mapping[str, float],
                    keys: Sequence[str] = KEYS) -> dict[str, float]:
    """Error of each of ``keys`` in % of the reference value, |value - reference| /
    |reference| (nan where the reference is nan or zero, e.g. no touchdown; inf where the
    run lost what the reference has). ``value`` and ``reference`` are :class:`KeyOutputs`
    or mappings of key -> value (the tuner adds static outputs to the dynamic ones)."""
    def get(outputs, k):
        return outputs[k] if isinstance(outputs, Mapping) else getattr(outputs, k)

    out = {}
    for k in keys:
        v, r = get(value, k), get(reference, k)
        if not (np.isfinite(r) and r != 0.0):
            out[k] = float("nan")  # nothing to compare with
        elif not np.isfinite(v):
            out[k] = float("inf")  # the run lost what the reference has (touchdown, say)
        else:
            out[k] = 100.0 * abs(v - r) / abs(r)
    return out


def worst_error(errors: dict[str, float]) -> float:
    """The largest error over the key outputs the reference has [%] (inf when the run lost
    one of them: a run that lost touchdown is not within tolerance)."""
    vals = [e for e in errors.values() if not np.isnan(e)]
    return max(vals) if vals else float("inf")
