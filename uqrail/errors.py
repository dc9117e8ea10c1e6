"""Exception and warning hierarchy of uqrail.

Every error raised on purpose derives from :class:`UqrailError` and, where one
fits, from the matching builtin, so that ``except LookupError`` keeps working
for callers who do not know uqrail.
"""

from __future__ import annotations

__all__ = [
    "DuplicatePluginError",
    "PluginLoadError",
    "PluginLoadWarning",
    "PluginNotFoundError",
    "ResultError",
    "StudyError",
    "TaskError",
    "UqrailError",
    "UqrailWarning",
    "ValidationError",
]


class UqrailError(Exception):
    """Base class of every error raised by uqrail on purpose.

    The command line prints its message alone and exits with
    :attr:`exit_status`.
    """

    #: Exit status of the ``uqrail`` command: 2 for a user error.
    exit_status: int = 2


class ValidationError(UqrailError, ValueError):
    """A value object or an argument was given an impossible value."""


class StudyError(ValidationError):
    """A study file is malformed; the message names the key and what is allowed.

    Parameters
    ----------
    key : str
        Dotted path of the offending key in the study file (``""`` for the file).
    message : str
        What is wrong and what is allowed.
    """

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)


class ResultError(UqrailError, ArithmeticError):
    """A computed result is unusable (non-finite numbers, chunks that do not fit).

    Nothing is written; the command exits with status 1, not 0.
    """

    exit_status = 1


class TaskError(UqrailError, RuntimeError):
    """A task of a run failed where it ran (a Dask worker that died, or an exception raised
    on it); the message names the task, the cause and what to do.

    Nothing is written but the finished tasks' checkpoints; the command exits with status 1.
    """

    exit_status = 1


class PluginNotFoundError(UqrailError, LookupError):
    """No installed plugin of the requested kind has the requested name."""


class DuplicatePluginError(UqrailError, RuntimeError):
    """Two installed plugins claim the same name for the same kind."""


class PluginLoadError(UqrailError, ImportError):
    """A plugin listed by reference cannot be imported, or is not what it declared.

    Raised when a study first uses the class (a plugin's module failing to import
    at discovery is a :class:`PluginLoadWarning` instead, and the plugin is skipped).
    """


class UqrailWarning(UserWarning):
    """Base class of the warnings uqrail emits."""


class PluginLoadWarning(UqrailWarning):
    """An entry point of group ``uqrail`` could not be imported and was skipped."""
