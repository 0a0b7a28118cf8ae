"""Figures: configurations and tension/bending profiles. Written atomically as PNG."""
from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .results import StaticResult, atomic_write_bytes  # noqa: E402


def _horizontal(p: np.ndarray) -> np.ndarray:
    """Signed horizontal distance from the first node, in the plane of the line."""
    h = p[:, :2] - p[0, :2]
    span = p[-1, :2] - p[0, :2]
    n = np.linalg.norm(span)
    if n < 1e-9:
        return h[:, 0]
    return h @ (span / n)


def save_figure(fig, path: str | Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def plot_statics(result: StaticResult, path: str | Path, seabed_z: float | None = None,
                 title: str | None = None) -> None:
    """Configuration (left) and effective tension / bending moment along the line (right)."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    p = result.positions
    x = _horizontal(p)
    ax.plot(x, p[:, 2], "-o", ms=2.5, lw=1.5, label=f"equilibrium ({len(p) - 1} bodies)")
    if seabed_z is not None and np.isfinite(seabed_z):
        ax.axhline(seabed_z, color="saddlebrown", lw=1, label="seabed")
    ax.axhline(0.0, color="tab:blue", lw=0.6, ls=":", label="mean water level")
    if result.waterline_position is not None:
        xw = np.interp(result.waterline_arc_length, result.arc_length, x)
        ax.plot(xw, result.waterline_position[2], "D", ms=4, color="tab:blue",
                label=f"waterline (s = {result.waterline_arc_length:.2f} m)")
    if result.touchdown_arc_length is not None:
        k = int(np.argmin(np.abs(result.arc_length - result.touchdown_arc_length)))
        ax.plot(x[k], p[k, 2], "v", color="tab:red", label="touchdown")
    ax.set_xlabel("horizontal distance from top [m]")
    ax.set_ylabel("z [m]")
    ax.ticklabel_format(useOffset=False)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax2.plot(result.arc_length, result.tension / 1e3, color="tab:green")
    ax2.set_xlabel("arc length from top [m]")
    ax2.set_ylabel("effective tension [kN]", color="tab:green")
    ax3 = ax2.twinx()
    ax3.plot(result.arc_length, result.bending_moment / 1e3, color="tab:purple")
    ax3.set_ylabel("bending moment [kN.m]", color="tab:purple")
    ax2.grid(alpha=0.3)
    fig.suptitle(title or f"{result.scene_name}: top tension {result.top_tension / 1e3:.1f} kN, "
                 f"{result.iterations} Newton iterations ({result.start} start)")
    fig.tight_layout()
    save_figure(fig, path)


def plot_simulation(result, path: str | Path, snapshots: int = 12,
                    load_case: str | None = None, waves=None) -> None:
    """Top tension history, tension and bending-moment envelopes, configuration snapshots
    (colour = time, with its colourbar) with the instantaneous water surface of each
    (dashed, the same colour; ``waves`` a :class:`pipeline_fmu.waves.WaveField`, None =
    calm water, z = 0) and the waterline crossings, and the top motion with the touchdown
    point. ``load_case`` (e.g. the motion file and the waves) goes in the title."""
    fig, axes = plt.subplots(2, 3, figsize=(18, 8))
    ax = axes[0, 0]
    ax.plot(result.time, result.top_tension / 1e3, lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("top tension [kN]")
    ax.grid(alpha=0.3)
    ax.set_title("top tension")
    s = result.arc_length
    for ax, a, label, title in ((axes[0, 1], result.tension, "effective tension [kN]",
                                 "tension envelope"),
                                (axes[0, 2], result.bending_moment, "bending moment [kN.m]",
                                 "bending moment envelope")):
        ax.fill_between(s, np.min(a, axis=0) / 1e3, np.max(a, axis=0) / 1e3, alpha=0.4,
                        label="range")
        ax.plot(s, a[0] / 1e3, "k--", lw=0.8, label="static")
        ax.set_xlabel("arc length from top [m]")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        ax.set_title(title)
    ax = axes[1, 0]
    idx = np.linspace(0, len(result.time) - 1, snapshots).astype(int)
    p0 = result.position[0]
    span = p0[-1, :2] - p0[0, :2]
    e = span / np.linalg.norm(span) if np.linalg.norm(span) > 1e-9 else np.array([1.0, 0.0])
    cmap = plt.cm.viridis
    norm = plt.Normalize(result.time[0], result.time[-1])
    xs = (p0[:, :2] - p0[0, :2]) @ e
    lo, hi = float(np.min(xs)), float(np.max(xs))
    pad = 0.05 * (hi - lo + 1.0)
    grid = np.linspace(lo - pad, hi + pad, 400)
    wl = getattr(result, "waterline_arc_length", None)
    for i in idx:
        p = result.position[i]
        col = cmap(norm(result.time[i]))
        xi = (p[:, :2] - p0[0, :2]) @ e
        ax.plot(xi, p[:, 2], lw=0.8, color=col)
        if waves is not None and waves.n_components > 0:
            pts = p0[0, :2][None, :] + grid[:, None] * e[None, :]
            eta = waves.elevation(pts, float(result.time[i]))
            ax.plot(grid, eta, lw=0.6, ls="--", color=col)
        if wl is not None and wl[i] >= 0.0:
            xw = (result.waterline_position[i, :2] - p0[0, :2]) @ e
            ax.plot(xw, result.waterline_position[i, 2], "D", ms=3, color=col)
    if waves is None or waves.n_components == 0:
        ax.axhline(0.0, color="tab:blue", lw=0.6, ls="--")
    fig.colorbar(plt.cm.ScalarMappable(cmap=cmap, norm=norm), ax=ax, label="time [s]")
    ax.set_xlabel("horizontal distance from top [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("configurations")
    ax.grid(alpha=0.3)
    ax = axes[1, 1]
    ax.plot(result.time, result.position[:, 0, 2], lw=1, label="top z")
    ax.ticklabel_format(useOffset=False)
    contact = result.touchdown >= 0.0  # -1 without seabed contact
    if np.any(contact):
        ax2 = ax.twinx()
        ax2.plot(result.time, np.where(contact, result.touchdown, np.nan), color="tab:red",
                 lw=1)
        ax2.set_ylabel("touchdown arc length [m]", color="tab:red")
        ax2.ticklabel_format(useOffset=False)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("top z [m]")
    ax.grid(alpha=0.3)
    ax.set_title("top motion and touchdown point")
    _plan_view(axes[1, 2], result, snapshots)
    case = f" under {load_case}" if load_case else ""
    fig.suptitle(f"{result.scene_name}{case}: {result.integrator}, dt {result.dt:g} s, "
                 f"{result.position.shape[1] - 1} bodies, "
                 f"{result.time[-1] - result.time[0]:g} s")
    fig.tight_layout()
    save_figure(fig, path)

def _band(ax, s, r, scale, label, color, static=True):
    ax.fill_between(s, r["min"] * scale, r["max"] * scale, color=color, alpha=0.3,
                    label=f"{label} min-max")
    ax.plot(s, r["mean"] * scale, color=color, lw=0.9, label=f"{label} mean")
    if static:
        ax.plot(s, r["static"] * scale, "k--", lw=0.8, label=f"{label} static")


def _touchdown_window(ranges: dict, s: np.ndarray) -> tuple[float, float] | None:
    td = ranges.get("touchdown")
    if td is None:
        return None
    pad = max(30.0, 2.0 * (td[1] - td[0]))
    return max(s[0], td[0] - pad), min(s[-1], td[1] + pad)


def plot_range_graphs(scene, result, path: str | Path, t_from: float = 0.0,
                      title: str | None = None) -> dict:
    """OrcaFlex-style range graphs along the arc length (min / max / mean over t >=
    ``t_from``, the static profile dashed): effective and wall tension, bending moment,
    curvature, von Mises stress, the simplified DNV-ST-F201 / API RP 2RD utilisations,
    effective compression marked in red, the bending moment and tension zoomed on the
    touchdown range, and a plan view of the line (x-y). Returns the ranges
    (:func:`pipeline_fmu.results.summary.ranges`)."""
    from .results.summary import ranges as line_ranges

    rg = line_ranges(scene, result, t_from)
    s = rg["arc_length"]
    fig, axes = plt.subplots(3, 3, figsize=(16, 12))
    ax = axes[0, 0]
    _band(ax, s, rg["effective_tension"], 1e-3, "effective", "tab:green")
    if np.any(np.isfinite(rg["wall_tension"]["max"])):
        _band(ax, s, rg["wall_tension"], 1e-3, "wall", "tab:blue", static=False)
    if np.any(rg["compression"]):
        ax.plot(s[rg["compression"]], np.zeros(np.count_nonzero(rg["compression"])), "rv",
                ms=4, label="effective compression")
    ax.set_ylabel("tension [kN]")
    ax.set_title("effective and wall tension")
    panels = ((axes[0, 1], "bending_moment", 1e-3, "bending moment [kN.m]", "tab:purple"),
              (axes[0, 2], "curvature", 1.0, "curvature [1/m]", "tab:orange"),
              (axes[1, 0], "von_mises", 1e-6, "von Mises stress [MPa]", "tab:red"))
    for a, q, k, label, c in panels:
        _band(a, s, rg[q], k, q.replace("_", " "), c)
        a.set_ylabel(label)
        a.set_title(label.split(" [")[0])
    ax = axes[1, 1]
    _band(ax, s, rg["utilisation_dnv"], 1.0, "DNV-ST-F201", "tab:brown")
    _band(ax, s, rg["utilisation_api"], 1.0, "API RP 2RD", "tab:gray", static=False)
    ax.axhline(1.0, color="r", lw=0.8)
    ax.set_ylabel("utilisation [-]")
    ax.set_title("utilisation (simplified checks, see results/stress.py)")
    win = _touchdown_window(rg, s)
    for a, q, k, label, c in ((axes[1, 2], "bending_moment", 1e-3, "bending moment [kN.m]",
                               "tab:purple"),
                              (axes[2, 0], "effective_tension", 1e-3,
                               "effective tension [kN]", "tab:green")):
        sel = np.ones_like(s, bool) if win is None else (s >= win[0]) & (s <= win[1])
        _band(a, s[sel], {key: v[sel] for key, v in rg[q].items()}, k, q.replace("_", " "), c)
        if rg["touchdown"] is not None:
            a.axvspan(*rg["touchdown"], color="tab:red", alpha=0.12, label="touchdown range")
        a.set_ylabel(label)
        a.set_title(label.split(" [")[0] + (" at the touchdown" if win else ""))
    for a in list(axes.flat)[:7]:
        a.set_xlabel("arc length from top [m]")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
        a.ticklabel_format(axis="x", useOffset=False)
    ax = axes[2, 1]
    _plan_view(ax, result)
    ax = axes[2, 2]
    ax.axis("off")
    from .results.summary import run_summary, summary_rows
    text = "\n".join(f"{k}: {v}" for k, v in summary_rows(run_summary(scene, result, t_from)))
    ax.text(0.0, 1.0, text, va="top", ha="left", fontsize=7, family="monospace", wrap=True)
    fig.suptitle(title or f"{scene.name}: range graphs over t >= {t_from:g} s")
    fig.tight_layout()
    save_figure(fig, path)
    return rg


def _plan_view(ax, result, snapshots: int = 12) -> None:
    """The line seen from above (x-y), snapshots coloured by time, with the y range of
    every node (the sideways drift the side views cannot show)."""
    idx = np.linspace(0, len(result.time) - 1, min(snapshots, len(result.time))).astype(int)
    cmap = plt.cm.viridis
    for i in idx:
        p = result.position[i]
        ax.plot(p[:, 0], p[:, 1], lw=0.8, color=cmap(i / max(idx[-1], 1)))
    p0 = result.position[0]
    ax.plot(p0[:, 0], p0[:, 1], "k--", lw=0.8, label="static")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.ticklabel_format(useOffset=False)
    y = result.position[:, :, 1]
    ax.set_title(f"plan view (sideways range {np.ptp(y, axis=0).max():.3g} m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(result.time[0], result.time[-1]))
    plt.colorbar(sm, ax=ax, label="time [s]")


def plot_fatigue(result, path: str | Path) -> None:
    """Fatigue damage over the exposure (worst point around the circumference, and the
    range over the points) and life [years] along the arc length."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5))
    s = result.arc_length
    d = result.exposure_damage
    ax.fill_between(s, np.nanmin(d, axis=1), np.nanmax(d, axis=1), alpha=0.3,
                    label="range around the circumference")
    ax.semilogy(s, np.nanmax(d, axis=1), lw=1, label="worst point")
    ax.axhline(1.0, color="r", lw=0.8)
    ax.set_xlabel("arc length from top [m]")
    ax.set_ylabel(f"damage over {result.exposure / 31557600:g} years [-]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax2.semilogy(s, result.life_years, lw=1)
    ax2.set_xlabel("arc length from top [m]")
    ax2.set_ylabel("fatigue life [years]")
    ax2.grid(alpha=0.3, which="both")
    fig.suptitle(f"{result.scene_name}: {result.curve}, SCF {result.scf:g}, "
                 f"{result.window:g} s window")
    fig.tight_layout()
    save_figure(fig, path)


def plot_modes(result, labels: list[str], path: str | Path, count: int = 6) -> None:
    """The lowest ``count`` mode shapes along the arc length: the global translations dx,
    dy, dz of each mode, normalised to its largest, titled with its frequency and its
    label (:func:`pipeline_fmu.modes.mode_labels`)."""
    k = min(count, len(result.frequencies))
    fig, axes = plt.subplots(k, 1, figsize=(11, 1.9 * k + 1), sharex=True, squeeze=False)
    s = result.arc_length
    for i in range(k):
        ax = axes[i, 0]
        u = result.shapes[i][:, :3]
        scale = np.max(np.abs(u)) or 1.0
        for c, name in enumerate(("dx", "dy", "dz")):
            ax.plot(s, u[:, c] / scale, lw=1, label=name)
        f = result.frequencies[i]
        ax.set_title(f"mode {i + 1}: {f:.4g} Hz ({1 / f if f > 0 else float('inf'):.3g} s), "
                     f"{labels[i]}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_ylabel("shape [-]")
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    axes[-1, 0].set_xlabel("arc length from top [m]")
    fig.suptitle(f"{result.scene_name}: mode shapes (translations, global frame)")
    fig.tight_layout()
    save_figure(fig, path)
