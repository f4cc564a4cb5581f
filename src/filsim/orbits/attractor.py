"""What a trajectory of the period map lives on: distances, returns, Floquet projections.

Measures of a stroboscopic trajectory ``z_n`` (the map's unknowns, :class:`ShapeMap`)
against reference states, each chosen so that a straight filament and a buckled
one are told apart:

* :func:`shape_measures`: the largest ``|kappa| L`` (0 for a straight filament),
  the end-to-end orientation and Theta at every period end;
* :func:`distances`: to a reference ``z*`` in three norms. ``state``:
  ``|z_n - z*| / |z*|`` in all unknowns, the norm of the cycle search's
  recurrences; its ``N - 1`` bond lengths ``l/a`` (each about 1) dominate
  ``|z*|`` (about ``sqrt(N)``), so that a buckled shape with ``kappa L`` of a
  few lies within a few per cent of the straight filament in it. ``curvature``:
  ``|kappa_n - kappa*| / |kappa*|``, the paper's residual norm, shape only.
  ``orientation``: the difference of the end-to-end angles;
* :func:`leading_floquet`: leading multipliers and eigenvectors of ``DP`` at a
  state, by Arnoldi on the tangent map;
* :func:`floquet_coordinates`: ``z_n - z*`` in the real basis of those
  eigenvectors (a complex pair gives its real and imaginary parts), by least
  squares, with the part of ``z_n - z*`` the basis leaves out.

:func:`filsim.studies.fig3.fig3_study_to_file` applies them at one grid point (the
paper's fig.-3 point in ``docs/orbits-fig3.md``) and :func:`filsim.report.fig3.fig3_report`
writes that page's numbers and figure from the file (``python -m filsim.studies.fig3 -h``,
``python -m filsim.report.fig3 -h``).
"""

from __future__ import annotations

import numpy as np

from .maps import ShapeMap


def shape_measures(fmap: ShapeMap, states) -> dict[str, np.ndarray]:
    """``kappa_L_max`` (largest ``|kappa| L``), ``orientation`` [deg] of the end-to-end
    vector and ``theta`` [rad] of each state (M, n)."""
    from .. import shape

    states = np.atleast_2d(states)
    length = fmap.scene.filament.length
    pos = fmap.to_positions(states)
    e = pos[:, -1] - pos[:, 0]
    return {
        "kappa_L_max": np.max(np.abs(fmap.curvature(states)), axis=1) * length,
        "orientation": np.degrees(np.arctan2(e[:, 1], e[:, 0])),
        "theta": np.asarray(shape.theta(pos), dtype=np.float64),
    }


def distances(fmap: ShapeMap, states, reference) -> dict[str, np.ndarray]:
    """Distances of each state (M, n) to ``reference`` (n,) in three norms (module docstring).

    ``curvature`` is NaN for a straight reference (``|kappa*| = 0``); then
    ``kappa_L_max`` of :func:`shape_measures` is the distance.
    """
    states = np.atleast_2d(states)
    ref = np.asarray(reference, dtype=np.float64)
    d_state = np.linalg.norm(fmap.difference(states, ref), axis=1) / np.linalg.norm(ref)
    k_ref = fmap.curvature(ref)
    k_norm = float(np.linalg.norm(k_ref))
    d_kappa = (
        np.linalg.norm(fmap.curvature(states) - k_ref, axis=1) / k_norm
        if k_norm > 0
        else np.full(states.shape[0], np.nan)
    )
    own = shape_measures(fmap, states)["orientation"]
    ref_angle = shape_measures(fmap, ref[None])["orientation"][0]
    d_angle = (own - ref_angle + 180.0) % 360.0 - 180.0
    return {"state": d_state, "curvature": d_kappa, "orientation": d_angle}


