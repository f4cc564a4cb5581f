"""Scenes: frozen, validated descriptions of what to simulate.

A scene has six sections (filament, fluid, flow, initial, integrator,
record). It loads from nested dictionaries or YAML, accepts dotted overrides
(``flow.sigma=0.75``), rejects unknown keys and out-of-range values with a
message naming the key, and converts between the paper's dimensionless
groups and dimensional model parameters in one place (:meth:`Scene.derived`).

Units are those of the paper (table I); any consistent set works. The
defaults are the paper's: N = 256, L = 1.28, d = 0.005, eta = 10, S = 2,
K = 16, with mubar = 3.35e5 and sigma = 1 as a representative point.

Conventions that matter for reproducing the paper:

* ``mubar = 8 pi eta S L^4 / B`` (paper eq. 9a); give either ``mubar`` or
  ``bending_modulus`` and the other is derived.
* ``K = H a^2 / B`` (paper eq. 9c), so ``H = K B / a^2`` with ``a = L/(N-1)``.
  The authors' code used ``H = 16 B / d^2``, which differs by 0.8 % at the
  paper's parameters.
* The bending energy is ``(B/a) sum (1 - cos(angle))``: see
  :mod:`filsim.model.forces` for why this, not the paper's printed form.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .integrate import METHODS
from .model.rhs import DRAG_KINDS, FLOW_KINDS, N_FPARAMS, N_IPARAMS

# K of an "inextensible" filament. Bond strain scales as 1/K: K = 16 lets the
# length change by 0.5 % (mubar 3.35e5) to 5 % (3.35e6) within a period;
# K = 1e4 keeps it at 1e-5 to 1e-4, at about ten times the cost per period
# with rodas4 (stiffer springs make the linearly implicit step fight the
# springs' geometric nonlinearity: K = 1e5 costs three times more again).
INEXTENSIBLE_K = 1.0e4

# Methods valid with non-local drag: a W-method, which keeps its order with an
# approximate Jacobian, the explicit reference, and auto (which picks the W-method).
NONLOCAL_METHODS = ("ros34pw2", "cash_karp", "auto")

OBSERVABLES = (
    "curvature",
    "theta",
    "energy",
    "length",
    "end_to_end",
    "self_crossing",
)


def grid_label(value: float) -> str:
    """Canonical text of a parameter value (mubar, sigma, a tolerance) in file names
    (``3.35e5`` -> ``335000``): the workflow's, the ledger's and the mixing studies'."""
    return f"{float(value):.6g}"


class SceneError(ValueError):
    """A scene key has a bad value; the message names the key, value and what is allowed."""


def _fail(key: str, value: Any, allowed: str) -> None:
    raise SceneError(f"{key} = {value!r}: {allowed}")


def _check_number(key, value, *, minimum=None, exclusive_minimum=None, maximum=None, integer=False):
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        _fail(key, value, "must be a number" + number_text_hint(value))
    # finiteness first: int(nan) and int(inf) raise errors that name no key
    if not math.isfinite(float(value)):
        _fail(key, value, "must be finite")
    if integer and float(value) != int(value):
        _fail(key, value, "must be an integer")
    if exclusive_minimum is not None and not value > exclusive_minimum:
        _fail(key, value, f"must be > {exclusive_minimum}")
    if minimum is not None and value < minimum:
        _fail(key, value, f"must be >= {minimum}")
    if maximum is not None and value > maximum:
        _fail(key, value, f"must be <= {maximum}")


_YAML_TEXT_EXPONENT = re.compile(r"([+-]?)(\d*)(?:\.(\d*))?[eE]([+-]?)(\d+)")


def number_text_hint(value: Any) -> str:
    """Why a number the user wrote arrived as text, and how to write it: '' if it is no number.

    YAML 1.1 reads a float only with a dot and a signed exponent, so ``3.35e5``
    and ``1e-4`` are text; the hint quotes what was written and its fix
    (``3.35e+5``, ``1.0e-4``).
    """
    if not isinstance(value, str):
        return ""
    try:
        float(value)
    except ValueError:
        return ""
    text = value.strip()
    match = _YAML_TEXT_EXPONENT.fullmatch(text)
    if match and (match.group(2) or match.group(3)):
        sign, whole, frac, exp_sign, exp = match.groups()
        fixed = f"{sign}{whole or '0'}.{frac or '0'}e{exp_sign or '+'}{exp}"
        if fixed.lower() != text.lower():
            return f" (YAML reads {text} as text; write {fixed})"
    return f" ({text!r} is text, not a number: write it without quotes)"


