"""The armtrack exception tree.

Every error armtrack raises for bad input is a subclass of :class:`ArmtrackError`,
which is itself a :class:`ValueError`, so ``except ValueError`` keeps working for
callers that do not know armtrack. Planner and controllers add subclasses in their
own ``errors`` modules.
"""

from __future__ import annotations

from typing import Any


class ArmtrackError(ValueError):
    """Base class of every error armtrack raises for bad input or infeasible requests.

    Attributes:
        argument: name of the offending argument, when there is one.
    """

    def __init__(self, message: str, *, argument: str | None = None, **data: Any):
        super().__init__(message)
        self.argument = argument
        for key, value in data.items():
            setattr(self, key, value)


class InvalidArgument(ArmtrackError):
    """An argument has the wrong type, shape, or a non-finite or out-of-range value."""


class InvalidDHTable(ArmtrackError):
    """A Denavit–Hartenberg row is malformed (unknown joint type, bad inertia...)."""


class InvalidURDF(ArmtrackError):
    """A URDF file or string could not be parsed or has no usable chain."""


class InvalidDescription(ArmtrackError):
    """A robot description file (YAML/TOML) is malformed; names file, row, field."""


class InvalidScene(ArmtrackError):
    """A scene request or file is malformed (name clash, unknown name, bad field).

    Scene-file errors name the file, the entry and the field.
    """


class SingularMassMatrix(ArmtrackError):
    """The mass matrix D(q) is singular, so forward dynamics is undefined."""


class MissingDependency(ArmtrackError, ImportError):
    """An optional dependency needed by the requested feature is not installed."""
