"""The verify command (moving here)."""

from ..verify import register_cli

__all__ = ["register_cli"]
