"""The stages of one seed's orbit search and the gates between them.

:func:`search_stages` lists the stages that :func:`~filsim.orbits.search.find_cycles`
tries on each seed, in order (:class:`SearchStage`); :class:`StageGates` holds the
residuals that admit the later ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .shooting import CycleResult

# the relative residual at which the paper's solver accepted an orbit: 2e-2 is
# the acceptance of the authors' public code (FlexibleFilament); the paper's
# text does not state it
PAPER_ACCEPT = 2e-2


@dataclass(frozen=True)
class StageGates:
    """The residuals that decide which stage of a seed's search runs next.

    All are relative residuals ``|F|/|X|`` of the best period-end iterate so
    far (:class:`SearchStage`).

    polish_below_tol
        The polish (``polish_iter`` iterations with the accurate map's own
        Jacobian) runs when that residual is below ``polish_below_tol * tol``:
        an inexact Jacobian converges linearly, and within two decades of
        ``tol`` a few exact iterations finish quadratically.
    refine_below
        The relaxed retry, Newton–Picard and the inner shooting points started
        from the period-end iterate run only below this; above it the iterate
        is no better than the seed, and the inner shooting points start from
        the trajectory again.
    fallback_below
        The fallback map's stage (``fallback_iter`` iterations on a second map,
        rodas4's for the frozen-step NDF) runs only below this: where the
        search's map ended beside an orbit (a frozen-NDF solution that its
        own re-anchored steps do not hold, or a stall), not where it is still
        far from one.
    known_below
        Before the fallback's stage, an iterate below this whose period ends
        repeat an orbit converged earlier at the cell (within
        ``ACROSS_MAPS_TOL``, traversed ``p / d`` times) is counted as that
        orbit, without the fallback. On the paper config's grid (38 cells of
        the search to period 12) 74 of the 87 orbits that the fallback
        converged were orbits found before, 4,008 s of the 12,165 s the
        cells' attempts took; 65 of them came from iterates below 1e-8.
    seed_inner_below
        The inner shooting points started from the seed run only when the
        period-end stage ended below this. Over the same 38 cells none of
        the 68 seeds whose period-end stage ended at 1e-2 or above converged
        with inner points (1,270 s), while 5 of the 68 between 1e-3 and 1e-2 did.
    near_miss_below
        With ``near_miss_floquet``, the best failed iterate of a period that
        did not converge gets its leading multipliers when its residual is
        below this (2e-2, the acceptance of the authors' public code,
        FlexibleFilament: what that code would have counted as an orbit).
    """

    polish_below_tol: float = 100.0
    refine_below: float = 1e-3
    fallback_below: float = 1e-4
    known_below: float = 1e-8
    seed_inner_below: float = 1e-2
    near_miss_below: float = PAPER_ACCEPT


DEFAULT_GATES = StageGates()


@dataclass(frozen=True)
class SearchStage:
    """One stage of a seed's search, as :func:`search_stages` lists them.

    name
        ``"shooting"`` (one map step per period: the only stage),
        ``"period_end"``, ``"polish"``, ``"relaxed"``, ``"newton_picard"``,
        ``"inner_from_iterate"`` or ``"inner_from_seed"``.
    label, announce
        How the log names the stage after it ran, and what it says before it
        when an earlier stage has failed.
    enter_below
        Entry gate: the stage runs only when the best iterate of the earlier
        stages has a relative residual below this. ``inf``: no gate (it runs
        even when no earlier stage did); a finite gate needs an iterate.
    start
        Where its Newton iterate starts: ``"seed"`` (the trajectory's points
        at the segment starts), ``"seed_every_step"`` (the trajectory's
        period ends and the map steps from each), ``"iterate_points"`` (the
        best iterate's shooting points) or ``"iterate_point"`` (its first
        point).
    final
        Its result is the seed's, converged or not; otherwise a failure
        hands the better of its and the earlier iterate on.
    at_period_ends
        Shooting points at period ends only (the map with one step per
        period).
    every_step
        A shooting point at every map step (``p s`` of them).
    max_iter
        Iterations (None: the solver's ``max_iter``).
    coarse, jacobian_map
        Use the solver's ``coarse_map`` / ``jvp_map`` (when given); False:
        the accurate map throughout.
    relax_periods
        Turns of the map applied to each trial point (:func:`periodic_orbit`).
    on_fallback
        Residuals on the solver's ``fallback_map`` instead of the search's map,
        with the search's map's products as its Jacobian.
    picard_basis
        ``> 0``: Newton–Picard (:func:`newton_picard`) with that many dominant
        directions instead of Newton–Krylov.
    """

    name: str
    label: str = ""
    announce: str = ""
    enter_below: float = math.inf
    start: str = "seed"
    final: bool = False
    at_period_ends: bool = False
    every_step: bool = False
    max_iter: int | None = None
    coarse: bool = True
    jacobian_map: bool = True
    relax_periods: int = 0
    on_fallback: bool = False
    picard_basis: int = 0

    def admits(self, best: CycleResult | None) -> bool:
        """Whether the stage runs after earlier stages whose best iterate is ``best``."""
        if math.isinf(self.enter_below):
            return True
        return best is not None and best.residual_norm < self.enter_below


def search_stages(
    steps_per_period: int,
    *,
    tol: float,
    period_ends: bool = True,
    first_iter: int = 5,
    polish_iter: int = 0,
    relax_periods: int = 0,
    picard_iter: int = 0,
    picard_basis: int = 6,
    fallback_iter: int = 0,
    gates: StageGates = DEFAULT_GATES,
) -> list[SearchStage]:
    """The stages that :func:`find_cycles` tries on each seed, in order.

    A seed's search runs down the list; a stage whose gate does not admit the
    best iterate so far is skipped, a converged stage ends the seed's search,
    and so does the first ``final`` stage that runs. ``steps_per_period = s``
    of the map; ``period_ends``: whether it has ``with_steps_per_period``.
    With ``fallback_iter > 0`` the relaxed retry runs on the fallback map too.
    The other settings are those of :func:`find_cycles`.
    """
    s = int(steps_per_period)
    if s == 1:
        return [SearchStage("shooting", final=True)]
    inner = f"{s} points per period"
    next_inner = f"{s} shooting points per period next"
    stages = []
    if first_iter > 0 and period_ends:
        # shooting at period ends first: where the orbit is not strongly
        # unstable it converges in a few iterations, while points inside
        # the period, which the buckling half amplifies and the stretching
        # half contracts again, make the linear model poor (ratio ~ -1e6
        # for the full step) and the trust region crawls
        stages.append(
            SearchStage(
                "period_end",
                label="period-end shooting",
                at_period_ends=True,
                max_iter=int(first_iter),
            )
        )
        if polish_iter > 0:
            # the tail of linear convergence that the looser Jacobian leaves
            stages.append(
                SearchStage(
                    "polish",
                    label="period-end shooting, polished",
                    announce=f"{polish_iter} iterations with the accurate map's Jacobian",
                    enter_below=gates.polish_below_tol * tol,
                    start="iterate_points",
                    at_period_ends=True,
                    max_iter=int(polish_iter),
                    coarse=False,
                    jacobian_map=False,
                )
            )
        if fallback_iter > 0:
            # a second map for the iterates the first one will not accept: most are
            # frozen-NDF solutions at 1e-11 that the steps recorded at their own points
            # do not hold, which rodas4's map converges in a few iterations
            stages.append(
                SearchStage(
                    "fallback",
                    label="period-end shooting on the fallback map",
                    announce=f"{fallback_iter} iterations on the fallback map from that iterate",
                    enter_below=gates.fallback_below,
                    start="iterate_points",
                    at_period_ends=True,
                    max_iter=int(fallback_iter),
                    coarse=False,
                    on_fallback=True,
                )
            )
        if relax_periods > 0:
            # from the seed, not from that iterate: where Newton crawled it can
            # end beside an unstable direction that the relaxation amplifies
            stages.append(
                SearchStage(
                    "relaxed",
                    label="period-end shooting, relaxed",
                    announce="again from the seed with trial points relaxed by "
                    f"{relax_periods} turns",
                    enter_below=gates.refine_below,
                    at_period_ends=True,
                    max_iter=int(first_iter),
                    coarse=False,
                    relax_periods=int(relax_periods),
                    on_fallback=fallback_iter > 0,
                )
            )
        if picard_iter > 0:
            stages.append(
                SearchStage(
                    "newton_picard",
                    label="Newton-Picard",
                    announce="Newton-Picard from that iterate",
                    enter_below=gates.refine_below,
                    start="iterate_point",
                    at_period_ends=True,
                    max_iter=int(picard_iter),
                    picard_basis=int(picard_basis),
                )
            )
        # continue from its iterate: the inner points are its images; without
        # the coarse map: its own error, amplified over the segments, is above
        # this residual at large mubar and would lead Newton away
        stages.append(
            SearchStage(
                "inner_from_iterate",
                label=inner,
                announce=next_inner,
                enter_below=gates.refine_below,
                start="iterate_point",
                final=True,
                every_step=True,
                coarse=False,
            )
        )
    stages.append(
        SearchStage(
            "inner_from_seed",
            label=inner,
            announce=next_inner,
            # after a period-end stage, only where it came near an orbit
            enter_below=gates.seed_inner_below if stages else math.inf,
            start="seed_every_step",
            final=True,
        )
    )
    return stages
