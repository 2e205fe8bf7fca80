"""One error type for bad user input: it names the file, the field and the fix."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from a user file, flag or API call.

    The message reads ``SOURCE: field 'FIELD': PROBLEM. Fix: FIX`` so that a user knows where to
    look and what to change. The CLI prints it and exits with status 2, before writing anything.
    """

    def __init__(self, source: str, field: str | None, problem: str, fix: str):
        self.source = str(source)
        self.field = field
        self.problem = problem
        self.fix = fix
        where = f"{self.source}: field '{field}'" if field else self.source
        super().__init__(f"{where}: {problem}. Fix: {fix}")


def require_positive(value, name: str, source: str) -> float:
    """``value`` as a float if it is finite and > 0, else an InputError naming ``name`` (SI units)."""
    number = float(value)
    if not (number > 0.0 and number != float("inf")):
        raise InputError(source, name, f"must be positive, got {value!r}", f"give {name} as a positive number in SI units")
    return number
