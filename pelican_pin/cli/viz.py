"""Commands of :mod:`pelican_pin.viz` (moving here)."""

from ..viz import register_cli

__all__ = ["register_cli"]