@dataclass(frozen=True)
class Filament:
    """The bead-spring filament.

    n_beads: number of beads N (>= 3). length: contour length L [length].
    bead_diameter: d [length], at most the rest bond length a = L/(N-1).
    mubar: elasto-viscous number 8 pi eta S L^4 / B (or give bending_modulus).
    bending_modulus: B [energy length]. K: stretching-to-bending ratio H a^2/B.
    dim: 2 (planar, the paper) or 3.
    inextensible: replace the paper's penalty springs (K) by springs with
    K = INEXTENSIBLE_K (1e4), so stiff that the length changes by 1e-5 to
    1e-4 over the paper's range; only implicit integrators can afford them.
    """

    n_beads: int = 256
    length: float = 1.28
    bead_diameter: float = 0.005
    mubar: float | None = 3.35e5
    bending_modulus: float | None = None
    K: float = 16.0
    dim: int = 2
    inextensible: bool = False

    def validate(self) -> None:
        _check_number("filament.n_beads", self.n_beads, minimum=3, integer=True)
        _check_number("filament.length", self.length, exclusive_minimum=0)
        _check_number("filament.bead_diameter", self.bead_diameter, exclusive_minimum=0)
        if (self.mubar is None) == (self.bending_modulus is None):
            _fail(
                "filament.mubar",
                self.mubar,
                "give exactly one of filament.mubar and filament.bending_modulus "
                f"(bending_modulus = {self.bending_modulus!r})",
            )
        if self.mubar is not None:
            _check_number("filament.mubar", self.mubar, exclusive_minimum=0)
        if self.bending_modulus is not None:
            _check_number("filament.bending_modulus", self.bending_modulus, exclusive_minimum=0)
        _check_number("filament.K", self.K, exclusive_minimum=0)
        if not isinstance(self.inextensible, bool):
            _fail("filament.inextensible", self.inextensible, "must be true or false")
        if self.dim not in (2, 3) or isinstance(self.dim, bool):
            _fail("filament.dim", self.dim, "must be 2 or 3")
        rest = self.length / (self.n_beads - 1)
        if self.bead_diameter > rest * (1 + 1e-12):
            _fail(
                "filament.bead_diameter",
                self.bead_diameter,
                f"must not exceed the rest bond length a = L/(N-1) = {rest:.6g} "
                "(beads would overlap); lower n_beads or bead_diameter",
            )


@dataclass(frozen=True)
class Fluid:
    """The fluid. viscosity: eta [energy time / length^3]. drag: 'local' (isotropic,
    the paper's model) or 'rotne_prager' (hydrodynamic interactions between the beads,
    filsim.model.mobility; O(N^2) per evaluation, use integrator.method 'ros34pw2')."""

    viscosity: float = 10.0
    drag: str = "local"

    def validate(self) -> None:
        _check_number("fluid.viscosity", self.viscosity, exclusive_minimum=0)
        if self.drag not in DRAG_KINDS:
            _fail("fluid.drag", self.drag, f"must be one of {sorted(DRAG_KINDS)}")


@dataclass(frozen=True)
class Flow:
    """Background shear U0 = gdot(t) y x_hat.

    kind: 'periodic_shear' (gdot = S sin(omega t), the paper), 'steady_shear'
    (gdot = S) or 'none'. shear_rate: S [1/time]. sigma: omega/S; the period
    T = 2 pi/omega is also the sampling interval for the other kinds.
    """

    kind: str = "periodic_shear"
    shear_rate: float = 2.0
    sigma: float = 1.0

    def validate(self) -> None:
        if self.kind not in FLOW_KINDS:
            _fail("flow.kind", self.kind, f"must be one of {sorted(FLOW_KINDS)}")
        _check_number("flow.shear_rate", self.shear_rate, exclusive_minimum=0)
        _check_number("flow.sigma", self.sigma, exclusive_minimum=0)


