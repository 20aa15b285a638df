"""Tables of the properties (moving here from :mod:`pelican_pin.properties`)."""

from ..properties import bounds_table

__all__ = ["bounds_table"]