def leading_floquet(fmap: ShapeMap, z, n_eig: int = 4, tol: float = 1e-6, ncv: int = 20):
    """Leading eigenvalues (k,) and unit eigenvectors (k, n) of ``DP(z)`` by modulus.

    Implicitly restarted Arnoldi (``scipy.sparse.linalg.eigs``) on the map's
    Jacobian-vector products; each product integrates one period of the
    tangent equations. Returns ``(values, vectors, n_products)``.
    """
    from scipy.sparse.linalg import LinearOperator, eigs

    z = np.asarray(z, dtype=np.float64)
    count = [0]

    def matvec(v):
        count[0] += 1
        return np.asarray(fmap.jvp(z, np.real(np.asarray(v)).ravel(), fmap.steps_per_period))

    op = LinearOperator((z.size, z.size), matvec=matvec, dtype=np.float64)
    vals, vecs = eigs(op, k=int(n_eig), which="LM", tol=tol, ncv=max(ncv, 2 * n_eig + 1))
    order = np.argsort(-np.abs(vals), kind="stable")
    vecs = vecs[:, order].T
    vecs /= np.linalg.norm(vecs, axis=1, keepdims=True)
    return vals[order], vecs, count[0]


def real_basis(values, vectors) -> tuple[np.ndarray, list[str]]:
    """Real directions (k, n) of eigenvectors: a real one as it is, a complex pair as its
    real and imaginary parts (once per pair), each with a label."""
    basis, labels, seen = [], [], set()
    for k, (lam, v) in enumerate(zip(values, vectors, strict=True)):
        if abs(lam.imag) <= 1e-9 * max(abs(lam), 1e-300):
            basis.append(np.real(v))
            labels.append(f"v{k + 1} (real {lam.real:.4g})")
        else:
            key = (round(lam.real, 9), round(abs(lam.imag), 9))
            if key in seen:
                continue
            seen.add(key)
            basis += [np.real(v), np.imag(v)]
            labels += [f"Re v{k + 1} (|{abs(lam):.4g}|)", f"Im v{k + 1}"]
    return np.array(basis), labels


def floquet_coordinates(fmap: ShapeMap, states, reference, basis):
    """Least-squares coordinates (M, k) of ``states - reference`` in ``basis`` (k, n), and
    the fraction of each difference's norm the basis leaves out (M,)."""
    diff = fmap.difference(np.atleast_2d(states), np.asarray(reference, dtype=np.float64))
    coeff, *_ = np.linalg.lstsq(np.asarray(basis).T, diff.T, rcond=None)
    rest = diff - coeff.T @ np.asarray(basis)
    norms = np.linalg.norm(diff, axis=1)
    return coeff.T, np.linalg.norm(rest, axis=1) / np.where(norms > 0, norms, np.nan)


def straightened(fmap: ShapeMap, z) -> np.ndarray:
    """``z`` with every turning angle set to 0 (orientation and bond lengths kept)."""
    out = np.array(z, dtype=np.float64, copy=True)
    out[: fmap.n_beads - 2] = 0.0
    return out


def tangent_lyapunov(fmap: ShapeMap, states, rng=None) -> np.ndarray:
    """``ln |DP(z_n) v_n|`` for each stored state ``z_n`` (M, n), ``v_{n+1}`` the unit image.

    The linear growth rates along a given trajectory (its leading Lyapunov exponent is
    their mean once ``v`` has aligned with the leading direction): the tangent map is
    linearised at each stored state, so that the trajectory's own integration error
    does not enter the separation, as a finite perturbation's would.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    v = rng.standard_normal(np.shape(states)[1])
    v /= np.linalg.norm(v)
    logs = np.empty(len(states))
    for k, z in enumerate(states):
        w = np.asarray(fmap.jvp(z, v, fmap.steps_per_period))
        size = float(np.linalg.norm(w))
        logs[k] = np.log(size)
        v = w / size
    return logs


def _trajectory(run_paths):
    from ..io import read_run, scene_from_dataset

    runs = [read_run(p) for p in run_paths]
    pos = [np.asarray(runs[0]["position"].values)]
    for r in runs[1:]:
        nxt = np.asarray(r["position"].values)
        if not np.allclose(nxt[0], pos[-1][-1], rtol=0, atol=1e-12):
            raise ValueError("each run must start where the one before ends")
        pos.append(nxt[1:])
    return np.concatenate(pos), scene_from_dataset(runs[0]), runs[0]
