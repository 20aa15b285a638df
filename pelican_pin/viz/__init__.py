"""The Pelican in 3-D with meshcat: a live viewer, animations, HTML pages and PNG pictures.

Built on Pinocchio's ``MeshcatVisualizer``. The camera looks at the arm face-on as in the book's
Fig. 5.2 (``x`` right, ``y`` up) and frames it tightly: ``framing="workspace"`` fits the whole
disc the arm can reach, centred on the shoulder; ``framing="fit"`` fits what is drawn (a pose,
every pose of an animation, the tip's path), so that the arm fills the picture.

- :class:`Viewer`: the arm in a meshcat scene, served by a private meshcat server bound to
  127.0.0.1 only (:mod:`.server`), or attached to a running server.
- :func:`show`, :func:`animate`, :func:`shutdown`: one viewer shared by the process.
- :func:`export_html`: a self-contained page (the viewer and the scene embedded) that opens
  from disk; :func:`picture`: a PNG of a pose, or of a trajectory at a time.
- :func:`screenshot`: a saved page photographed by headless Chromium.
- :func:`pose_at`: the pose of a trajectory at a time, as an animation plays it.
- :class:`Camera`: where the camera looks and from how far (:meth:`Viewer.frame`).

The package's modules, one job each: :mod:`.server` (the loopback server's lifecycle),
:mod:`.viewer`, :mod:`.framing` (the camera), :mod:`.page` (rewriting meshcat's static page),
:mod:`.inputs` (poses and trajectories), :mod:`.shared`, :mod:`.export` and
:mod:`.screenshots`. The commands ``pelican-pin view``, ``animate`` and ``picture`` are in
:mod:`pelican_pin.cli.viz`. meshcat and Pinocchio are imported inside the functions that use
them, so importing this package stays light.
"""

from .export import export_html, picture
from .framing import Camera
from .inputs import pose_at
from .screenshots import screenshot
from .shared import animate, show, shutdown
from .viewer import Viewer

__all__ = [
    "Camera",
    "Viewer",
    "animate",
    "export_html",
    "picture",
    "pose_at",
    "screenshot",
    "show",
    "shutdown",
]
