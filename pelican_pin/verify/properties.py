"""The ``properties`` section of verify (moving here from :mod:`pelican_pin.properties`)."""

from ..properties import verify_section

__all__ = ["verify_section"]
