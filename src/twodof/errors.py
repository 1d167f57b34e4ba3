"""Exceptions and warnings of twodof.

Every error a user can cause subclasses a built-in (``ValueError`` for bad
input) so that generic handlers keep working, and says what was expected and
what was given.
"""


class TwoDOFError(Exception):
    """Base class of all twodof errors."""


class PolynomialError(TwoDOFError, ValueError):
    """A coefficient array is empty, not finite, or not a polynomial."""


class PlantError(TwoDOFError, ValueError):
    """The plant c(s)/a(s) violates (3.2): improper, or a and c not coprime."""


class WeightError(TwoDOFError, ValueError):
    """An LQR weight rho or sigma is not a finite positive number."""


class DesignError(TwoDOFError, ValueError):
    """The design equations have no (unique) solution for the given data."""


class SingularEquationError(DesignError):
    """A Diophantine equation's Sylvester matrix is singular to working precision."""


class AccuracyWarning(UserWarning):
    """A numerical result failed its residual check; accuracy is in doubt."""


class OutputError(TwoDOFError, ValueError):
    """An output path cannot be written as asked (it is not a regular file, say)."""
