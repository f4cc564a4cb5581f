"""Passive tracers and mixing (paper III.C): velocity, advection, the filament's state,
statistics and tails, the study and its Dataset.

The study's functions are re-exported here (``filsim.mixing.run_mixing``).
"""

from .dataset import COMPONENTS, KINDS, PAPER_TAIL, VARIABLES, mixing_dataset, mixing_statistics
from .study import SPEC_DEFAULTS, MixingError, mixing_scene, mixing_spec, run_mixing, spin_up

__all__ = [
    "COMPONENTS",
    "KINDS",
    "MixingError",
    "PAPER_TAIL",
    "SPEC_DEFAULTS",
    "VARIABLES",
    "mixing_dataset",
    "mixing_scene",
    "mixing_spec",
    "mixing_statistics",
    "run_mixing",
    "spin_up",
]