@dataclass(frozen=True)
class Perturbation:
    """Seed of buckling on a straight filament (a straight one stays straight).

    Displacement normal to the filament, in the flow plane:
    ``amplitude * L * sin(mode * pi * s / L)``, plus Gaussian noise of standard
    deviation ``noise * L`` on every coordinate (drawn with ``seed``).
    In 3-D, ``out_of_plane`` adds ``out_of_plane * L * sin(mode pi s/L)`` along z.
    """

    mode: int = 1
    amplitude: float = 1e-4
    noise: float = 0.0
    out_of_plane: float = 0.0
    seed: int = 0

    def validate(self) -> None:
        _check_number("initial.perturbation.mode", self.mode, minimum=0, integer=True)
        _check_number("initial.perturbation.amplitude", self.amplitude)
        _check_number("initial.perturbation.noise", self.noise, minimum=0)
        _check_number("initial.perturbation.out_of_plane", self.out_of_plane)
        _check_number("initial.perturbation.seed", self.seed, minimum=0, integer=True)


@dataclass(frozen=True)
class Initial:
    """Initial shape: 'straight' (along y, centred on the origin, perturbed) or 'file'.

    file: CSV with columns i,x,y[,z] or a filsim NetCDF (its last period end).
    """

    kind: str = "straight"
    file: str | None = None
    perturbation: Perturbation = field(default_factory=Perturbation)

    def validate(self) -> None:
        if self.kind not in ("straight", "file"):
            _fail("initial.kind", self.kind, "must be 'straight' or 'file'")
        if self.kind == "file":
            if not self.file:
                _fail("initial.file", self.file, "a path is required when initial.kind = 'file'")
            if not Path(self.file).is_file():
                _fail("initial.file", self.file, "file does not exist")
        self.perturbation.validate()


@dataclass(frozen=True)
class Integrator:
    """Time integration. method: a name in filsim.integrate.METHODS; ``auto`` picks the
    fastest accurate one for the scene (filsim.integrate.resolve_method; a run's file
    records the choice as ``integrator.method_resolved``).

    rtol, atol: tolerances of the mixed error norm (atol in length units).
    max_steps: limit on steps per sampling interval; first_step: 0 picks one.
    """

    method: str = "auto"
    rtol: float = 1e-6
    atol: float = 1e-6
    max_steps: int = 100_000_000
    first_step: float = 0.0

    def validate(self) -> None:
        if self.method not in METHODS:
            _fail("integrator.method", self.method, f"must be one of {sorted(METHODS)}")
        _check_number("integrator.rtol", self.rtol, minimum=1e-14, maximum=0.1)
        _check_number("integrator.atol", self.atol, exclusive_minimum=0)
        _check_number("integrator.max_steps", self.max_steps, minimum=1, integer=True)
        _check_number("integrator.first_step", self.first_step, minimum=0)


@dataclass(frozen=True)
class Record:
    """What to record. periods: number of periods P to run. samples_per_period:
    extra samples m inside each period (0: period ends only). observables: the
    subset of filsim.scene.OBSERVABLES to compute (positions are always kept).
    """

    periods: int = 2
    samples_per_period: int = 0
    observables: tuple[str, ...] = OBSERVABLES

    def validate(self) -> None:
        _check_number("record.periods", self.periods, minimum=0, integer=True)
        _check_number("record.samples_per_period", self.samples_per_period, minimum=0, integer=True)
        for name in self.observables:
            if name not in OBSERVABLES:
                _fail("record.observables", name, f"each must be one of {list(OBSERVABLES)}")


SECTIONS = {
    "filament": Filament,
    "fluid": Fluid,
    "flow": Flow,
    "initial": Initial,
    "integrator": Integrator,
    "record": Record,
}
# Pairs where giving one key means the other is derived from it.
_EXCLUSIVE = {("filament", "bending_modulus"): "mubar", ("filament", "mubar"): "bending_modulus"}


@dataclass(frozen=True)
class Derived:
    """Dimensional model parameters derived from a scene (units as the scene)."""

    rest_length: float  # a = L/(N-1)
    bending_modulus: float  # B
    mubar: float
    stretch_modulus: float  # H = K B / a^2
    mobility: float  # mu0 = 1/(3 pi eta d)
    omega: float  # sigma * S
    period: float  # T = 2 pi / omega


