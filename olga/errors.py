"""The one error family of Olga.

Every message names the bad value, where it came from and what was expected.
"""

from __future__ import annotations


class OlgaError(Exception):
    """Base of every error Olga raises on purpose."""


class ParameterError(OlgaError, ValueError):
    """A parameter value or name that the character cannot take."""


class CharacterFileError(OlgaError):
    """A character file that cannot be read or written.

    ``path`` is the file, ``where`` the place inside it (a JSON-pointer-like path such as
    ``parameters[3].deformators[1].influence``, or ``""`` for the file as a whole).
    """

    def __init__(self, path, where: str, message: str):
        self.path = str(path)
        self.where = where
        self.message = message
        at = f" at {where}" if where else ""
        super().__init__(f"{self.path}{at}: {message}")


class MissingDependency(OlgaError):
    """An optional part (a library or a system package) that is not installed."""

    def __init__(self, what: str, install: str):
        super().__init__(f"{what} is not available: {install}")
