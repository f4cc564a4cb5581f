"""filsim: a flexible elastic filament in time-periodic viscous shear flow."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("filsim")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"