@dataclass(frozen=True)
class Scene:
    """A validated simulation scene; build with :func:`load_scene` or :meth:`from_dict`."""

    filament: Filament = field(default_factory=Filament)
    fluid: Fluid = field(default_factory=Fluid)
    flow: Flow = field(default_factory=Flow)
    initial: Initial = field(default_factory=Initial)
    integrator: Integrator = field(default_factory=Integrator)
    record: Record = field(default_factory=Record)

    def __post_init__(self):
        for name in SECTIONS:
            section = getattr(self, name)
            _normalise(section)
            section.validate()
        if self.filament.inextensible and not METHODS[self.integrator.method].implicit:
            _fail(
                "integrator.method",
                self.integrator.method,
                "an explicit method cannot afford inextensible springs (its step would be "
                "held below 1e-9 of a period); use an implicit method such as rodas4",
            )

    # ---- conversions -------------------------------------------------
    @property
    def stretch_ratio(self) -> float:
        """The K in force: the scene's, or INEXTENSIBLE_K for an inextensible filament."""
        return INEXTENSIBLE_K if self.filament.inextensible else float(self.filament.K)

    def derived(self) -> Derived:
        fil, fluid, flow = self.filament, self.fluid, self.flow
        rest = fil.length / (fil.n_beads - 1)
        scale = 8.0 * math.pi * fluid.viscosity * flow.shear_rate * fil.length**4
        if fil.mubar is not None:
            mubar = float(fil.mubar)
            bending = scale / mubar
        else:
            bending = float(fil.bending_modulus)
            mubar = scale / bending
        omega = flow.sigma * flow.shear_rate
        return Derived(
            rest_length=rest,
            bending_modulus=bending,
            mubar=mubar,
            stretch_modulus=self.stretch_ratio * bending / rest**2,
            mobility=1.0 / (3.0 * math.pi * fluid.viscosity * fil.bead_diameter),
            omega=omega,
            period=2.0 * math.pi / omega,
        )

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """The model as ``(fparams, iparams)`` arrays for the kernels (filsim.model.rhs)."""
        d = self.derived()
        fparams = np.empty(N_FPARAMS)
        fparams[:] = [
            d.mobility,
            d.bending_modulus / d.rest_length,
            d.stretch_modulus / d.rest_length,
            d.rest_length,
            self.flow.shear_rate,
            d.omega,
            self.fluid.viscosity,
            0.5 * self.filament.bead_diameter,
        ]
        iparams = np.empty(N_IPARAMS, dtype=np.int64)
        iparams[:] = [
            self.filament.n_beads,
            self.filament.dim,
            FLOW_KINDS[self.flow.kind],
            DRAG_KINDS[self.fluid.drag],
        ]
        return fparams, iparams

    # ---- dictionaries ------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def flat(self) -> dict[str, Any]:
        """Flat ``section.key`` mapping of every parameter (for NetCDF attributes)."""
        out: dict[str, Any] = {}

        def walk(prefix, obj):
            for key, val in obj.items():
                name = f"{prefix}.{key}" if prefix else key
                if isinstance(val, dict):
                    walk(name, val)
                else:
                    out[name] = val

        walk("", self.to_dict())
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> Scene:
        data = data or {}
        if not isinstance(data, dict):
            raise SceneError(f"scene must be a mapping of sections, got {type(data).__name__}")
        sections = {}
        for name, value in data.items():
            if name not in SECTIONS:
                raise SceneError(
                    f"{name} = {value!r}: unknown scene section; allowed: {sorted(SECTIONS)}"
                )
            if value is not None and not isinstance(value, dict):
                raise SceneError(f"{name} = {value!r}: must be a mapping of keys")
        for name, klass in SECTIONS.items():
            sections[name] = _build_section(name, klass, data.get(name) or {})
        return cls(**sections)

    def replace(self, overrides: dict[str, Any]) -> Scene:
        """A new scene with dotted-key overrides applied (``{'flow.sigma': 0.75}``)."""
        data = self.to_dict()
        for key, value in overrides.items():
            _set_dotted(data, key, value)
        return Scene.from_dict(data)

    def at_point(
        self,
        mubar: float | None = None,
        sigma: float | None = None,
        periods: int | None = None,
    ) -> Scene:
        """This scene at the point (``mubar``, ``sigma``) of the paper's plane, run ``periods``.

        The one way from a grid point to a scene: the workflow's runs, the
        phase, orbit, mixing, drag and benchmark studies and the command line
        all build their scenes here. ``mubar`` is the elasto-viscous number
        (the bending modulus follows from it), ``sigma`` is omega / S,
        ``periods`` the number of periods recorded; one left at None keeps
        the scene's value. Values are validated as every scene key is.
        """
        overrides: dict[str, Any] = {}
        if mubar is not None:
            overrides["filament.mubar"] = mubar
        if sigma is not None:
            overrides["flow.sigma"] = sigma
        if periods is not None:
            overrides["record.periods"] = periods
        return self.replace(overrides) if overrides else self

    def at_resolution(self, n_beads: int) -> Scene:
        """The same filament with ``n_beads`` beads and the same bead diameter to bond ratio.

        Keeping ``d/a`` fixed keeps the drag per unit length, hence the
        continuum limit; the other parameters (L, mubar, K) are unchanged.
        """
        fil = self.filament
        ratio = fil.bead_diameter / (fil.length / (fil.n_beads - 1))
        return self.replace(
            {
                "filament.n_beads": int(n_beads),
                "filament.bead_diameter": ratio * fil.length / (int(n_beads) - 1),
            }
        )


