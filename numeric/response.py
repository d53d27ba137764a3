"""One response type for every simulator of the package (issue 16 item 4).

:class:`Response` is the base of the simulators' results: :class:`numeric.simulate.SimResult`,
:class:`numeric.cips.CipsSimResult`, :class:`numeric.pendulum_loop.LoopResult`,
:class:`numeric.adaptive.AdaptiveResult` and :class:`numeric.lfc.LfcResult`.  Each keeps its
own attribute names (``res.y``, ``res.theta``, ``res.X``, ...; nothing that reads them
changes) and declares which of them are *signals*; the base gives them one interface:

* ``t`` ``[nt]`` and ``settings`` (what was simulated and how) on every result;
* :meth:`Response.signal` / :meth:`Response.signals`: the named signals, each ``[B, ..., nt]``
  (batch first, time last; a single-run result such as ``LoopResult``, stored ``[nt, 4]``, is
  given as ``[1, 4, nt]``);
* :attr:`Response.diverged` ``[B]`` and :attr:`Response.divergence_time` ``[B]`` (``nan``: never),
  from the simulator's own divergence record where it has one (``AdaptiveResult.diverged_at``,
  ``LfcResult.finite``, ``LoopResult.diverged_at``), else the first sample at which a signal of
  the case is not finite;
* export without a new dependency: :meth:`Response.columns` (a dict of equal-length columns,
  long format with a ``case`` column), :meth:`Response.to_csv` (CSV text) and
  :meth:`Response.to_dataframe` (a ``pandas.DataFrame``; pandas is imported only there, it is
  in the lock file through panel but is not a dependency of pidkit);
* :meth:`Response.to_timeresponse`: one case as python-control's ``control.TimeResponseData``
  (outputs, inputs and states chosen per result type, with labels), so python-control's
  accessors (``.outputs``, ``.to_pandas()``, ``control.step_info`` on its arrays) and plots
  apply.

Why our own: python-control's ``TimeResponseData`` holds one system's response (traces share
inputs) and is what :meth:`Response.to_timeresponse` returns, but the simulators here return
batches of differently parametrised loops with signals of several shapes (candidates' outputs
``[B, k, nt]``, areas ``[B, areas, nt]``) and per-case divergence, which it has no place for.
"""

from __future__ import annotations

import io
import math

import numpy as np

from derive.errors import InputError

__all__ = ["Response"]


