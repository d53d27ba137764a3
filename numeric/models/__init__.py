"""Numeric application models generated from :mod:`derive.models` (mirrors its layout).

- :mod:`numeric.models.cips`: the cart inverted pendulum of Chapter 5 (Table 5.1, Appendix A):
  coefficients (5.9), (5.12), linearised state space, transfer functions, the nonlinear
  accelerations (numpy or ``math`` backend), parameter groups and energy, generated from
  :mod:`derive.models.cips`; used by :mod:`numeric.cips` and :mod:`numeric.pendulum_loop`.
- :mod:`numeric.models.lfc`: the load-frequency-control loop and plant matrices of Chapter 6,
  generated from :mod:`derive.models.lfc` by :mod:`derive.codegen` and evaluated batched over
  arrays of parameters.
- :mod:`numeric.models.rips`: the rotary inverted pendulum of Section 3.6.3 and Appendix B
  (Table B.1): the linear model (3.146), the transfer-function coefficients (3.145), the
  nonlinear accelerations (B.1)-(B.3) (parameters as arguments or folded in; numpy or ``math``
  backend) and the energy, generated from :mod:`derive.models.rips`; used by
  :mod:`numeric.rips` and :mod:`numeric.pendulum_loop`.

Each generated function's docstring documents its arguments (the thesis's parameter symbols,
the states and the input; ``arg_docs`` of :func:`derive.codegen.generate`).

Every submodule is also reachable as an attribute (``numeric.models.lfc``) without importing it
first: it is imported on first use.
"""

from derive._lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(__name__, __path__, {})
