"""Commands of :mod:`pelican_pin.sim` (moving here)."""

from ..sim import register_cli

__all__ = ["register_cli"]
