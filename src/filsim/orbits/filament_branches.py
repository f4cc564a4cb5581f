"""The filament's period-1 (or period-p) orbits followed in mubar: the maps, the frame.

:func:`filament_branches` builds the filament's map at each mubar
(:class:`~filsim.orbits.maps.ShapeMap`: rodas4's residuals, or the NDF with its
steps frozen) and follows an orbit with
:func:`~filsim.orbits.arclength.follow_branches`, in mubar or in ``ln mubar``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from .arclength import ArclengthSettings, Branch, follow_branches

# the settings when none are given: the orbit equations solved to 1e-9
DEFAULT_SETTINGS = ArclengthSettings(tol=1e-9)


def filament_branches(
    scene,
    guess,
    period: int,
    mubar_from: float,
    *,
    direction: float = 1.0,
    rtol: float = 1e-10,
    steps_per_period: int = 1,
    n_shoot: int = 1,
    settings: ArclengthSettings = DEFAULT_SETTINGS,
    switch_doublings: int = 0,
    log_mubar: bool = False,
    log_reference: float | None = None,
    jvp_integrator: str | None = None,
    map_integrator: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Branch]:
    """Branches of a period-``period`` orbit of the filament's map in mubar.

    ``scene`` gives everything but mubar; the map
    (:class:`~filsim.orbits.maps.ShapeMap`, ``steps_per_period``) is integrated with
    rodas4 at ``rtol = atol = rtol`` and differentiated by its tangent equations; with
    ``jvp_integrator`` (``ndf``) the Jacobian-vector products and the dense Jacobians
    come from that method's exact tangent instead
    (:class:`~filsim.orbits.maps.WithProducts`; the NDF's costs a fraction of rodas4's
    per direction), the residuals still from rodas4; with ``map_integrator`` (``ndf``)
    residuals, products and multipliers all come from the NDF with its steps frozen
    (:mod:`filsim.frozen_steps`), smooth to round-off in the orbit and in mubar: the maps
    at every mubar share one book of anchors, cleared at each corrector solve, so a
    solve replays the steps recorded at its predictor, and a point counts once the
    steps recorded at itself hold it (``settings.reanchor_rounds``). The parameter is
    scaled by ``mubar_from`` (a step of 0.01 is 1 % of it); with ``log_mubar`` it is ``ln(mubar /
    mubar_from)`` instead, unscaled (a step of 0.01 is 1 % of the current mubar, the
    natural measure on a log-spaced grid; zero at the start, so that ``dF/dp``'s
    difference step stays that of a scaled parameter), and the branches' parameters and
    brackets are ``ln(mubar / mubar_from)``; with ``log_reference`` too, ``ln(mubar /
    log_reference)`` (one frame for branches started at several mubar, the start at
    ``ln(mubar_from / log_reference)``). ``settings.bounds`` and ``settings.stations``
    are in mubar either way. The orbit measure is Theta (:func:`filsim.shape.theta`,
    radians) at the orbit's first period end. The straight filament is a family of fixed
    points over the orientation (a multiplier 1 everywhere), for which the bordered
    system is singular: follow buckled orbits.
    """
    from .. import shape
    from ..frozen_steps import ScheduleBook
    from ..strobe import with_tangent_method
    from .maps import SEGMENT_ANCHOR_RADIUS, ShapeMap, WithProducts

    base = with_tangent_method(scene.replace({"integrator.rtol": rtol, "integrator.atol": rtol}))

    if jvp_integrator not in (None, "ndf"):
        raise ValueError(f"`jvp_integrator` must be 'ndf' or None, got {jvp_integrator!r}")
    if map_integrator not in (None, "ndf"):
        raise ValueError(f"`map_integrator` must be 'ndf' or None, got {map_integrator!r}")
    if map_integrator is not None and jvp_integrator is not None:
        raise ValueError("`map_integrator: ndf` takes its own products: no `jvp_integrator`")
    book = ScheduleBook(radius=SEGMENT_ANCHOR_RADIUS)

    def map_at(mubar):
        scene_at = base.replace({"filament.mubar": float(mubar)})
        if map_integrator is not None:
            frozen = scene_at.replace({"integrator.method": map_integrator})
            return ShapeMap(
                frozen, jvp_method="tangent", steps_per_period=int(steps_per_period),
                frozen_steps=True, anchor_radius=SEGMENT_ANCHOR_RADIUS,
            ).with_book(book)  # fmt: skip
        residual_map = ShapeMap(
            scene_at, jvp_method="tangent", steps_per_period=int(steps_per_period)
        )
        if jvp_integrator is None:
            return residual_map
        products = scene_at.replace({"integrator.method": jvp_integrator})
        return WithProducts(
            residual_map,
            ShapeMap(products, jvp_method="tangent", steps_per_period=int(steps_per_period)),
        )

    first_map = map_at(mubar_from)

    def theta(orbit):
        return float(shape.theta(first_map.to_positions(orbit[0])))

    start, scale, at = float(mubar_from), abs(float(mubar_from)), map_at
    if log_mubar:
        reference = float(mubar_from if log_reference is None else log_reference)
        if not reference > 0:
            raise ValueError(f"`log_reference` must be positive, got {log_reference}")
        low, high = settings.bounds
        settings = dataclasses.replace(
            settings,
            bounds=tuple(math.log(b / reference) if b > 0 else -math.inf for b in (low, high)),
            stations=tuple(math.log(v / reference) for v in settings.stations if v > 0),
        )
        start, scale = math.log(float(mubar_from) / reference), 1.0

        def at(log_ratio):
            return map_at(reference * math.exp(log_ratio))

    return follow_branches(
        at,
        guess,
        period,
        start,
        direction=direction,
        n_shoot=n_shoot,
        scale=scale,
        settings=settings,
        measure=theta,
        switch_doublings=switch_doublings,
        progress=progress,
    )
