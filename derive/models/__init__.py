"""Symbolic plant models derived from first principles (SymPy only).

- :mod:`derive.models.cips`: the cart inverted pendulum system (CIPS) of thesis Section 5.3 and
  Appendix A (Lagrange's equations, linearisation, state space, transfer functions, and the
  symbolic check of the printed equations (5.1)-(5.13), (A.1)-(A.11), (5.147)-(5.150)).
- :mod:`derive.models.rips`: the rotary inverted pendulum (Furuta pendulum) of Section 3.6.3 and
  Appendix B ((B.1)-(B.3), (3.145)-(3.146) as printed and corrected).
- :mod:`derive.models.lfc`: the load-frequency-control blocks and plants of Chapter 6
  ((6.1)-(6.4), (6.13)-(6.15), (6.33)).

Stable imports::

    from derive.models import cips, lfc, rips    # each module's __all__ is its public API

Every submodule is also reachable as an attribute (``derive.models.cips``) without importing it
first: it is imported on first use.
"""

from derive._lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(__name__, __path__, {})
