"""The ``trajectory`` section of verify (moving here from :mod:`pelican_pin.trajectory`)."""

from ..trajectory import verify_section

__all__ = ["verify_section"]
