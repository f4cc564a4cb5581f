"""A followed branch as a dataset (:func:`branches_dataset`): its points with their
multipliers and orbits, the branches' work and the bifurcations located on them."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .arclength import Branch

# the variables of one converged orbit on a branch (a point or a station):
# (name, dtype, value of a BranchPoint, long name); "" names the continuation parameter
_ORBIT_VARIABLES = (
    ("arclength", np.float64, lambda p: p.arclength,
     "pseudo-arclength s along the branch (parameter divided by its scale)"),
    ("", np.float64, lambda p: p.parameter, "continuation parameter {parameter}"),
    ("measure", np.float64, lambda p: p.measure, "orbit measure of the branch"),
    ("residual", np.float64, lambda p: p.residual,
     "relative residual |F|/|Y| of the orbit equations"),
    ("n_iter", np.int32, lambda p: p.n_iter, "corrector iterations"),
    ("stable", np.int8, lambda p: p.stable,
     "1 if every Floquet multiplier is inside the unit circle"),
    ("n_unstable", np.int32, lambda p: p.n_unstable, "Floquet multipliers outside the unit circle"),
    ("minimal_period", np.int32, lambda p: p.minimal_period, "minimal period of the orbit"),
)  # fmt: skip


def _orbit_variables(records, dim, prefix, parameter, n_mult, size, where=""):
    """``(data, long names)`` of ``records`` ((branch, BranchPoint) pairs) along
    dimension ``dim``, each name with ``prefix`` and each long name with ``where``."""
    mult = np.full((len(records), n_mult), np.nan + 0j)
    state = np.full((len(records), size), np.nan)
    for i, (_, pt) in enumerate(records):
        mult[i, : pt.floquet.size] = pt.floquet
        state[i, : pt.orbit.shape[1]] = pt.orbit[0]
    data = {f"{dim}_branch": ((dim,), np.array([b for b, _ in records], dtype=np.int32))}
    meta = {f"{dim}_branch": f"branch the {dim} belongs to"}
    for name, dtype, get, text in _ORBIT_VARIABLES:
        key = prefix + (name or parameter)
        data[key] = ((dim,), np.array([get(pt) for _, pt in records], dtype=dtype))
        meta[key] = text.format(parameter=parameter) + where
    data[prefix + "floquet_real"] = ((dim, "multiplier"), mult.real.copy())
    data[prefix + "floquet_imag"] = ((dim, "multiplier"), mult.imag.copy())
    data[prefix + "state"] = ((dim, "component"), state)
    meta[prefix + "floquet_real"] = "Floquet multiplier, real part" + where
    meta[prefix + "floquet_imag"] = "Floquet multiplier, imaginary part" + where
    meta[prefix + "state"] = "first orbit point" + where
    return data, meta


def branches_dataset(
    branches: Sequence[Branch], parameter: str, attrs: dict | None = None, *, settings=None
):
    """Dataset of branches, ready for :func:`filsim.io.write_dataset`.

    Dimensions ``point`` (every point of every branch, branch by branch),
    ``branch``, ``bifurcation``, ``multiplier``, ``component``. Per point:
    ``branch``, ``arclength``, the parameter (named ``parameter``),
    ``measure``, ``residual``, ``n_iter``, ``stable``, ``n_unstable``,
    ``minimal_period``, ``floquet_real``/``floquet_imag(point, multiplier)``,
    ``state(point, component)`` (first orbit point). Per branch:
    ``branch_period``, ``branch_origin``, ``branch_message``,
    ``branch_map_evaluations``, ``branch_jvp``, ``branch_wall_time_s``. Per
    bifurcation: ``bifurcation_kind``, ``bifurcation_branch``,
    ``bifurcation_point`` (the point before it), ``bifurcation_parameter``
    (estimate), ``bifurcation_low``/``bifurcation_high`` (the bracket),
    ``bifurcation_multiplier_real``/``_imag``. Per station (dimension ``station``: a
    branch's orbit converged at one of ``ArclengthSettings.stations``, the parameter
    fixed): ``station_branch``, ``station_<parameter>``, ``station_arclength``,
    ``station_measure``, ``station_residual``, ``station_n_iter``, ``station_stable``,
    ``station_n_unstable``, ``station_minimal_period``,
    ``station_floquet_real``/``_imag(station, multiplier)``,
    ``station_state(station, component)``. Attributes: ``attrs``, the
    settings (``arclength.*``) and :func:`filsim.io.file_attrs`.
    """
    import xarray as xr

    from ..io import attr_value, complete_cf, file_attrs, netcdf_attrs

    points = [(b, pt) for b, br in enumerate(branches) for pt in br.points]
    stations = [(b, pt) for b, br in enumerate(branches) for pt in br.stations]
    n_mult = max((pt.floquet.size for _, pt in points + stations), default=0)
    size = max((pt.orbit.shape[1] for _, pt in points + stations), default=0)
    offsets = np.cumsum([0] + [len(br.points) for br in branches])
    bifs = [(b, bif) for b, br in enumerate(branches) for bif in br.bifurcations]
    data, meta = _orbit_variables(points, "point", "", parameter, n_mult, size)
    station_data, station_meta = _orbit_variables(
        stations, "station", "station_", parameter, n_mult, size, " at the station"
    )
    data |= station_data
    meta |= station_meta
    data |= {
        "branch_period": (("branch",), np.array([br.period for br in branches], np.int32)),
        "branch_origin": (("branch",), np.array([br.origin for br in branches], dtype=str)),
        "branch_message": (("branch",), np.array([br.message for br in branches], dtype=str)),
        "branch_map_evaluations": (("branch",), np.array([br.n_map for br in branches], np.int64)),
        "branch_jvp": (("branch",), np.array([br.n_jvp for br in branches], np.int64)),
        "branch_wall_time_s": (("branch",), np.array([br.wall_time_s for br in branches])),
        "bifurcation_kind": (("bifurcation",), np.array([f.kind for _, f in bifs], dtype=str)),
        "bifurcation_branch": (("bifurcation",), np.array([b for b, _ in bifs], np.int32)),
        "bifurcation_point": (
            ("bifurcation",),
            np.array([offsets[b] + f.index for b, f in bifs], dtype=np.int32),
        ),
        "bifurcation_parameter": (("bifurcation",), np.array([f.parameter for _, f in bifs])),
        "bifurcation_low": (
            ("bifurcation",),
            np.array([f.parameter_bracket[0] for _, f in bifs], dtype=np.float64),
        ),
        "bifurcation_high": (
            ("bifurcation",),
            np.array([f.parameter_bracket[1] for _, f in bifs], dtype=np.float64),
        ),
        "bifurcation_multiplier_real": (
            ("bifurcation",),
            np.array([f.multiplier.real for _, f in bifs], dtype=np.float64),
        ),
        "bifurcation_multiplier_imag": (
            ("bifurcation",),
            np.array([f.multiplier.imag for _, f in bifs], dtype=np.float64),
        ),
    }
    meta |= {
        "branch_period": "period solved for on the branch",
        "branch_origin": "where the branch started",
        "branch_message": "why the branch ended",
        "branch_map_evaluations": "segment integrations for residuals",
        "branch_jvp": "segment integrations for Jacobian-vector products",
        "branch_wall_time_s": "wall time spent following the branch [s]",
        "bifurcation_kind": "fold, branch point, period doubling, torus or neutral saddle",
        "bifurcation_branch": "branch of the bifurcation",
        "bifurcation_point": "point before the bifurcation",
        "bifurcation_parameter": f"estimate of {parameter} at the bifurcation",
        "bifurcation_low": f"lower end of the bracket of {parameter}",
        "bifurcation_high": f"upper end of the bracket of {parameter}",
        "bifurcation_multiplier_real": "critical multiplier at the nearer located end, real part",
        "bifurcation_multiplier_imag": "critical multiplier at the nearer located end, imag part",
    }
    ds = xr.Dataset(
        data,
        coords={
            "point": np.arange(len(points)),
            "branch": np.arange(len(branches)),
            "bifurcation": np.arange(len(bifs)),
            "station": np.arange(len(stations)),
            "multiplier": np.arange(n_mult),
            "component": np.arange(size),
        },
    )
    for name, text in meta.items():
        ds[name].attrs["long_name"] = text
    ds["branch_wall_time_s"].attrs["units"] = "s"
    complete_cf(
        ds,
        {
            "point": "point index along the branches",
            "branch": "branch index",
            "bifurcation": "bifurcation index",
            "station": "station index: a branch's orbit converged at a given parameter",
            "multiplier": "Floquet multiplier rank, largest modulus first",
            "component": "component of the orbit point",
        },
    )
    out = file_attrs(
        f"filsim branches of periodic orbits in {parameter} (pseudo-arclength)",
        f"Branches of periodic orbits of a filament's period map followed in {parameter} by "
        "pseudo-arclength continuation, with their stability and the bifurcations located "
        "on them.",
    )
    out |= {
        "arclength.parameter": parameter,
        "arclength.method": "pseudo-arclength, Newton-Krylov hookstep corrector, "
        "dense Floquet multipliers, bisection of sign changes",
    }
    if settings is not None:
        out.update({f"arclength.{k}": attr_value(v) for k, v in settings.__dict__.items()})
    out.update(attrs or {})
    ds.attrs.update(netcdf_attrs(out))
    return ds
