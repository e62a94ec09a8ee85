"""The exceptions symsusp raises for bad input, stale artefacts and failed checks.

Every one is a :class:`SymsuspError`, which is a :class:`ValueError`: code that already
catches ``ValueError`` for bad arguments keeps working, and the CLI prints
``symsusp: error: <message>`` (exit status 2) instead of a traceback.  The subclasses
exist where a caller would want to tell the cases apart.
"""

__all__ = ["SymsuspError", "ParameterError", "ModelError", "ArtefactError",
           "SynthesisError", "OutputError", "DesignError"]


class SymsuspError(ValueError):
    """A user-facing error: bad input, stale artefacts, a failed check."""


class ParameterError(SymsuspError):
    """A parameter value or parameter file is not allowed (the message names the field)."""


class ModelError(SymsuspError):
    """An unknown model, signal or matrix name, or an object of another model."""


class ArtefactError(SymsuspError):
    """``generated/`` is missing, incomplete or stale (``symsusp generate`` fixes it)."""


class SynthesisError(SymsuspError):
    """No certified controller: the design problem is infeasible or the solver failed."""


class OutputError(SymsuspError):
    """An output folder or file cannot be written (not a folder, not writable, in use)."""


class DesignError(SymsuspError):
    """A design declaration is not allowed (the message names the file and the field)."""
