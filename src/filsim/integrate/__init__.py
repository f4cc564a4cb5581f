"""Time integrators behind one contract, chosen by name.

Every method provides ``advance(y, t0, t1, h, rtol, atol, fparams, iparams,
max_steps, counters) -> (status, h_next, t_reached)``: it integrates the
packed model in place from ``t0`` to exactly ``t1`` (no interpolation, so
period ends are hit exactly), adds its work to ``counters`` and returns the
step size it would try next. ``METHODS`` maps the names a scene may use to
:class:`Method` records.

``auto`` (the scene's default) is the fastest accurate method for the scene,
chosen in each call from the drag in ``iparams`` and from whether the caller
carries a history (:func:`resolve_method` names it; the work-precision,
spatial and stiffness studies are the evidence):

* local drag, with a history carried from call to call (``simulate``, the
  benchmarks): ``ndf``, the fastest at every tolerance the studies measure
  down to an error of about 3e-11 at T/2, with steps flat in N;
* local drag, without one: ``rodas4``. Each call would restart the NDF at
  order 1 from a small step, which costs little once per period but a great
  deal where a caller advances over short intervals (the tracers' stages);
* Rotne-Prager drag: ``ros34pw2``, the W-method, which keeps its order with
  the approximate banded matrix (the other implicit methods need the exact
  Jacobian).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.jacobian import W_LOCAL
from ..model.rhs import DRAG_ROTNE_PRAGER, I_DRAG
from . import bdf, cash_karp, cvode, radau, rosenbrock, wmethod
from ._common import COUNTER_NAMES, N_COUNTERS, STATUS_MESSAGES, STATUS_OK

__all__ = [
    "METHODS",
    "Method",
    "get_method",
    "resolve_method",
    "COUNTER_NAMES",
    "N_COUNTERS",
    "STATUS_MESSAGES",
    "STATUS_OK",
]


@dataclass(frozen=True)
class Method:
    """A registered integrator: its name, order, kind and ``advance`` function.

    ``new_history``, for a method that carries more than the step size from
    one ``advance`` call to the next (a multistep method's past values), maps
    the number of unknowns to a fresh float64 history array; ``advance`` then
    takes that array as an eleventh argument and updates it in place, and a
    call whose history holds its starting state goes on from it. Without one
    (``None``, the default) every call starts afresh from ``y`` and ``h``.
    """

    name: str
    order: int
    implicit: bool
    description: str
    advance: Callable
    new_history: Callable[[int], np.ndarray] | None = None


def _rosenbrock_method(tableau: rosenbrock.RosenbrockTableau, description: str) -> Method:
    exponent = 1.0 / tableau.error_order
    arrays = (
        tableau.gamma,
        tableau.a,
        tableau.c,
        tableau.m,
        tableau.e,
        tableau.alpha,
        tableau.gamma_sum,
        tableau.new_f,
    )

    def advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
        return rosenbrock.advance(
            y,
            t0,
            t1,
            h,
            rtol,
            atol,
            fparams,
            iparams,
            max_steps,
            counters,
            *arrays,
            W_LOCAL,
            exponent,
        )

    return Method(tableau.name, tableau.order, True, description, advance)


def _ndf_variant(options: int) -> Callable:
    """``advance`` of the NDF with the kernel options ``options`` (``bdf.OPT_*``)."""

    def advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, history=None):
        if history is None:
            history = bdf.new_history(y.shape[0])
        return bdf.advance(
            y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, W_LOCAL, history,
            options, *bdf.no_tangents(y.shape[0]), bdf.no_schedule(),
        )  # fmt: skip

    return advance


def _radau_variant(options: int) -> Callable:
    """``advance`` of Radau IIA with the kernel options ``options`` (``radau.OPT_*``)."""
    tab = radau.TABLEAU

    def advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters):
        return radau.advance(
            y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, W_LOCAL,
            tab["c"], tab["t"], tab["t_inv"], tab["e"], tab["gamma"], tab["alpha"], tab["beta"],
            options,
        )  # fmt: skip

    return advance


def _auto_advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, history=None):
    if iparams[I_DRAG] == DRAG_ROTNE_PRAGER:
        return wmethod.advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters)
    if history is None:
        return _RODAS4_ADVANCE(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters)
    return _NDF_ADVANCE(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, history)


def resolve_method(name: str, drag: str = "local", history: bool = True) -> str:
    """The registered method that ``name`` runs as: ``name`` itself, or for ``auto`` the
    choice for ``drag`` and for a caller that carries a history or not (module docstring)."""
    if name != "auto":
        return name
    if drag == "rotne_prager":
        return "ros34pw2"
    return "ndf" if history else "rodas4"


_NDF_ADVANCE = _ndf_variant(0)

METHODS: dict[str, Method] = {
    "cash_karp": Method(
        "cash_karp",
        cash_karp.ORDER,
        False,
        "explicit adaptive Runge-Kutta, Cash-Karp 5(4) (the paper's method)",
        cash_karp.advance,
    ),
    "rodas3": _rosenbrock_method(
        rosenbrock.RODAS3, "Rosenbrock RODAS3, order 3, L-stable, banded Jacobian"
    ),
    "rodas4": _rosenbrock_method(
        rosenbrock.RODAS4, "Rosenbrock RODAS4, order 4, L-stable, banded Jacobian"
    ),
    "ros34pw2": Method(
        "ros34pw2",
        wmethod.ORDER,
        True,
        "Rosenbrock W-method ROS34PW2, order 3, stiffly accurate; W = banded local-drag "
        "Jacobian (exact for local drag, an approximation for rotne_prager drag)",
        wmethod.advance,
    ),
    "ndf": Method(
        "ndf",
        bdf.ORDER,
        True,
        "variable-order NDF/BDF (orders 1-5, Shampine-Reichelt), simplified Newton with the "
        "banded analytic Jacobian; its history goes on from one call to the next",
        _NDF_ADVANCE,
        bdf.new_history,
    ),
    "radau": Method(
        "radau",
        radau.ORDER,
        True,
        "Radau IIA, 3 stages, order 5, L-stable; simplified Newton with the banded analytic "
        "Jacobian (real and complex block LU); for tight tolerances",
        _radau_variant(0),
    ),
    "cvode": Method(
        "cvode",
        cvode.ORDER,
        True,
        "SUNDIALS CVODE BDF (orders 1-5), banded direct solver, analytic Jacobian",
        cvode.advance,
    ),
}
_RODAS4_ADVANCE = METHODS["rodas4"].advance
METHODS["auto"] = Method(
    "auto",
    bdf.ORDER,
    True,
    "the fastest accurate method for the scene: ndf for local drag (rodas4 where the caller "
    "carries no history), ros34pw2 for rotne_prager drag",
    _auto_advance,
    bdf.new_history,
)


def get_method(name: str) -> Method:
    """Return the registered method ``name`` or raise a ``ValueError`` listing the choices."""
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(
            f"unknown integrator method {name!r}; choose one of {sorted(METHODS)}"
        ) from None
