"""Shared fixtures: a seeded random generator and small scenes that run in milliseconds."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from filsim.scene import Scene

# A 16-bead filament of the paper's length L = 1.28 (a = 0.0853), bead diameter and fluid as
# in table I, run for one period. Tests override what they need with dotted keys.
SMALL_SCENE: dict[str, Any] = {
    "filament": {"n_beads": 16, "bead_diameter": 0.005, "mubar": 3.0e4},
    "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
    "initial": {"perturbation": {"mode": 1, "amplitude": 1e-2}},
    "integrator": {"method": "rodas4", "rtol": 1e-8, "atol": 1e-10},
    "record": {"periods": 1, "samples_per_period": 4},
}


@pytest.fixture
def rng() -> np.random.Generator:
    """A freshly seeded generator, so that every test draws the same numbers every run."""
    return np.random.default_rng(20240613)


@pytest.fixture
def make_scene() -> Callable[..., Scene]:
    """Factory: ``make_scene({"flow.kind": "none", ...})`` is :data:`SMALL_SCENE` overridden."""

    def factory(overrides: dict[str, Any] | None = None) -> Scene:
        return Scene.from_dict(SMALL_SCENE).replace(overrides or {})

    return factory


@pytest.fixture
def small_scene(make_scene) -> Scene:
    """:data:`SMALL_SCENE` itself."""
    return make_scene()


@pytest.fixture
def bent_chain(rng) -> Callable[[int, int, float], np.ndarray]:
    """Factory ``bent_chain(n_beads, dim, rest_length)`` of random bent chains (N, dim).

    Bond directions are correlated random walks (turning angles of order 0.5 rad), bond
    lengths are ``rest_length`` times a strain of up to 10 %, and the chain sits at a
    random offset of order 1 from the origin (so that round-off in torques is exercised).
    """

    def factory(n_beads: int, dim: int, rest_length: float) -> np.ndarray:
        bonds = np.empty((n_beads - 1, dim))
        direction = rng.normal(size=dim)
        for i in range(n_beads - 1):
            direction /= np.linalg.norm(direction)
            bonds[i] = rest_length * (1.0 + rng.uniform(-0.1, 0.1)) * direction
            direction = direction + 0.5 * rng.normal(size=dim)
        chain = np.vstack([np.zeros(dim), np.cumsum(bonds, axis=0)])
        return chain + rng.normal(size=dim)

    return factory
