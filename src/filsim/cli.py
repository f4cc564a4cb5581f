"""Command line: ``filsim simulate | plot | bench | tracers | continue | methods``.

Run ``filsim simulate --help`` for the options. Every command validates its
input before computing and exits with status 2 and a message naming the bad
key for bad input, 1 when a simulation fails (the partial run is still
written, with ``status`` and ``status_message`` attributes).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .scene import SceneError, load_scene, parse_override

SIMULATE_HELP = """\
Simulate a filament in viscous shear flow and write a NetCDF run file.

The scene (what to simulate) comes from --scene FILE (YAML with sections
filament, fluid, flow, initial, integrator, record), the paper's defaults
otherwise, then --set overrides, then the shortcuts below. The output holds
the stroboscopic states (bead positions at every period end t = nT), their
curvature kappa(s), Theta, energies, length and a self-crossing flag, with
every scene parameter, the integrator's counters and the code's versions as
attributes.

examples:
  filsim simulate --mubar 3.35e5 --sigma 1 --periods 2 -o run.nc
  filsim simulate --scene my.yaml --set flow.sigma=0.75 --set record.samples_per_period=8 -o r.nc
  filsim simulate --initial run.nc --periods 100 -o continued.nc
"""


def _add_simulate(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate one scene and write a NetCDF run",
        description=SIMULATE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--scene", metavar="FILE", help="scene YAML file (default: paper defaults)")
    p.add_argument(
        "--set",
        dest="overrides",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override a scene key, e.g. flow.sigma=0.75 (repeatable)",
    )
    p.add_argument("--mubar", type=float, help="elasto-viscous number 8 pi eta S L^4 / B")
    p.add_argument("--sigma", type=float, help="dimensionless frequency omega / S")
    p.add_argument("--n-beads", type=int, help="number of beads N")
    p.add_argument("--periods", type=int, help="number of shear periods to run")
    p.add_argument("--method", metavar="NAME", help="integrator (see `filsim methods`)")
    p.add_argument("--rtol", type=float, help="relative tolerance")
    p.add_argument("--atol", type=float, help="absolute tolerance [length]")
    p.add_argument("--initial", metavar="FILE", help="initial shape: CSV i,x,y[,z] or a run .nc")
    p.add_argument("-o", "--output", required=True, metavar="OUT.nc", help="output NetCDF file")
    p.add_argument(
        "--checkpoint",
        metavar="FILE",
        help="write a checkpoint every --checkpoint-every periods and resume from it if present",
    )
    p.add_argument("--checkpoint-every", type=int, default=50, metavar="P", help="(default 50)")
    p.add_argument("--no-progress", action="store_true", help="do not show a progress bar")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")


# the scene key each shortcut option of `filsim simulate` sets
SHORTCUT_OPTIONS = {
    "filament.mubar": "mubar",
    "flow.sigma": "sigma",
    "filament.n_beads": "n_beads",
    "record.periods": "periods",
    "integrator.method": "method",
    "integrator.rtol": "rtol",
    "integrator.atol": "atol",
    "initial.file": "initial",
}


def _option_message(message: str, args) -> str:
    """A scene error about a key the user set with a shortcut option, told in that option's
    words (``--periods -2: must be >= 1``, not ``record.periods = -2``)."""
    key, sep, rest = message.partition(" = ")
    dest = SHORTCUT_OPTIONS.get(key)
    if not sep or dest is None or getattr(args, dest, None) is None:
        return message
    allowed = rest.partition(": ")[2] or rest
    return f"--{dest.replace('_', '-')} {getattr(args, dest)}: {allowed}"


def _scene_from_args(args):
    from .initial import initial_positions

    overrides = dict(parse_override(text) for text in args.overrides)
    shortcuts = {
        "filament.n_beads": args.n_beads,
        "integrator.method": args.method,
        "integrator.rtol": args.rtol,
        "integrator.atol": args.atol,
    }
    overrides.update({k: v for k, v in shortcuts.items() if v is not None})
    if args.initial:
        overrides["initial.kind"] = "file"
        overrides["initial.file"] = args.initial
    if args.periods is not None and args.periods < 1:
        raise SceneError(f"--periods {args.periods}: must be >= 1 (a run of at least one period)")
    try:
        scene = load_scene(args.scene, overrides).at_point(args.mubar, args.sigma, args.periods)
        if scene.record.periods < 1:
            # the scene allows 0 (a shape without a run); a run file needs a period
            raise SceneError(f"record.periods = {scene.record.periods}: must be >= 1")
        if scene.initial.kind == "file":
            initial_positions(scene)  # a bad initial file fails now, by name, before any output
    except SceneError as err:
        raise SceneError(_option_message(str(err), args)) from None
    except ValueError as err:  # a run file that is not one
        message = str(err)
        if args.initial:  # name the option; the message may name the file already
            message = f"--initial {args.initial}: {message.removeprefix(args.initial + ': ')}"
        raise SceneError(message) from None
    return scene


def _cmd_simulate(args) -> int:
    from .simulate import SimulationError, simulate_to_file

    scene = _scene_from_args(args)
    out = Path(args.output)
    if not args.quiet:
        d = scene.derived()
        print(
            f"filsim: N={scene.filament.n_beads} mubar={d.mubar:.4g} sigma={scene.flow.sigma:g} "
            f"T={d.period:.4g} periods={scene.record.periods} method={scene.integrator.method} "
            f"rtol={scene.integrator.rtol:g} atol={scene.integrator.atol:g}",
            file=sys.stderr,
        )
    try:
        result = simulate_to_file(
            scene,
            out,
            checkpoint=args.checkpoint,
            checkpoint_every=args.checkpoint_every,
            progress=not (args.no_progress or args.quiet),
        )
    except SimulationError as err:
        print(
            f"filsim: simulation failed: {err}; partial run written to {err.partial_file}",
            file=sys.stderr,
        )
        return 1
    if not args.quiet:
        per = result.wall_time_s / max(scene.record.periods, 1)
        print(
            f"filsim: wrote {out} ({result.counters['n_steps']} steps, "
            f"{result.counters['n_rejected']} rejected, {result.wall_time_s:.3g} s, "
            f"{per:.3g} s/period)",
            file=sys.stderr,
        )
    return 0


def _add_plot(sub) -> None:
    p = sub.add_parser(
        "plot",
        help="figure of a run: shapes at period ends and kappa(s)",
        description="Plot filament shapes at several period ends and their curvature kappa(s).",
    )
    p.add_argument("run", metavar="RUN.nc", help="a run written by `filsim simulate`")
    p.add_argument("-o", "--output", required=True, metavar="FIG.png", help="PNG/PDF to write")
    p.add_argument("--max-shapes", type=int, default=6, help="number of period ends to show")


def _cmd_plot(args) -> int:
    from .io import read_run
    from .report.figures import run_shapes_figure, save_figure

    ds = read_run(args.run)
    fig = run_shapes_figure(ds, max_shapes=args.max_shapes)
    save_figure(fig, args.output)
    return 0


def _add_bench(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="what accuracy costs: work-precision, spatial and stiffness studies",
        description=(
            "Run a benchmark study and write NetCDF (and a figure with --figure). "
            "The spec is a YAML mapping as under `bench:` in config/config.yaml; "
            "--scene sets the base scene. Wall times are medians after compilation."
        ),
    )
    p.add_argument("study", choices=["work_precision", "spatial", "stiffness", "profile"])
    p.add_argument("--spec", required=True, metavar="FILE", help="YAML spec of the study")
    p.add_argument("--scene", metavar="FILE", help="base scene YAML (default: paper defaults)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.nc", help="NetCDF to write")
    p.add_argument("--figure", metavar="FIG.png", help="also draw the study's figure")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")


def _cmd_bench(args) -> int:
    import yaml

    from .io import write_dataset
    from .report.figures import (
        profile_figure,
        save_figure,
        spatial_figure,
        stiffness_figure,
        work_precision_figure,
    )
    from .studies.bench import run_study

    spec_path = Path(args.spec)
    if not spec_path.is_file():
        raise FileNotFoundError(f"--spec {args.spec}: file does not exist")
    spec = yaml.safe_load(spec_path.read_text()) or {}
    base = yaml.safe_load(Path(args.scene).read_text()) if args.scene else {}
    say = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    ds = run_study(args.study, spec, base, progress=say)
    write_dataset(ds, args.output)
    if args.figure:
        figure = {
            "work_precision": work_precision_figure,
            "spatial": spatial_figure,
            "stiffness": stiffness_figure,
            "profile": profile_figure,
        }[args.study]
        save_figure(figure(ds), args.figure)
    return 0


TRACERS_HELP = """\
Mixing study (paper III.C, fig. 5): spin the filament up, seed passive
tracers on concentric rings about its midpoint, advect them in the flow the
filament induces (Rotne-Prager-Yamakawa) plus the shear, and write a NetCDF
file with the tracer and filament positions at every period end, the
per-cycle displacements, the MSD <|rho|^2>(q) with its fitted log-log slope,
the CCDF of each displacement component and its tail fits.

