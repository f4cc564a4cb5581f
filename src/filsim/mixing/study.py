"""The mixing study of paper section III.C: spin-up, tracers, statistics, one Dataset.

:func:`run_mixing` does the whole study for one scene and one spec (the
``tracers:`` section of the workflow config):

1. **spin-up**: the filament alone (:func:`filsim.simulate.simulate`, no
   observables) for ``spin_up_periods`` periods from the scene's initial
   shape, or from the last state of the run file ``initial``;
2. **seeding**: ``n_rings x per_ring`` tracers on concentric circles
   (:func:`filsim.mixing.advection.seed_rings`) about the filament's
   midpoint, in the plane ``z = offset``;
3. **advection**: :func:`filsim.mixing.advection.advect` one period at a
   time for ``periods`` periods (tracer tolerances ``rtol``/``atol``, step
   control ``norm``, ``controller``, ``substep_fraction``; the scene's
   integrator for the filament), keeping tracer and filament positions at
   every period end. The time of seeding is ``t = 0`` (paper); the spin-up
   ends at a period end, so the flow's phase is unchanged;
4. **the filament's state** over the window (:mod:`filsim.mixing.state`):
   shape indicators at every period end and, per block of
   ``state_block_periods`` periods, the Lyapunov exponent of the period map
   (``lyapunov``), a label per block and a verdict, steady or transient;
5. **statistics** (:func:`filsim.mixing.dataset.mixing_statistics`): the MSD
   with its local slope and its slope over the last decade of q, raw and
   about the mean drift, with intervals from ``n_groups`` tracer groups x
   ``n_blocks`` time blocks; the tails of the per-cycle displacements, each
   component fitted with a power law and an exponential above a threshold
   chosen by the KS distance, with intervals from the same cells, a
   bootstrap goodness of fit (``gof_samples``) and a likelihood-ratio test
   between the two; every time block's slope and tail parameters for the
   sub-window check.

Why a spin-up, and how long. The paper introduces the tracers "once the
filament has reached a statistically stationary state". From the perturbed
straight filament at sigma = 0.75, mubar = 6.7e7 (N = 256, K = 16, rodas4 at
1e-6), the buckling transient is over after about 25 periods: the end-to-end
distance has fallen from L to about 0.45 L and the bending energy and
maximum curvature at period ends fluctuate about steady means. That chaotic
state is itself a transient. Along the 1024-period tracer window after a
50-period spin-up, the tangent's block exponents (32 periods each) are about
1.3 per period for the first 100 periods, 0.4 to 0.6 up to period 350, and
0.0 to 0.3 after that, while the filament straightens (end-to-end 0.92 L by
period 1024). Run alone for 1100 periods from the same start, the filament
straightens in the same way at sigma 1 and 1.25 (mubar 6.7e7) and at sigma
0.75 and 1 (mubar 3.35e7): |Theta_{n+1} - Theta_n| falls from 0.2-0.4 rad
to 0.01-0.02 rad within 500 to 800 periods. The dataset records the
filament's state over the whole window (step 4), so whether the tracers
moved in a steady state is read off the file rather than assumed.

Cost. Nearly all the time goes into the tracer velocity, ``n_tracers x N``
pair interactions per evaluation, six evaluations per tracer step (paper
size: 1024 x 256 = 2.6e5 pairs). :func:`run_mixing` times every velocity
evaluation inside the advection (``velocity_time_s``) and reports its share
of the advection time (``velocity_time_share``; ``filament_time_share`` is
the rest: the filament, advanced through the tracer stage times, and the
step bookkeeping), the pair throughput overall (``pairs_per_s``) and in the
velocity alone (``velocity_pairs_per_s``), and, for comparison, the rate of
repeated evaluations of one state (``velocity_pairs_per_s_warm``). The
bench of :mod:`filsim.mixing.bench` compares step controllers and threads.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..integrate import STATUS_OK
from ..scene import Scene, grid_label
from . import advection, state, velocity
from .dataset import mixing_dataset

# Keys of a mixing spec (the `tracers:` section; defaults live in the workflow schema,
# these are the ones the function falls back to when called from Python).
SPEC_DEFAULTS: dict[str, Any] = {
    "mubar": 6.7e7,  # elasto-viscous number (the paper's complex phase); None keeps the scene's
    "sigma": 0.75,  # omega / S; None keeps the scene's
    "initial": None,  # run file whose last state starts the spin-up; None: the scene's shape
    "spin_up_periods": 50,
    "periods": 1024,
    "n_rings": 16,
    "per_ring": 64,
    "r_min": 0.01,
    "r_max": 0.16,
    "offset": 0.02,
    "rtol": 1.0e-6,
    "atol": 1.0e-8,
    "norm": "max",
    "controller": "predictive",
    "substep_fraction": 0.01,
    "n_groups": 8,
    "n_blocks": 4,
    "confidence": 0.95,
    "tail_k_min": 100,
    "gof_samples": 50,
    "state_block_periods": 32,
    "lyapunov": True,
    "seed": 0,
    "snapshot_periods": [8, 128],
}
_COUNTS = ("spin_up_periods", "periods", "n_rings", "per_ring", "n_groups", "n_blocks",
           "tail_k_min", "gof_samples", "state_block_periods", "seed")  # fmt: skip
_POSITIVE = ("n_rings", "per_ring", "n_groups", "n_blocks", "state_block_periods")


class MixingError(RuntimeError):
    """The mixing study failed; ``dataset`` holds what was done up to the last good period."""

    def __init__(self, message: str, dataset: xr.Dataset):
        super().__init__(message)
        self.dataset = dataset


def _is_count(value) -> bool:
    try:
        return not isinstance(value, bool) and float(value) == int(value) and int(value) >= 0
    except (TypeError, ValueError, OverflowError):
        return False


def mixing_spec(spec: Mapping[str, Any] | None) -> dict[str, Any]:
    """``spec`` completed with :data:`SPEC_DEFAULTS`; unknown keys are refused by name.

    A ``bench`` key (the settings of :mod:`filsim.mixing.bench`, kept in the
    same config section) and a ``points`` key (more studies) are left out.
    """
    spec = dict(spec or {})
    spec.pop("bench", None)
    spec.pop("points", None)  # more studies (mixing_points), not this one's
    unknown = sorted(set(spec) - set(SPEC_DEFAULTS))
    if unknown:
        raise ValueError(f"tracers.{unknown[0]}: unknown key; allowed: {sorted(SPEC_DEFAULTS)}")
    out = dict(SPEC_DEFAULTS)
    out.update(spec)
    for key in _COUNTS:
        if not _is_count(out[key]):
            raise ValueError(f"tracers.{key} = {out[key]!r}: must be a non-negative integer")
        out[key] = int(out[key])
    for key in _POSITIVE:
        if out[key] < 1:
            raise ValueError(f"tracers.{key} = {out[key]!r}: must be >= 1")
    for key in ("rtol", "atol", "r_max"):
        if isinstance(out[key], bool) or not isinstance(out[key], int | float) or not out[key] > 0:
            raise ValueError(f"tracers.{key} = {out[key]!r}: must be a number > 0")
    if out["norm"] not in advection.NORMS:
        raise ValueError(f"tracers.norm = {out['norm']!r}: must be 'max' or 'rms'")
    if out["controller"] not in advection.CONTROLLERS:
        raise ValueError(
            f"tracers.controller = {out['controller']!r}: must be one of {advection.CONTROLLERS}"
        )
    if not 0 <= float(out["substep_fraction"]) < 1:
        raise ValueError(
            f"tracers.substep_fraction = {out['substep_fraction']!r}: must be in [0, 1)"
        )
    if float(out["substep_fraction"]) > 0 and out["norm"] != "max":
        raise ValueError("tracers.substep_fraction > 0 needs tracers.norm = max")
    if not 0 < float(out["confidence"]) < 1:
        raise ValueError(f"tracers.confidence = {out['confidence']!r}: must be in (0, 1)")
    snaps = out["snapshot_periods"]
    if isinstance(snaps, int | float) and not isinstance(snaps, bool):
        snaps = [snaps]
    if not isinstance(snaps, list | tuple) or not all(_is_count(v) for v in snaps):
        raise ValueError(
            f"tracers.snapshot_periods = {out['snapshot_periods']!r}: must be a list of "
            "non-negative integers"
        )
    out["snapshot_periods"] = [int(v) for v in snaps]
    out["lyapunov"] = bool(out["lyapunov"])
    if out["initial"] is not None and not Path(str(out["initial"])).is_file():
        raise ValueError(f"tracers.initial = {out['initial']!r}: file does not exist")
    return out


def mixing_scene(base: Scene | Mapping[str, Any] | None, spec: Mapping[str, Any]) -> dict:
    """Scene dictionary of the study: ``base`` with the spec's mubar and sigma.

    ``record.periods`` is set to the tracer periods and no observables are
    asked for (the study keeps positions only). Returned as a plain dict so
    that Snakemake compares it between runs; validated here, so a bad value
    fails when the DAG is built.
    """
    scene = base if isinstance(base, Scene) else Scene.from_dict(dict(base or {}))
    scene = scene.at_point(spec.get("mubar"), spec.get("sigma"), spec.get("periods"))
    return scene.replace({"record.observables": [], "record.samples_per_period": 0}).to_dict()


def spin_up(
    scene: Scene, periods: int, initial: str | Path | None = None
) -> tuple[np.ndarray, dict[str, Any]]:
    """Run the filament alone for ``periods`` periods; returns its period-end states and facts.

    Starts from the last state of the run file ``initial`` if given, else
    from the scene's initial shape. Returns ``(positions (periods+1, N, dim),
    info)`` with the integrator counters and the wall time in ``info``.
    """
    from ..initial import initial_positions, read_positions
    from ..simulate import simulate

    fil = scene.filament
    if initial is not None:
        start = read_positions(initial, fil.dim)
        if start.shape != (fil.n_beads, fil.dim):
            raise ValueError(
                f"tracers.initial = {str(initial)!r}: holds {start.shape[0]} beads, "
                f"the scene has filament.n_beads = {fil.n_beads}"
            )
    else:
        start = initial_positions(scene)
    if periods == 0:
        return start[None].copy(), {"wall_time_s": 0.0, "counters": {}}
    run = simulate(scene.replace({"record.periods": int(periods), "record.observables": []}), start)
    return run.strobe_positions, {"wall_time_s": run.wall_time_s, "counters": run.counters}


@contextlib.contextmanager
def _timed_velocity() -> Iterator[dict[str, float]]:
    """Measure the wall time spent in the tracer velocity field during :func:`advection.advect`.

    :func:`filsim.mixing.advection.advect` builds its velocity field from
    the ``_Field`` it imports; for the block, that class is replaced by a
    subclass that adds the time of every call to ``clock["s"]`` (two clock
    reads per call, about 0.1 us against the ~1 ms of a paper-size call).
    Without such a class (``clock["s"]`` stays NaN) no share is reported.
    """
    base = getattr(advection, "_Field", None)
    clock = {"s": float("nan")}
    if not isinstance(base, type):
        yield clock
        return
    clock["s"] = 0.0

    class _Timed(base):
        def __call__(self, *args):
            start = time.perf_counter()
            try:
                return super().__call__(*args)
            finally:
                clock["s"] += time.perf_counter() - start

    advection._Field = _Timed
    try:
        yield clock
    finally:
        advection._Field = base


def _time_velocity(scene: Scene, filament: np.ndarray, points: np.ndarray, parallel) -> float:
    """Median wall time [s] of one tracer velocity evaluation (forces and all pairs).

    Measured on one state, repeated, so with warm caches: a lower bound of
    the cost inside the advection (compare ``velocity_time_s / n_velocity``).
    """
    velocity.velocity_field(scene, filament, points, 0.0, parallel=parallel)  # compiled, warm
    times = []
    for _ in range(7):
        start = time.perf_counter()
        velocity.velocity_field(scene, filament, points, 0.0, parallel=parallel)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


# The spec's keys by the stage that reads them: a change to an analysis key reruns the
# statistics only (the workflow's two rules), not the advection.
RUN_KEYS = ("mubar", "sigma", "initial", "spin_up_periods", "periods", "n_rings", "per_ring",
            "r_min", "r_max", "offset", "rtol", "atol", "norm", "controller", "substep_fraction",
            "lyapunov", "seed")  # fmt: skip
ANALYSIS_KEYS = ("n_groups", "n_blocks", "confidence", "tail_k_min", "gof_samples",
                 "state_block_periods", "seed")  # fmt: skip
FIGURE_KEYS = ("snapshot_periods",)


def mixing_points(tracers: dict[str, Any]) -> list[dict[str, Any]]:
    """The mixing studies that the config's ``tracers`` section asks for.

    Its own point first, then each entry of ``tracers.points``. Each is a dict
    with ``spec`` (the section with the point's ``mubar``, ``sigma`` and
    ``initial`` laid over it, ``points`` left out), ``suffix`` (``""`` for the
    section's own point, else ``"_sigma{sigma}_mubar{mubar}"`` in file-name
    labels: the figures' and the summary's names) and ``dir`` (``""`` or
    ``"sigma{sigma}_mubar{mubar}/"``: the run files' folder below
    ``results/tracers/``). A point named twice is refused.
    """
    own = {key: value for key, value in tracers.items() if key != "points"}
    studies = [{"spec": own, "suffix": "", "dir": ""}]
    for point in tracers.get("points") or []:
        spec = {**own, "initial": None, **point}
        label = f"sigma{grid_label(spec['sigma'])}_mubar{grid_label(spec['mubar'])}"
        if any(study["dir"] == f"{label}/" for study in studies):
            raise ValueError(f"tracers.points: {label} is named twice")
        studies.append({"spec": spec, "suffix": f"_{label}", "dir": f"{label}/"})
    return studies


def run_spec(spec: Mapping[str, Any] | None) -> dict[str, Any]:
    """The keys of a validated spec that the advection reads (:data:`RUN_KEYS`)."""
    full = mixing_spec(spec)
    return {key: full[key] for key in RUN_KEYS}


def analysis_spec(spec: Mapping[str, Any] | None) -> dict[str, Any]:
    """The keys of a validated spec that the statistics read (:data:`ANALYSIS_KEYS`)."""
    full = mixing_spec(spec)
    return {key: full[key] for key in ANALYSIS_KEYS}


def run_key(scene: Scene, spec: Mapping[str, Any]) -> str:
    """A digest of the scene and the run keys: a checkpoint resumes only the same run."""
    import hashlib

    import yaml

    text = yaml.safe_dump({"scene": scene.to_dict(), "spec": run_spec(spec)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_mixing(
    scene: Scene | Mapping[str, Any],
    spec: Mapping[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
    *,
    threads: int | None = None,
) -> xr.Dataset:
    """Spin up, seed, advect and analyse (module docstring); returns the study's Dataset.

    :func:`run_tracers` then :func:`analyse_mixing`. Raises
    :class:`MixingError` carrying the analysed partial study when the
    advection fails (the spin-up raises :class:`filsim.simulate.SimulationError`).
    """
    try:
        run = run_tracers(scene, spec, progress, threads=threads)
    except MixingError as err:
        partial = err.dataset
        try:
            partial = analyse_mixing(err.dataset, spec)
        except ValueError:
            pass
        raise MixingError(str(err), partial) from err
    return analyse_mixing(run, spec, progress)


def run_tracers(
    scene: Scene | Mapping[str, Any],
    spec: Mapping[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
    *,
    threads: int | None = None,
    checkpoint: str | Path | None = None,
    checkpoint_every: int = 32,
) -> xr.Dataset:
    """Spin up, seed and advect (steps 1-3 and the tangent of step 4); the run Dataset.

    ``scene``: a Scene or scene dict (the spec's mubar and sigma override
    it). ``spec``: keys of :data:`SPEC_DEFAULTS` (those of :data:`RUN_KEYS`
    are used). ``progress``: called with one line per period. ``threads``:
    numba threads for the tracer velocity (None: numba's current setting; 1
    uses the serial kernel). ``checkpoint``: a file written every
    ``checkpoint_every`` periods; a run started again with the same scene
    and run keys goes on from it (from its last period end, with a fresh
    step-size history: the same statistics, not the same trajectory, in a
    chaotic flow). Raises :class:`MixingError` carrying the partial run.
    """
    import numba

    spec = mixing_spec(spec)
    scene = Scene.from_dict(mixing_scene(scene, spec))
    say = progress or (lambda msg: None)
    old_threads = numba.get_num_threads()
    parallel = None
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
        parallel = False if int(threads) <= 1 else None
    try:
        return _run(scene, spec, say, parallel, checkpoint, int(checkpoint_every))
    finally:
        numba.set_num_threads(old_threads)


class _Progress:
    """What the run has done so far: positions, counters, per-cycle records."""

    PER_CYCLE = ("wall_time_cycle", "steps_cycle", "rejected_cycle", "substeps_cycle",
                 "filament_log_growth")  # fmt: skip

    def __init__(self, spin_positions, points, radius, fil):
        self.spin_positions = spin_positions
        self.radius = radius
        self.tracers = [points.copy()]
        self.filament = [fil.copy()]
        self.close = np.zeros(points.shape[0], dtype=np.int64)
        self.counters: dict[str, int] = {}
        self.cycle: dict[str, list] = {key: [] for key in self.PER_CYCLE}
        self.velocity_s = 0.0
        self.spin_wall = 0.0
        self.spin_counters: dict[str, int] = {}
        self.first_step = 0.0
        self.direction = None

    @classmethod
    def from_dataset(cls, ds: xr.Dataset) -> _Progress:
        tr = ds["tracer_position"].values
        fil = ds["filament_position"].values
        out = cls(ds["spin_up_position"].values, tr[0], ds["initial_radius"].values, fil[0])
        out.tracers = list(tr)
        out.filament = list(fil)
        out.close = ds["close_encounters"].values.astype(np.int64)
        for key in cls.PER_CYCLE:
            out.cycle[key] = list(ds[key].values)
        for key, value in ds.attrs.items():
            if key.startswith("counter."):
                out.counters[key[len("counter.") :]] = int(value)
            if key.startswith("spin_up.counter."):
                out.spin_counters[key[len("spin_up.counter.") :]] = int(value)
        out.velocity_s = float(ds.attrs.get("velocity_time_s", 0.0))
        out.spin_wall = float(ds.attrs.get("wall_time_spin_up_s", 0.0))
        out.first_step = float(ds.attrs.get("checkpoint.next_step", 0.0))
        out.direction = ds["tangent_direction"].values
        return out


def _resume(path, key, say) -> _Progress | None:
    from ..io import read_dataset

    if path is None or not Path(path).is_file():
        return None
    ds = read_dataset(path)
    if ds.attrs.get("checkpoint.key") != key or int(ds.attrs.get("status", 1)) != STATUS_OK:
        say(f"mixing: checkpoint {path} is of another run; starting afresh")
        return None
    done = ds.sizes["strobe"] - 1
    say(f"mixing: resuming from {path} after {done} periods")
    return _Progress.from_dataset(ds)


def _run(scene, spec, say, parallel, checkpoint, checkpoint_every) -> xr.Dataset:
    from ..io import write_dataset

    d = scene.derived()
    period = d.period
    n_periods = spec["periods"]
    key = run_key(scene, spec)
    prog = _resume(checkpoint, key, say)
    if prog is None:
        say(
            f"mixing: N={scene.filament.n_beads} mubar={d.mubar:.4g} sigma={scene.flow.sigma:g} "
            f"T={period:.4g}; spin-up {spec['spin_up_periods']} periods"
            + (f" from {spec['initial']}" if spec["initial"] else "")
        )
        spin_positions, spin_info = spin_up(scene, spec["spin_up_periods"], spec["initial"])
        fil = spin_positions[-1]
        say(f"mixing: spin-up done in {spin_info['wall_time_s']:.3g} s")
        points, radius = advection.seed_rings(
            advection.filament_midpoint(fil), spec["n_rings"], spec["per_ring"],
            float(spec["r_min"]), float(spec["r_max"]), float(spec["offset"]),
        )  # fmt: skip
        prog = _Progress(spin_positions, points, radius, fil)
        prog.spin_wall = spin_info["wall_time_s"]
        prog.spin_counters = dict(spin_info["counters"])
    points, fil = prog.tracers[-1], prog.filament[-1]
    n_tr = points.shape[0]
    tangent = None
    if spec["lyapunov"]:
        tangent = state.TangentGrowth(scene, prog.filament[0], spec["seed"], prog.direction)
    say(f"mixing: {n_tr} tracers x {scene.filament.n_beads} beads, {n_periods} periods")

    status, message = STATUS_OK, "ok"
    failure: dict[str, Any] = {}
    start_all = time.perf_counter()
    for j in range(len(prog.tracers) - 1, n_periods):
        try:
            with _timed_velocity() as clock:
                res = advection.advect(
                    scene, fil, points, j * period, (j + 1) * period,
                    float(spec["rtol"]), float(spec["atol"]), norm=spec["norm"],
                    controller=spec["controller"],
                    substep_fraction=float(spec["substep_fraction"]),
                    first_step=prog.first_step, parallel=parallel,
                )  # fmt: skip
        except advection.AdvectionError as err:
            res = err.result
            status, message = int(res.status), str(err)
            failure = {f"failure_{k}": v for k, v in res.extra.items()}
            failure["failure_period"] = j
        for name, value in res.counters.items():
            prog.counters[name] = prog.counters.get(name, 0) + int(value)
        prog.velocity_s += clock["s"]
        prog.close += res.close_encounters
        if status != STATUS_OK:
            say(f"mixing: period {j + 1}/{n_periods} failed: {message}")
            break
        c = res.counters
        growth = tangent.step(fil) if tangent is not None else float("nan")
        for name, value in (
            ("wall_time_cycle", res.wall_time_s),
            ("steps_cycle", c["n_steps"]),
            ("rejected_cycle", c["n_rejected"]),
            ("substeps_cycle", c["n_substeps"]),
            ("filament_log_growth", growth),
        ):
            prog.cycle[name].append(value)
        prog.first_step = float(res.extra.get("next_step", 0.0))
        points = res.tracer_positions[-1]
        fil = res.filament_positions[-1]
        prog.tracers.append(points.copy())
        prog.filament.append(fil.copy())
        rate = c["n_pairs"] / max(res.wall_time_s, 1e-12)
        say(
            f"period {j + 1}/{n_periods}: {res.wall_time_s:.3g} s "
            f"(velocity {clock['s'] / max(res.wall_time_s, 1e-12):.0%}), "
            f"{c['n_steps']} steps ({c['n_rejected']} rejected), {c['n_substeps']} sub-steps "
            f"of {c['n_substepped']} tracer-steps, {rate:.3g} pairs/s, "
            f"close encounters {int(res.close_encounters.sum())}, tangent growth {growth:.3g}"
        )
        if checkpoint is not None and (j + 1) % checkpoint_every == 0 and j + 1 < n_periods:
            if tangent is not None:
                prog.direction = tangent.direction
            ds = _run_dataset(scene, spec, prog, parallel, status, message, failure, key)
            write_dataset(ds, checkpoint)
    if tangent is not None:
        prog.direction = tangent.direction
    ds = _run_dataset(scene, spec, prog, parallel, status, message, failure, key)
    ds.attrs["wall_time_this_invocation_s"] = time.perf_counter() - start_all
    if status != STATUS_OK:
        raise MixingError(f"mixing: advection failed in period {len(prog.tracers)}: {message}", ds)
    if checkpoint is not None and Path(checkpoint).is_file():
        Path(checkpoint).unlink()
    walls = prog.cycle["wall_time_cycle"]
    say(
        f"mixing: {len(walls)} periods, {np.sum(walls):.3g} s of advection "
        f"({ds.attrs['wall_time_per_period_s']:.3g} s/period, {ds.attrs['pairs_per_s']:.3g} "
        f"pairs/s, velocity share {ds.attrs['velocity_time_share']:.0%})"
    )
    return ds


def _run_dataset(scene, spec, prog, parallel, status, message, failure, key) -> xr.Dataset:
    """The run file: positions at every period end, counters and timings (no statistics)."""
    import numba

    from ..io import file_attrs, netcdf_attrs, scene_attrs
    from .dataset import _no_empty, cf_attributes

    tr = np.array(prog.tracers)
    fil = np.array(prog.filament)
    n_done = tr.shape[0] - 1
    walls = np.asarray(prog.cycle["wall_time_cycle"], dtype=float)
    n_pairs_call = tr.shape[1] * scene.filament.n_beads
    t_eval = float("nan")
    if n_done:
        t_eval = _time_velocity(scene, fil[-1], tr[-1], parallel)
    adv_wall = float(walls.sum()) if n_done else float("nan")
    share = prog.velocity_s / adv_wall if n_done else float("nan")
    n_pairs = prog.counters.get("n_pairs", 0)
    dim = scene.filament.dim
    coords = {
        "strobe": ("strobe", np.arange(n_done + 1)),
        "time": ("strobe", advection.strobe_times(scene, n_done)),
        "tracer": ("tracer", np.arange(tr.shape[1])),
        "xyz": ("xyz", ["x", "y", "z"]),
        "bead": ("bead", np.arange(scene.filament.n_beads)),
        "component": ("component", ["x", "y", "z"][:dim]),
        "cycle": ("cycle", np.arange(n_done)),
        "spin_up_strobe": ("spin_up_strobe", np.arange(prog.spin_positions.shape[0])),
    }
    direction = prog.direction if prog.direction is not None else np.full(fil.shape[1:], np.nan)
    data = {
        "tracer_position": (("strobe", "tracer", "xyz"), tr),
        "initial_radius": (("tracer",), np.asarray(prog.radius, dtype=float)),
        "filament_position": (("strobe", "bead", "component"), fil),
        "spin_up_position": (("spin_up_strobe", "bead", "component"), prog.spin_positions),
        "close_encounters": (("tracer",), prog.close),
        "tangent_direction": (("bead", "component"), direction),
    }
    for name in _Progress.PER_CYCLE:
        data[name] = (("cycle",), np.asarray(prog.cycle[name]))
    ds = cf_attributes(xr.Dataset(data, coords=coords))
    attrs = file_attrs(
        "filsim mixing run: passive tracers in the flow of a filament (paper III.C)",
        "The advection of the mixing study: tracer and filament positions at every period "
        "end after a spin-up, the growth of the period map's tangent per period, close "
        "encounters and the step counters; rule tracers_statistics adds the statistics.",
    )
    attrs.update(scene_attrs(scene))
    for name in RUN_KEYS:
        attrs[f"tracers.{name}"] = spec[name]
    attrs.update(
        {
            "status": status,
            "status_message": message,
            "periods_completed": n_done,
            "n_tracers": tr.shape[1],
            "tracers.filament_method": scene.integrator.method,
            "tracers.filament_rtol": scene.integrator.rtol,
            "tracers.filament_atol": scene.integrator.atol,
            "tracers.tracer_method": "dormand_prince_5(4)",
            "wall_time_spin_up_s": prog.spin_wall,
            "wall_time_per_period_s": adv_wall / max(n_done, 1),
            "wall_time_tracers_s": adv_wall,
            "velocity_time_s": prog.velocity_s,
            "velocity_time_share": share,
            "filament_time_share": 1.0 - share,
            "velocity_eval_time_s": prog.velocity_s / max(prog.counters.get("n_velocity", 0), 1),
            "velocity_eval_time_warm_s": t_eval,
            "pairs_per_velocity_eval": n_pairs_call,
            "pairs_per_s": n_pairs / adv_wall if n_done else np.nan,
            "velocity_pairs_per_s": n_pairs / prog.velocity_s if prog.velocity_s else np.nan,
            "velocity_pairs_per_s_warm": n_pairs_call / t_eval if n_done else np.nan,
            "parallel_kernel": "auto" if parallel is None else int(parallel),
            "numba_threads": numba.get_num_threads(),
            "checkpoint.key": key,
            "checkpoint.next_step": prog.first_step,
        }
    )
    for name, value in prog.counters.items():
        attrs[f"counter.{name}"] = value
    for name, value in prog.spin_counters.items():
        attrs[f"spin_up.counter.{name}"] = value
    attrs.update(failure)
    ds.attrs.update(netcdf_attrs(_no_empty(attrs)))
    return ds


def analyse_mixing(
    run: xr.Dataset,
    spec: Mapping[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """The study's Dataset from a run Dataset (:func:`run_tracers`): state and statistics.

    ``spec``: the analysis keys (:data:`ANALYSIS_KEYS`; others are ignored,
    the run keys are taken from the run's attributes).
    """
    from ..io import scene_from_dataset

    say = progress or (lambda msg: None)
    scene = scene_from_dataset(run)
    given = {k: v for k, v in dict(spec or {}).items() if k in SPEC_DEFAULTS}
    for name in RUN_KEYS:
        value = run.attrs.get(f"tracers.{name}", SPEC_DEFAULTS[name])
        given[name] = None if value == "" else value
    full = mixing_spec(given)
    n_blocks_state = full["state_block_periods"]
    growth = run["filament_log_growth"].values
    window = state.window_state(
        scene, run["filament_position"].values, n_blocks_state,
        log_growth=growth if np.any(np.isfinite(growth)) else None, lyapunov=False,
    )  # fmt: skip
    spin_state = state.window_state(
        scene, run["spin_up_position"].values, n_blocks_state, lyapunov=False
    )
    say(
        f"mixing: window state {window.verdict or '(no exponents)'}: blocks "
        + ", ".join(f"{lab or '-'} {lam:.2g}" for lab, lam in zip(
            window.block_label, window.block_lyapunov, strict=True))
    )  # fmt: skip
    start = time.perf_counter()
    from ..io import provenance

    skip = {"title", "Conventions", "scene_yaml"}
    made = set(provenance())  # this analysis's provenance; the run's is kept as run.*
    attrs = {(f"run.{k}" if k in made else k): v for k, v in run.attrs.items() if k not in skip}
    ds = mixing_dataset(
        scene,
        full,
        strobe_times=run["time"].values,
        tracer_positions=run["tracer_position"].values,
        initial_radius=run["initial_radius"].values,
        filament_positions=run["filament_position"].values,
        spin_up_positions=run["spin_up_position"].values,
        state=window,
        spin_up_state=spin_state,
        close_encounters=run["close_encounters"].values,
        per_cycle={k: run[k].values for k in _Progress.PER_CYCLE if k != "filament_log_growth"},
        attrs=attrs,
    )
    ds.attrs["wall_time_statistics_s"] = time.perf_counter() - start
    say(
        f"mixing: MSD slope {ds.attrs['msd.slope']:.3g} "
        f"[{ds.attrs.get('msd.slope_ci_low', np.nan):.3g}, "
        f"{ds.attrs.get('msd.slope_ci_high', np.nan):.3g}] "
        f"in {ds.attrs['wall_time_statistics_s']:.3g} s of statistics"
    )
    return ds
