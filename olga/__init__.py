"""Olga: a toolkit for building and animating talking agents.

Data flows one way: character file -> Character -> parameter values over time ->
deformed vertices -> renderer -> screen or video.  See docs/architecture.md.

Importing this package is cheap: Tk, PyOpenGL, eSpeak NG and PyAV load when first needed.
"""

from olga import blas
from olga.errors import CharacterFileError, OlgaError, ParameterError

blas.one_thread_unless_asked()  # before numpy starts its threads, where it has not yet

__version__ = "0.1.0"

__all__ = ["CharacterFileError", "OlgaError", "ParameterError", "__version__"]
