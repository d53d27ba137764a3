"""The one error type for bad user input.

Every function that takes user input (plants, polynomials, weights, rules) raises
:class:`InputError` with a one-line message; the command line turns it into
``pidkit: error: <message>`` and exit status 2.
"""


__all__ = ["InputError", "NumericalError"]


class InputError(ValueError):
    """Bad user input: unparsable, improper, out of range or inconsistent."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class NumericalError(InputError):
    """The inputs are legal but the computation leaves double precision (overflow, an invalid
    operation, a numerically singular matrix): exit status 2 like any other input error, with a
    message that says what failed (raised by the command runner, :mod:`reports.cli`, and by
    numeric code that detects it first)."""
