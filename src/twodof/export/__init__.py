"""Code generation for digital controllers."""

from .c import export_c

__all__ = ["export_c"]