def _normalise(section) -> None:
    """Make a section's values plain Python in place: numpy scalars become Python
    scalars (YAML and NetCDF writers reject numpy types) and integral floats in
    integer fields become ``int`` (``n_beads: 32.0`` would pass validation and then
    break array shapes). Anything else is left for ``validate`` to judge."""
    for f in dataclasses.fields(section):
        value = getattr(section, f.name)
        if dataclasses.is_dataclass(value):
            _normalise(value)
            continue
        if isinstance(value, np.generic):
            value = value.item()
        elif isinstance(value, tuple):
            value = tuple(v.item() if isinstance(v, np.generic) else v for v in value)
        if f.type == "int" and isinstance(value, float) and value.is_integer():
            value = int(value)
        object.__setattr__(section, f.name, value)


def _build_section(prefix: str, klass, values: dict[str, Any]):
    allowed = {f.name: f for f in dataclasses.fields(klass)}
    kwargs = {}
    given = set(values)
    for key, value in values.items():
        if key not in allowed:
            raise SceneError(f"{prefix}.{key} = {value!r}: unknown key; allowed: {sorted(allowed)}")
        if key == "perturbation":
            value = _build_section(f"{prefix}.perturbation", Perturbation, value or {})
        elif key == "observables":
            if isinstance(value, str):
                value = [value]
            value = tuple(value)
        kwargs[key] = value
    for (section, key), other in _EXCLUSIVE.items():
        if section == prefix and key in given and other not in given:
            kwargs[other] = None
    return klass(**kwargs)


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if parts[0] not in SECTIONS:
        raise SceneError(
            f"{key} = {value!r}: unknown scene section {parts[0]!r}; allowed: {sorted(SECTIONS)}"
        )
    node = data
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            raise SceneError(f"{key}: {part!r} is not a section")
        node = node[part]
    leaf = parts[-1]
    if leaf not in node:
        raise SceneError(f"{key} = {value!r}: unknown key; allowed: {sorted(node)}")
    node[leaf] = value
    partner = _EXCLUSIVE.get((parts[0], leaf)) if len(parts) == 2 else None
    if partner is not None and value is not None:
        node[partner] = None


# YAML 1.1 reads 1e-4 and 3.35e5 (no dot, or no exponent sign) as text; on a
# command line they are plainly meant as numbers
_EXPONENT_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+")


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE`` with VALUE read as YAML (numbers, lists, null, strings).

    A value in exponent notation is a number even where YAML would read text
    (``1e-4``).
    """
    if "=" not in text:
        raise SceneError(f"override {text!r}: expected KEY=VALUE, e.g. flow.sigma=0.75")
    key, raw = text.split("=", 1)
    if _EXPONENT_NUMBER.fullmatch(raw.strip()):
        return key.strip(), float(raw)
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as err:
        raise SceneError(f"override {text!r}: value is not valid YAML ({err})") from None
    return key.strip(), value


def load_scene(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> Scene:
    """Load a scene from a YAML file (or the defaults) and apply dotted overrides."""
    data: dict[str, Any] = {}
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise SceneError(f"scene file {str(path)!r}: file does not exist")
        try:
            loaded = yaml.safe_load(path.read_text())
        except yaml.YAMLError as err:
            raise SceneError(f"scene file {str(path)!r}: not valid YAML ({err})") from None
        data = loaded or {}
    scene = Scene.from_dict(data)
    return scene.replace(overrides) if overrides else scene