The spec is a YAML mapping as under `tracers:` in config/config.yaml (a file
whose only key is `tracers` works too): mubar, sigma, spin_up_periods,
periods, n_rings, per_ring, r_min, r_max, offset, rtol, atol, ... Keys left
out take the defaults of filsim.mixing.SPEC_DEFAULTS. --scene sets the base
scene (filament, fluid, flow, integrator; the spec's mubar and sigma win).

examples:
  filsim tracers --spec tracers.yaml -o mixing.nc
  filsim tracers --spec tracers.yaml --scene smoke_scene.yaml -o m.nc --figure-prefix figs/m_
"""


def _add_tracers(sub) -> None:
    p = sub.add_parser(
        "tracers",
        help="mixing of passive tracers by the filament: MSD and displacement CCDFs",
        description=TRACERS_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--spec", required=True, metavar="FILE", help="YAML spec of the study")
    p.add_argument("--scene", metavar="FILE", help="base scene YAML (default: paper defaults)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.nc", help="NetCDF to write")
    p.add_argument(
        "--figure-prefix",
        metavar="PREFIX",
        help="also draw PREFIXtracers.png (fig. 5A,B), PREFIXmsd.png (5C), PREFIXcpdf.png, "
        "PREFIXstate.png (the filament's state)",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        metavar="N",
        help="threads for the tracer velocity (default 1, the serial kernel: the threaded "
        "one only pays on an otherwise idle machine)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")


def _cmd_tracers(args) -> int:
    import yaml

    from .io import write_dataset, write_partial
    from .mixing.study import MixingError, run_mixing
    from .report.figures import (
        cpdf_figure,
        msd_figure,
        save_figure,
        tracer_snapshot_figure,
        window_state_figure,
    )

    spec_path = Path(args.spec)
    if not spec_path.is_file():
        raise FileNotFoundError(f"--spec {args.spec}: file does not exist")
    spec = yaml.safe_load(spec_path.read_text()) or {}
    if not isinstance(spec, dict):
        raise ValueError(f"--spec {args.spec}: must hold a mapping of keys")
    if set(spec) == {"tracers"}:
        spec = spec["tracers"] or {}
    base = load_scene(args.scene) if args.scene else None
    say = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    try:
        ds = run_mixing(base, spec, progress=say, threads=args.threads)
    except MixingError as err:
        failed = write_partial(err.dataset, args.output)
        print(f"filsim: {err}; partial study written to {failed}", file=sys.stderr)
        return 1
    write_dataset(ds, args.output)
    if args.figure_prefix:
        prefix = args.figure_prefix
        save_figure(tracer_snapshot_figure(ds), f"{prefix}tracers.png")
        save_figure(msd_figure(ds), f"{prefix}msd.png")
        save_figure(cpdf_figure(ds), f"{prefix}cpdf.png")
        save_figure(window_state_figure(ds), f"{prefix}state.png")
    if not args.quiet:
        print(f"filsim: wrote {args.output}", file=sys.stderr)
    return 0


CONTINUE_HELP = """\
Follow a periodic orbit of the period map in mubar, to where it ends.

The orbit is first solved at --from (default: the run's mubar) from one of
two starts: a near recurrence of the run's period ends after --period
periods (the --seed-rank-th closest, after --transient period ends; with
--extend M the run is first integrated M more periods from its last state,
with its own scene, which comes closer to the orbits it shadows), or a
converged orbit of a cycle file (--cycles FILE --cycle K). Each next mubar
is solved by Newton-Krylov from a secant prediction of the last two orbits;
a failed step is halved until it is shorter than --min-step. The output
holds every converged mubar with its residual, Floquet multipliers and orbit
point, every failed attempt, and where the orbit ends: between the last
mubar that converged and the first that did not. At a fold (saddle-node) a
real multiplier goes to 1 there, and beyond it only a ghost is left, where
trajectories linger and seeds look good but never converge.

examples:
  filsim continue results/runs/sigma1/mubar1.67e+06.nc --period 1 --extend 4400 \\
      --from 1.62e6 --to 1.67e6 --step 0.005 --min-step 2e-4 -o p1.nc --figure p1.png
  filsim continue results/runs/sigma1/mubar1.67e+06.nc \\
      --cycles results/cycles/sigma1/mubar1.67e+06.nc --cycle 0 --to 1.5e6 -o c.nc
"""


def _add_continue(sub) -> None:
    from .orbits.run_files import CONTINUATION_DEFAULTS

    def _default(key):
        return f" (default {CONTINUATION_DEFAULTS[key]})"

    p = sub.add_parser(
        "continue",
        help="follow a periodic orbit in mubar to where it ends (fold, ghost)",
        description=CONTINUE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "run", metavar="RUN.nc", help="a run (its scene, and seeds from its period ends)"
    )
    p.add_argument("--period", type=int, help="period p to solve for (default: the cycle's)")
    p.add_argument("--from", dest="mubar_from", type=float, help="first mubar (default: the run's)")
    p.add_argument("--to", dest="mubar_to", type=float, required=True, help="last mubar")
    p.add_argument(
        "--step",
        type=float,
        default=argparse.SUPPRESS,
        help="largest step, fraction of --from" + _default("step"),
    )
    p.add_argument(
        "--min-step",
        type=float,
        default=argparse.SUPPRESS,
        help="smallest step, fraction of --from" + _default("min_step"),
    )
    p.add_argument(
        "--seed-rank",
        type=int,
        default=argparse.SUPPRESS,
        help="which recurrence seed (0: closest)" + _default("seed_rank"),
    )
    p.add_argument(
        "--transient",
        type=int,
        default=argparse.SUPPRESS,
        help="period ends dropped before seeds" + _default("transient"),
    )
    p.add_argument(
        "--extend",
        type=int,
        default=argparse.SUPPRESS,
        metavar="M",
        help="periods added to the run" + _default("extend"),
    )
    p.add_argument(
        "--divisor-margin",
        type=float,
        default=argparse.SUPPRESS,
        help="skip seeds within this factor as close to recurring after a divisor of p"
        + _default("divisor_margin"),
    )
    p.add_argument("--cycles", metavar="FILE", help="start from an orbit of this cycle file")
    p.add_argument("--cycle", type=int, metavar="K", help="index of that orbit (with --cycles)")
    p.add_argument(
        "--rtol",
        type=float,
        default=argparse.SUPPRESS,
        help="map tolerance (rtol = atol)" + _default("rtol"),
    )
    p.add_argument(
        "--jvp-rtol",
        type=float,
        default=argparse.SUPPRESS,
        help="tolerance of the Newton steps' Jacobian-vector products (0: --rtol)"
        + _default("jvp_rtol"),
    )
    p.add_argument(
        "--tol",
        type=float,
        default=argparse.SUPPRESS,
        help="relative residual of an orbit" + _default("tol"),
    )
    p.add_argument(
        "--max-iter",
        type=int,
        default=argparse.SUPPRESS,
        help="Newton iterations per mubar" + _default("max_iter"),
    )
    p.add_argument(
        "--floquet",
        type=int,
        default=argparse.SUPPRESS,
        help="multipliers per orbit (0: none)" + _default("floquet"),
    )
    p.add_argument(
        "--steps-per-period",
        type=int,
        default=argparse.SUPPRESS,
        help="shooting points per period" + _default("steps_per_period"),
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT.nc", help="NetCDF to write")
    p.add_argument("--figure", metavar="FIG.png", help="also draw multipliers against mubar")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")


def _cmd_continue(args) -> int:
    from .orbits.run_files import CONTINUATION_DEFAULTS, continuation_to_file

    # options left out keep CONTINUATION_DEFAULTS (argparse.SUPPRESS leaves them unset)
    params = {k: v for k, v in vars(args).items() if k in CONTINUATION_DEFAULTS}
    params["from"], params["to"] = args.mubar_from, args.mubar_to
    cont, ds = continuation_to_file(args.run, params, args.output, progress=not args.quiet)
    if args.figure:
        from .report.figures import continuation_figure, save_figure

        save_figure(continuation_figure(ds), args.figure)
    return 0 if cont.values else 1


def _cmd_methods(args) -> int:
    from .integrate import METHODS

    for m in METHODS.values():
        kind = "implicit" if m.implicit else "explicit"
        print(f"{m.name:12s} order {m.order}  {kind}  {m.description}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="filsim",
        description="Flexible filament in time-periodic viscous shear flow.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_simulate(sub)
    _add_plot(sub)
    _add_bench(sub)
    _add_tracers(sub)
    _add_continue(sub)
    sub.add_parser("methods", help="list the integrators")
    parser._subcommands = sub.choices  # for errors in a subcommand's words (main)
    return parser


COMMANDS = {
    "simulate": _cmd_simulate,
    "plot": _cmd_plot,
    "bench": _cmd_bench,
    "tracers": _cmd_tracers,
    "continue": _cmd_continue,
    "methods": _cmd_methods,
}


def main(argv: list[str] | None = None) -> int:
    import difflib

    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        # the subcommand's own usage, not the top-level one argparse would show
        command = parser._subcommands[args.command]
        known = [o for action in command._actions for o in action.option_strings]
        close = difflib.get_close_matches(extra[0].split("=")[0], known, n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        command.error(f"unrecognized arguments: {' '.join(extra)}{hint}")
    try:
        return COMMANDS[args.command](args)
    except (SceneError, FileNotFoundError, ValueError) as err:
        print(f"filsim: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
