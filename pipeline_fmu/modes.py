"""Natural frequencies and mode shapes, linearised about the static equilibrium:

    (K_t - omega^2 M) phi = 0

with K_t the tangent stiffness (material, geometric, load and seabed stiffness) and M the
consistent mass of the bodies plus added mass and the nodal rotary inertia, on the degrees
of freedom the end conditions leave free. Solved with scipy's shift-invert Lanczos
(``eigsh``) on the symmetric part of K_t (K_t is symmetric at equilibrium up to the
non-conservative load terms).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .chain import Configuration
from .dynamics import DynamicModel, DynamicOptions
from .line import LineModel, build_line
from .results import StaticResult
from .scene import Scene
from .statics import solve_statics


@dataclass
class ModesResult:
    scene_name: str
    frequencies: np.ndarray  # (k,) [Hz]
    shapes: np.ndarray  # (k, N+1, 6) mass-normalised, global frame
    arc_length: np.ndarray  # (N+1,)

    @property
    def periods(self) -> np.ndarray:
        return 1.0 / self.frequencies


def _assemble(blocks_b: np.ndarray, blocks_n: np.ndarray) -> scipy.sparse.csr_matrix:
    nb = blocks_b.shape[0]
    n = 6 * (nb + 1)
    rows, cols, vals = [], [], []
    ii, jj = np.meshgrid(np.arange(12), np.arange(12), indexing="ij")
    for k in range(nb):
        rows.append((6 * k + ii).ravel())
        cols.append((6 * k + jj).ravel())
        vals.append(blocks_b[k].ravel())
    i6, j6 = np.meshgrid(np.arange(6), np.arange(6), indexing="ij")
    for k in range(nb + 1):
        rows.append((6 * k + i6).ravel())
        cols.append((6 * k + j6).ravel())
        vals.append(blocks_n[k].ravel())
    return scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                           np.concatenate(cols))), shape=(n, n))


def free_basis(model: LineModel, R: np.ndarray) -> scipy.sparse.csr_matrix:
    """T (6(N+1) x n_free): the free coordinates (interior nodes, and the end components
    that are not prescribed, in the ends' local bases)."""
    n = 6 * (model.n_bodies + 1)
    cols = []
    for k, end in ((0, model.top), (model.n_bodies, model.bottom)):
        for c in np.flatnonzero(~end.prescribed):
            v = np.zeros(n)
            v[6 * k:6 * k + 6] = end.basis_at(R[k])[:, c]
            cols.append(scipy.sparse.csc_matrix(v[:, None]))
    interior = scipy.sparse.eye(n, format="csc")[:, 6:n - 6]
    return scipy.sparse.hstack([interior] + cols, format="csr")


def natural_modes(scene: Scene, count: int = 10, bodies: int | None = None,
                  statics: StaticResult | None = None) -> ModesResult:
    """The ``count`` lowest natural frequencies [Hz] and mode shapes of ``scene``."""
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    model = build_line(scene, bodies)
    st = statics if statics is not None else solve_statics(scene, bodies=bodies)
    dyn = DynamicModel(model, DynamicOptions(quadratic_velocity_terms=False, drag=False))
    n = model.n_bodies + 1
    cfg = Configuration(st.positions.copy(), st.orientations.copy())
    terms = dyn.terms(cfg, np.zeros((n, 6)), np.zeros((n, 6)), 0.0)
    K = _assemble(terms.Kb, terms.Kn)
    M = _assemble(terms.Mb, terms.Mn)
    T = free_basis(model, cfg.R)
    Kr = (T.T @ K @ T).tocsc()
    Kr = 0.5 * (Kr + Kr.T)
    Mr = (T.T @ M @ T).tocsc()
    Mr = 0.5 * (Mr + Mr.T)
    k = min(count, Kr.shape[0] - 2)
    # a fixed start vector: ARPACK's default is random, so two calls would differ in the
    # last digits
    v0 = np.ones(Kr.shape[0])
    lam, vec = scipy.sparse.linalg.eigsh(Kr, k=k, M=Mr, sigma=-1e-6, which="LM", v0=v0)
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    freqs = np.sqrt(np.maximum(lam, 0.0)) / (2.0 * np.pi)
    shapes = (T @ vec).T.reshape(k, n, 6)
    return ModesResult(scene.name, freqs, shapes, model.s.copy())


def mode_labels(result: ModesResult, scene: Scene) -> list[str]:
    """Each mode labelled by where its translations go, against the vertical plane of the
    line (the scene's plane, else the one through its ends): "in-plane" (less than 5 %
    of the squared translation out of the plane), "out-of-plane" (more than 95 %),
    "mixed" otherwise, and "torsional" when the node rotations move the pipe surface
    (rotation x D/2) more than the translations do."""
    from .plane import plane_normal
    from .plane import scene_plane

    n = scene_plane(scene)
    n = plane_normal(scene) if n is None else np.asarray(n, float)
    d = np.asarray([s.outer_diameter for s in scene.sections])
    from .results.stress import node_sections
    radius = 0.5 * d[node_sections(scene, result.arc_length)]
    labels = []
    for shape in result.shapes:
        u, phi = shape[:, :3], shape[:, 3:]
        trans = float(np.sum(u**2))
        # surface motion by the node rotations (twist, and the slopes of bending, which
        # for the line's long waves stay far below its translations)
        twist = float(np.sum((phi**2).sum(axis=1) * radius**2))
        out = float(np.sum((u @ n) ** 2)) / trans if trans > 0 else 0.0
        if twist > trans:
            labels.append("torsional")
        elif out < 0.05:
            labels.append("in-plane")
        elif out > 0.95:
            labels.append("out-of-plane")
        else:
            labels.append("mixed")
    return labels
