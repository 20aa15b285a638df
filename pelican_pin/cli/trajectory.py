"""Commands of :mod:`pelican_pin.trajectory` (moving here)."""

from ..trajectory import register_cli

__all__ = ["register_cli"]
