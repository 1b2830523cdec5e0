"""sbopt: Stockbridge damper placement by exact physics and multi-objective search."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("sbopt")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.1.0+src"