class Response:
    """Base of the simulators' results (module docstring).

    A subclass is a dataclass with the attributes ``t`` and ``settings`` and sets the class
    attributes ``SIGNALS`` (names of its ``[B, ..., nt]`` attributes; ``None``-valued ones are
    skipped), ``OUTPUTS``, ``INPUTS``, ``STATES`` (the signals :meth:`to_timeresponse` uses by
    default) and ``LABELS`` (``{signal: attribute holding the labels of its second axis}``).

    Examples
    --------
    >>> import numpy as np
    >>> from numeric.simulate import PID, simulate
    >>> res = simulate(([1.0], [1.0, 1.0]), PID(1.0, 1.0), np.linspace(0.0, 1.0, 11))
    >>> res.signal("y").shape, bool(res.diverged[0])
    ((1, 11), False)
    >>> list(res.columns(case=0))
    ['t', 'y', 'u', 'e', 'r', 'v']
    >>> res.to_timeresponse(0).output_labels
    ['y']
    """

    SIGNALS: tuple = ()
    OUTPUTS: tuple = ()
    INPUTS: tuple = ()
    STATES: tuple = ()
    LABELS: dict = {}

    # ------------------------------------------------------------------ named signals
    @property
    def signal_names(self) -> tuple:
        """The names of the signals this result holds (``None``-valued ones left out)."""
        return tuple(n for n in self.SIGNALS if getattr(self, n, None) is not None)

    def signal(self, name: str) -> np.ndarray:
        """One named signal as ``[B, ..., nt]``.

        Parameters
        ----------
        name : str
            One of :attr:`signal_names`.

        Returns
        -------
        numpy.ndarray
            The stored array (not a copy) for a batched result.
        """
        if name not in self.signal_names:
            raise InputError(f"{type(self).__name__} has no signal {name!r}; it has "
                             f"{', '.join(self.signal_names)}")
        return self._batched(name, np.asarray(getattr(self, name)))

    def _batched(self, name: str, a: np.ndarray) -> np.ndarray:
        """``[B, ..., nt]`` view of a stored signal (subclasses with another layout override)."""
        return a

    def signals(self) -> dict:
        """All named signals, ``{name: [B, ..., nt]}`` (:meth:`signal`)."""
        return {n: self.signal(n) for n in self.signal_names}

    @property
    def n_cases(self) -> int:
        """The batch size ``B``."""
        names = self.signal_names
        return int(self.signal(names[0]).shape[0]) if names else 0

    def labels(self, name: str) -> list:
        """Column labels of a signal's middle axes: ``[""]`` for ``[B, nt]``, else one label
        per index (``"[0]"``, ``"[x]"`` from ``LABELS``, ``"[0,1]"`` for two axes).

        Parameters
        ----------
        name : str
            One of :attr:`signal_names`.
        """
        shape = self.signal(name).shape[1:-1]
        if not shape:
            return [""]
        names = getattr(self, self.LABELS[name], None) if name in self.LABELS else None
        if names is not None and len(shape) == 1 and len(names) == shape[0]:
            return [f"[{v}]" for v in names]
        return ["[" + ",".join(map(str, ix)) + "]" for ix in np.ndindex(*shape)]

    # --------------------------------------------------------------------- divergence
    def _first_bad(self, bound: float = math.inf) -> np.ndarray:
        """``[B]``: the first sample at which a signal of the case is not finite or (with a
        ``bound``) has magnitude ``>= bound``; -1 where there is none."""
        B, nt = self.n_cases, np.asarray(self.t).size
        bad = np.zeros((B, nt), dtype=bool)
        for n in self.signal_names:
            a = self.signal(n)
            if np.issubdtype(a.dtype, np.number):
                a = a.reshape(B, -1, nt)
                with np.errstate(invalid="ignore"):
                    bad |= ~(np.isfinite(a) & (np.abs(a) < bound)).all(axis=1)
        return np.where(bad.any(axis=1), bad.argmax(axis=1), -1)

    def _divergence_index(self) -> np.ndarray:
        """``[B]``: the sample at which the case diverged, -1 if it did not (or when that is
        not recorded).  Default: the first non-finite sample of a signal of the case; a
        simulator with its own divergence record overrides this."""
        return self._first_bad()

    def _diverged_flags(self) -> np.ndarray:
        return np.asarray(self._divergence_index()) >= 0

    @property
    def diverged(self) -> np.ndarray:
        """``[B]`` bool: the case diverged (the simulator's record, else a non-finite signal)."""
        return np.asarray(self._diverged_flags(), dtype=bool)

    @property
    def divergence_time(self) -> np.ndarray:
        """``[B]`` float: the time at which the case diverged (``nan``: it did not, or the
        simulator flags it without a time)."""
        idx = np.asarray(self._divergence_index())
        t = np.asarray(self.t, float)
        return np.where(idx >= 0, t[np.maximum(idx, 0)], math.nan)

    # ------------------------------------------------------------------------- export
    def _case(self, case) -> int:
        B = self.n_cases
        if isinstance(case, bool) or not isinstance(case, (int, np.integer)) or not (
                -B <= case < B):
            raise InputError(f"case must be an integer in 0..{B - 1}, got {case!r}")
        return int(case) % B

    def columns(self, case: int | None = None) -> dict:
        """The signals as equal-length 1-D columns: ``t``, then one column per signal and
        index (``"y"``, ``"u[0]"``, ``"states[theta]"``); ``case=None``: all cases one below
        the other with a leading ``case`` column (long format).

        Parameters
        ----------
        case : int or None
            One case of the batch, or ``None`` for all.

        Returns
        -------
        dict
            ``{column name: numpy.ndarray}``.
        """
        t = np.asarray(self.t, float)
        cases = range(self.n_cases) if case is None else [self._case(case)]
        out = {}
        if case is None:
            out["case"] = np.repeat(np.arange(self.n_cases), t.size)
        out["t"] = np.tile(t, len(cases))
        for n in self.signal_names:
            a = self.signal(n)
            flat = a.reshape(a.shape[0], -1, t.size)[list(cases)]
            for j, lab in enumerate(self.labels(n)):
                out[n + lab] = flat[:, j, :].reshape(-1)
        return out

    def to_csv(self, case: int | None = None) -> str:
        """:meth:`columns` as CSV text (header line, full precision ``%.17g``).

        Parameters
        ----------
        case : int or None
            As :meth:`columns`.
        """
        cols = self.columns(case)
        buf = io.StringIO()
        data = np.column_stack([np.asarray(v, float) for v in cols.values()])
        np.savetxt(buf, data, fmt="%.17g", delimiter=",", header=",".join(cols), comments="")
        return buf.getvalue()

    def to_dataframe(self, case: int | None = None):
        """:meth:`columns` as a ``pandas.DataFrame`` (pandas imported here only).

        Parameters
        ----------
        case : int or None
            As :meth:`columns`.
        """
        try:
            import pandas
        except ImportError:  # pragma: no cover - pandas is in the lock file
            raise InputError("to_dataframe needs pandas; use columns() or to_csv()") from None
        return pandas.DataFrame(self.columns(case))

    def _rows(self, names, b: int):
        """``(rows [k, nt], labels)`` of the signals ``names`` for case ``b``."""
        rows, labs = [], []
        nt = np.asarray(self.t).size
        for n in names:
            a = self.signal(n)
            rows.append(a[b].reshape(-1, nt))
            labs += [n + lab for lab in self.labels(n)]
        return (np.concatenate(rows, axis=0) if rows else None), (labs or None)

    def to_timeresponse(self, case: int = 0, outputs=None, inputs=None, states=None):
        """One case as ``control.TimeResponseData`` (python-control's response type).

        Parameters
        ----------
        case : int
            The case of the batch.
        outputs, inputs, states : sequence of str or None
            Signal names for the response's outputs, inputs and states (``None``: this result
            type's defaults ``OUTPUTS``, ``INPUTS``, ``STATES``; ``()`` for none).

        Returns
        -------
        control.TimeResponseData
            ``time`` = ``t``; ``outputs``/``inputs``/``states`` ``[k, nt]`` (squeezed by
            python-control for one signal) with labels ``"y"``, ``"states[theta]"``, ...
        """
        import control

        b = self._case(case)
        sel = {}
        for what, given, default in (("outputs", outputs, self.OUTPUTS),
                                     ("inputs", inputs, self.INPUTS),
                                     ("states", states, self.STATES)):
            names = tuple(default if given is None else given)
            for n in names:
                if n not in self.signal_names:
                    raise InputError(f"{type(self).__name__} has no signal {n!r}")
            sel[what] = self._rows(names, b)
        y, ylab = sel["outputs"]
        if y is None:
            raise InputError("to_timeresponse needs at least one output signal")
        u, ulab = sel["inputs"]
        x, xlab = sel["states"]
        siso = y.shape[0] == 1 and (u is None or u.shape[0] == 1)
        return control.TimeResponseData(
            np.asarray(self.t, float), y, states=x, inputs=u, issiso=siso, output_labels=ylab,
            input_labels=ulab, state_labels=xlab, title=f"{type(self).__name__}, case {b}",
            sysname=type(self).__name__)

