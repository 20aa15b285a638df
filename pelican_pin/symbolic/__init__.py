"""The symbolic face: the Pelican's model derived by Euler-Lagrange, and the closed form proven.

What it is for: to show, exactly and without trusting the book's printing or the package's
typing, that the closed form of :mod:`pelican_pin.formulas` is the model of Fig. 5.2.

- :func:`derive` (:mod:`.derivation`): from the geometry of Fig. 5.2 and Table 5.1's symbols,
  the energies (5.1)-(5.2), Lagrange's equations (5.3)-(5.4), ``M``, the Christoffel symbols
  of (5.6), ``C``, ``g``, the derivatives, the regressor ``τ = Y θ`` and Table 5.2, as a
  :class:`Derivation` of sympy objects (for code generation with sympy's printers too).
- :func:`prove` (:mod:`.proofs`): every formula function on sympy symbols against the
  derivation, and the model's properties, each a :class:`Proof`; :data:`SLOW_PROOFS` names
  those that take seconds.
- :func:`latex` (:mod:`.latex`): LaTeX of the derived quantities (``pelican-pin latex``).

``verify``'s "derived" section, the proofs as checks, is :mod:`pelican_pin.verify.derived`.

sympy is an optional extra (``pip install 'pelican-pin[symbolic]'``). Importing this package
does not import it: the functions do, and without it raise
:class:`~pelican_pin.errors.PelicanError` naming the extra.
"""

from __future__ import annotations

from .derivation import PARAMETERS, Derivation, derive
from .latex import latex
from .proofs import SLOW_PROOFS, Proof, prove

__all__ = ["PARAMETERS", "SLOW_PROOFS", "Derivation", "Proof", "derive", "latex", "prove"]
