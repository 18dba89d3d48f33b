"""Exceptions for bad input. Every one carries a message for a person, naming what is
wrong; the CLI prints it on one line and exits with code 2."""


def short_repr(value: object, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters, for quoting bad input in a one-line error."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class InputError(ValueError):
    """Base class: the user's input (a file, an argument, a model) is wrong."""


class ParamsError(InputError):
    """A params file or params object is malformed."""


class ExportError(InputError):
    """A network cannot be exported to firmware: a bad name, a value the chosen number
    format cannot hold, or a network too big for the board's RAM or time budget."""


class ModelError(InputError):
    """A robot model (MJCF) cannot be used as asked: a missing actuator, a CPG step that
    is not a whole number of physics steps, a feature MJX cannot run."""


class JobError(InputError):
    """An optimisation job file (or its checkpointed run) is malformed or inconsistent."""
