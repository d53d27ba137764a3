"""Load frequency control (Chapter 6): parameters, plants and a batched LFC simulator.

Models (Section 6.3; symbolic counterparts in :mod:`derive.models.lfc`):

* ``"nonreheat"``: governor ``G_G = 1/(1 + s T_G)``, turbine ``G_T = 1/(1 + s T_T)``, power
  system ``G_P = K_P/(1 + s T_P)``, droop ``1/R``; (6.1)-(6.2).
* ``"reheat"``: turbine ``(c T_R s + 1)/((1 + s T_R)(1 + s T_T))`` ((6.3)-(6.4), with the
  printed ``c T_R + 1`` corrected to ``c T_R s + 1``).
* ``"two_area"``: two areas coupled by the tie line ``dP_tie,i/dt = 2 pi sum_j T_ij
  (Δf_i - Δf_j)`` (6.6); each PID acts on its area control error ``ACE_i = B_i Δf_i +
  ΔP_tie,i`` (6.5).  An area whose parameters carry ``T_R`` and ``c`` gets the reheat turbine.
* ``"newengland"``: three areas of the reduced New England model (6.33) with Table 6.7:
  ``G_P = 1/(2 H s + D)`` (stored also as ``K_P = 1/D``, ``T_P = 2H/D``), ``R = 0.05``,
  ``B_i = D_i + 1/R`` (Case 4).

Sign conventions (ERRATA, Chapter 6): the load ``ΔP_d`` enters at the power-system input, the
controller acts on ``e = -ACE`` (single area: ``e = -Δf``) and adds ``u`` to the governor input
``u - Δf/R``; for one area without nonlinear blocks ``Δf/ΔP_d = -G_P/(1 + G_G G_T G_P (1/R +
C))`` exactly.  ``Δf`` is in Hz for the ``K_P`` models (``K_P`` in Hz/p.u. MW) and in p.u. of
the nominal frequency for ``"newengland"`` (multiply by 60 for Hz; recorded in
``LfcResult.settings["df_unit"]``).

Nonlinear blocks (Section 6.4.1.1 Case 2, Note 1, Figure 6.12; placement not stated in the
thesis, ERRATA): the usual practice is used and recorded in ``LfcResult.settings``:

* GDB: ``gdb={"model": "backlash", "width": w}`` is a Simulink backlash (dead band ``w``,
  :class:`numeric.nonlinear.backlash`) on the governor output (valve position ΔX_G) before the
  turbine; ``{"model": "describing", "N1", "N2", "omega0"}`` replaces it by the linear
  describing function ``N1 + (N2/omega0) s`` in series with the governor
  (:func:`numeric.nonlinear.backlash_describing_tf`; ``omega0`` default pi).
* GRC: ``grc={"rate": r, "where": "turbine"}`` limits the rate of the generated power to
  ``[falling, rising] = [-r, r]`` (``"falling"`` may be given); ``"where": "governor"``
  (extension) limits the valve position instead (the governor output, before the GDB; below
  read "governor" for "turbine" then).  ``anti_windup`` selects:

  - ``False`` / ``"none"``: the *literal* Simulink Rate Limiter block
    (:class:`numeric.nonlinear.rate_limiter`) on the turbine output; the turbine state itself
    is not limited and keeps following the governor while the limiter output lags.
  - ``"turbine"``: the limit acts inside the turbine's first-order stage,
    ``dx_T/dt = sat((ΔX_G - x_T)/T_T, falling, rising)`` (the standard GRC model with the
    limiter inside the integrator: nothing winds up behind the limiter).  For the reheat
    turbine it acts on the high-pressure stage ``x_T``; ``ΔP_G = c x_T + (1 - c) x_R``,
    ``dx_R/dt = (x_T - x_R)/T_R``.
  - ``True`` / ``"clamp"`` (default): ``"turbine"`` plus conditional integration of the PID:
    its integrator is frozen while the limit is active and the error drives further into it.

  Measured (tests/test_nonlinear.py; Case 1 data, the thesis's PID 6.5208/8.7649/3.1385,
  GRC 0.1 p.u./min, GDB 0.06 %): ``"none"`` and ``"turbine"`` give a growing oscillation
  (|Δf| > 1 Hz after 150 s, for the nominal and the ±50 % plants); ``"clamp"`` stays bounded
  (a dip of about 0.15 Hz, the physical minimum for a 0.01 p.u. deficit made up at 0.1
  p.u./min, then a dead-band limit cycle below 1e-4 Hz).  At 0.1 p.u./s the literal limiter
  still diverges for the nominal plant, the anti-windup schemes do not.

Method (our own, as :mod:`numeric.simulate`: python-control has no batched nonlinear LFC loop):
the whole loop between the nonlinear blocks is one linear state-space model per case, inputs
``w = (nonlinear block outputs, constant 1, loads)``, its matrices generated from the block
equations of :func:`derive.models.lfc.loop_state_space` (:mod:`numeric.models.lfc`: one
generated NumPy function per structure, evaluated on the parameter arrays of the batch),
discretised *exactly* (matrix exponential
of the augmented matrix, :func:`numeric.simulate.expm`, batched over the cases) with ``w`` held
over a step.  The piecewise-linear blocks are *modes* of that model, each discretised exactly
and chosen at the start of a step (no event location):

* anti-windup GRC: linear / at the rising limit / at the falling limit (and, with the clamp,
  the same two with the PID integrator frozen);
* backlash: disengaged (output held: exact) / engaged upwards ``y = ΔX_G - w/2`` / engaged
  downwards ``y = ΔX_G + w/2`` (engaged when the output is at the contact and the valve moves
  into it); the mode matrices are computed on first use and cached.
* the literal rate limiter is evaluated per step (Simulink fixed-step semantics) and its output
  held over the step (zero-order hold: O(dt)).

The load steps are exact also between grid points (the step containing ``t_load`` is split
analytically).  Consequences (tested): without GRC/GDB, with the describing-function GDB, with
a zero-width backlash or a GRC that is never reached, the result equals the transfer-function
response (``control.forced_response`` of the load path) to rounding error for any step; with an
active backlash the error is O(dt) at each valve reversal (measured ISE changes 2.2 %, 0.63 %,
0.20 % from dt = 10 ms halving to 0.625 ms with GDB + GRC); ``settings["dt"]`` records the
step.  ``LfcResult.finite`` flags diverged cases (states non-finite or above 1e12).

The PID controllers are :class:`numeric.simulate.PID` (one per area), ideal derivative unless
``N`` (or ``PID.N``) gives the filter ``Kd N s/(s + N)``; output limits of the PID are not
supported here (InputError).  Nothing is random.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from derive import inputs
from derive.errors import InputError
from numeric.discretise import exact_step, hold_generator
from numeric.nonlinear import backlash, backlash_describing_tf, rate_limiter
from numeric.response import Response
from numeric.simulate import PID
from numeric.validate import finite, uniform_grid

__all__ = [
    "MODELS",
    "AreaParams",
    "MultiArea",
    "LfcResult",
    "nominal",
    "newengland_area",
    "NEWENGLAND_TIES",
    "TWO_AREA_T12_PRINTED",
    "TWO_AREA_T12_READ",
    "plant",
    "loop_plant",
    "load_path",
    "simulate_lfc",
]

MODELS = ("nonreheat", "reheat", "two_area", "newengland")
_MULTI = ("two_area", "newengland")
_FIELDS = ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c", "B", "H", "D")


# ------------------------------------------------------------------------------ parameters
@dataclass(frozen=True)
class AreaParams:
    """One control area (Table 6.1 nomenclature; K_G = K_T = 1 as in Case 1).

    Required ``K_P`` (Hz/p.u. MW), ``T_P``, ``T_G``, ``T_T`` (s), ``R`` (Hz/p.u. MW); optional
    ``T_R`` (s) and ``c`` (reheat turbine (6.3)), ``B`` (frequency bias, (6.5)), ``H``, ``D``
    (inertia and damping of (6.33); when both are given ``K_P = 1/D`` and ``T_P = 2H/D`` are
    derived from them and the ``K_P``/``T_P`` passed in must agree or be omitted)."""

    K_P: float | None = None
    T_P: float | None = None
    T_G: float | None = None
    T_T: float | None = None
    R: float | None = None
    T_R: float | None = None
    c: float | None = None
    B: float | None = None
    H: float | None = None
    D: float | None = None

    def __post_init__(self):
        for name in _FIELDS:
            v = getattr(self, name)
            if v is None:
                continue
            v = finite(v, name)
            if not v > 0:
                raise InputError(f"LFC parameter {name} must be positive, got {v}")
            object.__setattr__(self, name, v)
        if (self.H is None) != (self.D is None):
            raise InputError("give both H and D (model (6.33)) or neither")
        if self.H is not None:
            kp, tp = 1.0 / self.D, 2.0 * self.H / self.D
            for name, v in (("K_P", kp), ("T_P", tp)):
                given = getattr(self, name)
                if given is not None and not math.isclose(given, v, rel_tol=1e-9):
                    raise InputError(f"{name} = {given} contradicts H and D ({name} = {v:g})")
                object.__setattr__(self, name, v)
        for name in ("K_P", "T_P", "T_G", "T_T", "R"):
            if getattr(self, name) is None:
                raise InputError(f"LFC parameter {name} is required")
        if (self.T_R is None) != (self.c is None):
            raise InputError("a reheat turbine needs both T_R and c")

    @property
    def reheat(self) -> bool:
        """True when the area has a reheat turbine (T_R and c given)."""
        return self.T_R is not None

    def scaled(self, f: float) -> AreaParams:
        """Every parameter multiplied by ``f`` together (the thesis's ±50 %: f = 0.5, 1.5).
        With ``H``, ``D`` the scaled ``H``, ``D`` determine ``K_P``, ``T_P`` again.

        Parameters
        ----------
        f : float
            The factor (positive).

        Examples
        --------
        >>> a = nominal("nonreheat")
        >>> a.scaled(1.5).T_P == 1.5 * a.T_P, a.scaled(0.5).B is None
        (True, True)
        """
        f = finite(f, "scale factor")
        if not f > 0:
            raise InputError(f"scale factor must be positive, got {f}")
        kw = {n: (None if getattr(self, n) is None else getattr(self, n) * f) for n in _FIELDS}
        if self.H is not None:
            kw["K_P"] = kw["T_P"] = None
        return AreaParams(**kw)

    def replace(self, **kw) -> AreaParams:
        """A copy with some fields changed (``K_P``/``T_P`` re-derived when H or D change).

        Parameters
        ----------
        **kw : float or None
            New values of fields of :class:`AreaParams` (another name raises
            :class:`~derive.errors.InputError`).

        Examples
        --------
        >>> a = newengland_area(H=5.0, D=2.0, T_G=0.1, T_T=0.3)
        >>> b = a.replace(D=4.0)
        >>> (a.K_P, a.T_P), (b.K_P, b.T_P)
        ((0.5, 5.0), (0.25, 2.5))
        """
        bad = set(kw) - set(_FIELDS)
        if bad:
            raise InputError(f"unknown LFC parameter(s): {', '.join(sorted(bad))}")
        new = {n: getattr(self, n) for n in _FIELDS}
        new.update(kw)
        if self.H is not None and ("H" in kw or "D" in kw):
            for derived in ("K_P", "T_P"):  # re-derived from the new H, D
                if derived not in kw:
                    new[derived] = None
        return AreaParams(**new)

    def as_dict(self) -> dict:
        """The fields that are set (not ``None``), by name.

        Examples
        --------
        >>> sorted(nominal("reheat").as_dict()) == sorted(["K_P", "T_P", "T_G", "T_T", "R",
        ...                                                 "T_R", "c"])
        True
        """
        return {n: getattr(self, n) for n in _FIELDS if getattr(self, n) is not None}


@dataclass(frozen=True)
class MultiArea:
    """Interconnected areas: ``areas`` (tuple of :class:`AreaParams`) and ``ties``, a tuple of
    ``(i, j, T_ij)`` (zero-based areas, synchronising coefficient in p.u. MW/rad, (6.6))."""

    areas: tuple
    ties: tuple

    def __post_init__(self):
        areas = tuple(self.areas)
        if len(areas) < 2 or not all(isinstance(a, AreaParams) for a in areas):
            raise InputError("a multi-area system needs at least two AreaParams")
        ties = []
        for tie in self.ties:
            try:
                i, j, T = tie
            except (TypeError, ValueError):
                raise InputError("a tie line is (i, j, T_ij)") from None
            i, j = int(i), int(j)
            if not (0 <= i < len(areas) and 0 <= j < len(areas) and i != j):
                raise InputError(f"tie line ({i}, {j}) does not join two different areas")
            T = finite(T, "tie-line coefficient")
            if not T > 0:
                raise InputError(f"tie-line coefficient must be positive, got {T}")
            ties.append((i, j, T))
        object.__setattr__(self, "areas", areas)
        object.__setattr__(self, "ties", tuple(ties))
        for a in areas:
            if a.B is None:
                raise InputError("every area of a multi-area system needs its bias B")

    @property
    def T12(self) -> float:
        """The tie-line coefficient between areas 1 and 2 (0 when there is none)."""
        return sum(T for i, j, T in self.ties if {i, j} == {0, 1})

    def tie_matrix(self) -> np.ndarray:
        """Symmetric ``[n, n]`` matrix of the T_ij (zero diagonal)."""
        n = len(self.areas)
        M = np.zeros((n, n))
        for i, j, T in self.ties:
            M[i, j] += T
            M[j, i] += T
        return M

    def scaled(self, f: float, ties: bool = True) -> MultiArea:
        """Every area scaled by ``f`` (:meth:`AreaParams.scaled`); the tie-line coefficients too
        unless ``ties=False``.

        Parameters
        ----------
        f : float
            The factor (positive).
        ties : bool, optional
            Scale the tie-line coefficients too.

        Examples
        --------
        >>> two = nominal("two_area")
        >>> two.scaled(2.0).T12 == 2 * two.T12, two.scaled(2.0, ties=False).T12 == two.T12
        (True, True)
        """
        g = finite(f, "scale factor") if ties else 1.0
        return MultiArea(tuple(a.scaled(f) for a in self.areas),
                         tuple((i, j, T * g) for i, j, T in self.ties))

    def replace(self, area: int | None = None, **kw) -> MultiArea:
        """Change fields of one area (``area=i``) or of all areas (``area=None``).

        Parameters
        ----------
        area : int, optional
            The (zero-based) area to change; ``None``: every area.
        **kw : float or None
            New values of fields of :class:`AreaParams`.

        Examples
        --------
        >>> two = nominal("two_area").replace(area=1, R=3.0)
        >>> [a.R for a in two.areas] == [nominal("nonreheat").R, 3.0]
        True
        """
        areas = list(self.areas)
        idx = range(len(areas)) if area is None else [int(area)]
        for i in idx:
            areas[i] = areas[i].replace(**kw)
        return MultiArea(tuple(areas), self.ties)


def newengland_area(H, D, T_G, T_T, R=None, B=None) -> AreaParams:
    """An area of (6.33): ``G_P = 1/(2 H s + D)``; ``B = D + 1/R`` unless given; ``R`` defaults
    to Case 4's 0.05.

    Parameters
    ----------
    H, D : float
        Inertia constant and damping of (6.33).
    T_G, T_T : float
        Governor and turbine time constants (s).
    R : float, optional
        Droop (default Case 4's).
    B : float, optional
        Frequency bias (default ``D + 1/R``).

    Examples
    --------
    >>> a = newengland_area(H=5.0, D=2.0, T_G=0.1, T_T=0.3, R=0.25)
    >>> a.K_P, a.T_P, a.B                          # 1/D, 2H/D, D + 1/R
    (0.5, 5.0, 6.0)
    """
    if R is None:
        R = float(inputs.values("lfc_case_4")["R"])
    D = finite(D, "D")
    R = finite(R, "R")
    return AreaParams(T_G=T_G, T_T=T_T, R=R, H=H, D=D, B=D + 1.0 / R if B is None else B)


# The New England tie-line coefficients are not printed in the thesis (nor Table 6.7); these are
# an assumption of ours (documented in nominal()): area 1-2, 2-3, and the equivalent 1-3 line.
NEWENGLAND_TIES = ((0, 1, 0.2), (1, 2, 0.2), (0, 2, 0.2))


#: Note 2's two-area tie value as printed (``nominal("two_area")`` keeps it).
TWO_AREA_T12_PRINTED = 0.545
#: The same value read as the coefficient ``2 pi T12`` of (6.6): our reading, with which the
#: thesis's PID on both ACEs is stable (see :func:`nominal`); the Case 3 studies use it.
TWO_AREA_T12_READ = TWO_AREA_T12_PRINTED / (2.0 * math.pi)


def nominal(model: str):
    """The thesis's nominal parameters.

    * ``"nonreheat"``: Case 1 (6.4.1.1): K_P = 120, T_P = 20, T_T = 0.3, T_G = 0.08, R = 2.4.
    * ``"reheat"``: the same with T_R = 4.2, c = 0.35 (centres of Case 2's intervals (6.4.1.2)).
    * ``"two_area"``: two identical non-reheat areas of Case 1 with B = 0.425 and T12 = 0.545
      (Note 2; ERRATA: Case 3's "T = 4.2, B = 0.35" are the reheat T_R and c).  Measured
      (tests/test_lfc_models.py): with (6.6)'s ``2 pi T12`` and T12 = 0.545 the loop of the
      thesis's PID on both ACEs is unstable (poles at +0.56 +- 20j); read as 2 pi T12 = 0.545
      (T12 = 0.0867) it is stable.  The printed value is kept here; pass another MultiArea.
    * ``"newengland"``: Table 6.7 (G3, G7, G9: H, D, T_G, T_T), R = 0.05, B_i = D_i + 1/R
      (Case 4).  The tie-line coefficients are NOT given by the thesis: ``NEWENGLAND_TIES``
      (T = 0.2 p.u./rad on the lines 1-2, 2-3 and the equivalent 1-3 line) is our assumption.

    Parameters
    ----------
    model : {"nonreheat", "reheat", "two_area", "newengland"}
        The model (module docstring).

    Returns
    -------
    AreaParams or MultiArea

    Examples
    --------
    >>> nominal("reheat").reheat, len(nominal("newengland").areas)
    (True, 3)
    """
    model = _model(model)
    case1 = AreaParams(**_floats("lfc_case_1"))
    if model == "nonreheat":
        return case1
    if model == "reheat":
        return case1.replace(**_floats("lfc_reheat_centre"))
    if model == "two_area":
        a = case1.replace(B=0.425)
        return MultiArea((a, a), ((0, 1, TWO_AREA_T12_PRINTED),))
    table_6_7 = [[float(v) for v in row] for row in inputs.values("table_6_7").values()]
    return MultiArea(tuple(newengland_area(*row) for row in table_6_7), NEWENGLAND_TIES)


def _floats(name: str) -> dict[str, float]:
    """A thesis input table of :mod:`derive.inputs` as floats."""
    return {k: float(v) for k, v in inputs.values(name).items()}


def _model(model) -> str:
    if model not in MODELS:
        raise InputError(f"unknown LFC model {model!r}; choose one of {', '.join(MODELS)}")
    return model


# ---------------------------------------------------------------------------------- plants
def _blocks(model: str, a: AreaParams, gdb=None):
    """(num, den) of governor, turbine and power system of one area (highest power first)."""
    if not isinstance(a, AreaParams):
        raise InputError("LFC parameters must be AreaParams")
    gov_num = np.array([1.0])
    if gdb is not None and gdb.get("model") == "describing":
        gov_num, _ = backlash_describing_tf(gdb.get("N1", 0.8), gdb.get("N2", -0.2),
                                            gdb.get("omega0", math.pi))
    gov = (gov_num, np.array([a.T_G, 1.0]))
    if model == "reheat" and not a.reheat:
        raise InputError("the reheat model needs T_R and c")
    if a.reheat and model != "nonreheat":
        tur = (np.array([a.c * a.T_R, 1.0]), np.polymul([a.T_R, 1.0], [a.T_T, 1.0]))
    else:
        tur = (np.array([1.0]), np.array([a.T_T, 1.0]))
    if model == "newengland":
        if a.H is None:
            raise InputError("the New England model (6.33) needs H and D")
        pw = (np.array([1.0]), np.array([2.0 * a.H, a.D]))
    else:
        pw = (np.array([a.K_P]), np.array([a.T_P, 1.0]))
    return gov, tur, pw


def _areas_of(model, params):
    model = _model(model)
    if isinstance(params, MultiArea):
        return model, list(params.areas), True
    if isinstance(params, AreaParams):
        return model, [params], False
    raise InputError("LFC parameters must be AreaParams or MultiArea")


def _open(model, a, gdb=None):
    gov, tur, pw = _blocks(model, a, gdb)
    num = np.polymul(np.polymul(gov[0], tur[0]), pw[0])
    den = np.polymul(np.polymul(gov[1], tur[1]), pw[1])
    return num, den


def plant(model: str, params, gdb=None):
    """``G_G G_T G_P`` (droop not closed) as ``(num, den)``, highest power first.  For a
    :class:`MultiArea` a list with one pair per (isolated) area.  ``gdb`` with
    ``model="describing"`` puts the describing function in the governor.

    Parameters
    ----------
    model : {"nonreheat", "reheat", "two_area", "newengland"}
        The model (module docstring).
    params : AreaParams or MultiArea
        The parameters.
    gdb : dict, optional
        The governor dead band (module docstring); only ``{"model": "describing", ...}``
        changes the transfer function.

    Examples
    --------
    >>> num, den = plant("nonreheat", nominal("nonreheat"))
    >>> bool(num[0] == nominal("nonreheat").K_P), float(den[-1])      # G(0) = K_P
    (True, 1.0)
    """
    model, areas, multi = _areas_of(model, params)
    out = [_open(model, a, gdb) for a in areas]
    return out if multi else out[0]


def loop_plant(model: str, params, *, bias: bool = False, gdb=None):
    """The plant the PID sees, droop closed: ``G = G_G G_T G_P/(1 + G_G G_T G_P/R)`` (6.1),
    in the form ``(R num, R den + num)`` of (6.2), (6.4), (6.33); ``bias=True`` multiplies by
    the area's ``B`` ((6.7)).  A list per area for a :class:`MultiArea`.

    Parameters
    ----------
    model : {"nonreheat", "reheat", "two_area", "newengland"}
        The model (module docstring).
    params : AreaParams or MultiArea
        The parameters.
    bias : bool, optional
        Multiply by the area's ``B`` (keyword only; needs ``B``).
    gdb : dict, optional
        The governor dead band (module docstring); only ``{"model": "describing", ...}``
        changes the transfer function.

    Examples
    --------
    The static gain is ``K_P R/(R + K_P)``:

    >>> a = nominal("nonreheat")
    >>> num, den = loop_plant("nonreheat", a)
    >>> bool(np.isclose(num[-1] / den[-1], a.K_P * a.R / (a.R + a.K_P)))
    True
    """
    model, areas, multi = _areas_of(model, params)
    out = []
    for a in areas:
        num, den = _open(model, a, gdb)
        lnum = a.R * num
        lden = np.polyadd(a.R * den, num)
        if bias:
            if a.B is None:
                raise InputError("bias=True needs the area's B")
            lnum = a.B * lnum
        out.append((lnum, lden))
    return out if multi else out[0]


def load_path(model: str, params: AreaParams, pid: PID, gdb=None):
    """Single-area load path ``Δf/ΔP_d = -G_P/(1 + G_G G_T G_P (1/R + C))`` as (num, den)
    (ideal or filtered PID; ERRATA Chapter 6 simulation convention).

    Parameters
    ----------
    model : {"nonreheat", "reheat"}
        A single-area model.
    params : AreaParams
        The area.
    pid : numeric.simulate.PID
        The controller (``pid.N``: the derivative filter, else ideal).
    gdb : dict, optional
        The governor dead band (module docstring); only ``{"model": "describing", ...}``
        changes the transfer function.

    Examples
    --------
    With an integral term the load path has a zero at ``s = 0`` (no steady-state error):

    >>> from numeric.simulate import PID
    >>> num, den = load_path("nonreheat", nominal("nonreheat"), PID(1.0, 0.5, 0.2))
    >>> bool(num[-1] == 0), len(den)
    (True, 5)
    """
    model, areas, multi = _areas_of(model, params)
    if multi:
        raise InputError("load_path is defined for one area")
    gov, tur, pw = _blocks(model, areas[0], gdb)
    a = areas[0]
    # C = cn/cd
    if pid.N is None or pid.Kd == 0.0:
        cn, cd = np.array([pid.Kd, pid.Kp, pid.Ki]), np.array([1.0, 0.0])
    else:
        N = pid.N
        cn = np.polyadd(np.polymul([pid.Kp, pid.Ki], [1.0, N]), [pid.Kd * N, 0.0, 0.0])
        cd = np.array([1.0, N, 0.0])
    gn = np.polymul(np.polymul(gov[0], tur[0]), pw[0])
    gd = np.polymul(np.polymul(gov[1], tur[1]), pw[1])
    # (1/R + C) = (cd + R cn)/(R cd)
    fn, fd = np.polyadd(cd, a.R * cn), a.R * cd
    num = -np.polymul(np.polymul(pw[0], np.polymul(gov[1], tur[1])), fd)
    den = np.polyadd(np.polymul(gd, fd), np.polymul(gn, fn))
    return _trim(num), _trim(den)


def _trim(p):
    p = np.atleast_1d(np.asarray(p, float))
    nz = np.flatnonzero(np.abs(p) > 0)
    return p[nz[0]:] if nz.size else np.zeros(1)


# ------------------------------------------------------------------------------- simulation
@dataclass
class LfcResult(Response):
    """``t`` [nt]; ``df`` (frequency deviation), ``ace`` (area control error; single area:
    ``Δf``) and ``u`` (controller outputs) ``[B, areas, nt]``; ``ptie`` (net tie-line power
    deviation of each area) ``[B, areas, nt]`` or None for one area; ``settings`` records the
    model, placement of the nonlinear blocks, anti-windup scheme, step, units; ``finite``
    [B] is False for a case whose states overflowed (diverged).  A
    :class:`numeric.response.Response`: diverged = ``~finite``, at the first sample of a signal
    that is not finite or reaches 1e12 (the states' bound)."""

    t: np.ndarray
    df: np.ndarray
    ptie: np.ndarray | None
    ace: np.ndarray
    u: np.ndarray
    settings: dict = field(default_factory=dict)
    finite: np.ndarray | None = None

    SIGNALS = ("df", "ptie", "ace", "u")
    OUTPUTS = ("df", "ptie")
    INPUTS = ("u",)

    def _divergence_index(self):
        return self._first_bad(1e12)

    def _diverged_flags(self):
        if self.finite is None:
            return self._divergence_index() >= 0
        return ~np.asarray(self.finite, dtype=bool)


def _as_cases(params, model):
    if isinstance(params, (AreaParams, MultiArea)):
        return [params]
    if isinstance(params, tuple) and len(params) == 2 and isinstance(params[0], tuple):
        return [MultiArea(params[0], ((0, 1, params[1]),))]
    if isinstance(params, (list, tuple)) and params:
        return [p if isinstance(p, (AreaParams, MultiArea)) else _as_cases(p, model)[0]
                for p in params]
    raise InputError("params must be AreaParams, MultiArea or a non-empty list of them")


def _as_controllers(controllers):
    """Controllers per case: PID (all cases, all areas), tuple of PIDs (per area, all cases),
    list over cases of either."""
    if isinstance(controllers, PID):
        return [controllers]
    if isinstance(controllers, tuple) and all(isinstance(c, PID) for c in controllers):
        return [controllers]
    if isinstance(controllers, list) and controllers:
        for c in controllers:
            if not (isinstance(c, PID) or (isinstance(c, tuple) and c
                                           and all(isinstance(p, PID) for p in c))):
                raise InputError("controllers must be PID objects (or tuples of PIDs per area)")
        return list(controllers)
    raise InputError("controllers must be a PID, a tuple of PIDs per area or a list of them")


def _check_grc(grc):
    if grc is None:
        return None
    if not isinstance(grc, dict):
        raise InputError("grc must be a dict like {'rate': 0.1/60, 'where': 'turbine'} or None")
    where = grc.get("where", "turbine")
    if where not in ("turbine", "governor"):
        raise InputError(f"grc 'where' must be 'turbine' or 'governor', got {where!r}")
    rate = finite(grc.get("rate", 0.1 / 60), "GRC rate")
    if not rate > 0:
        raise InputError(f"GRC rate must be positive, got {rate}")
    falling = finite(grc.get("falling", -rate), "GRC falling rate")
    if not falling < 0:
        raise InputError(f"GRC falling rate must be negative, got {falling}")
    return {"rate": rate, "falling": falling, "where": where}


def _check_gdb(gdb):
    if gdb is None:
        return None
    if not isinstance(gdb, dict):
        raise InputError("gdb must be a dict like {'model': 'backlash', 'width': 0.0006} or None")
    kind = gdb.get("model", "backlash")
    if kind == "backlash":
        w = finite(gdb.get("width", 0.0006), "GDB width")
        if w < 0:
            raise InputError(f"GDB width must be non-negative, got {w}")
        return {"model": kind, "width": w}
    if kind == "describing":
        out = {"model": kind, "N1": finite(gdb.get("N1", 0.8), "N1"),
               "N2": finite(gdb.get("N2", -0.2), "N2"),
               "omega0": finite(gdb.get("omega0", math.pi), "omega0")}
        if not out["omega0"] > 0:
            raise InputError("GDB omega0 must be positive")
        return out
    raise InputError(f"gdb model must be 'backlash' or 'describing', got {kind!r}")


_GRC_MODELS = {
    "none": "literal Simulink Rate Limiter on the turbine output; turbine state unlimited",
    "turbine": "rate limit inside the turbine's first stage (limited integrator)",
    "clamp": "rate limit inside the turbine's first stage (limited integrator) and the PID "
             "integrator frozen while the limit is active and the error drives further "
             "(conditional integration)",
}
_ANTI_WINDUP = {True: "clamp", False: "none", "clamp": "clamp", "turbine": "turbine",
                "none": "none"}


def _check_anti_windup(aw) -> str:
    """``True``/"clamp" (limited turbine integrator + PID integrator clamp), "turbine" (limited
    turbine integrator only), ``False``/"none" (literal rate limiter)."""
    try:
        return _ANTI_WINDUP[aw]
    except (KeyError, TypeError):
        raise InputError("anti_windup must be True, False, 'clamp', 'turbine' or 'none'") from None


def _loads(load, t_load, n_areas):
    """Per-area (amplitude, time): a scalar load hits area 1 only; a sequence gives each area."""
    amp = np.atleast_1d(np.asarray(load, float))
    if amp.ndim != 1 or not np.all(np.isfinite(amp)):
        raise InputError("load must be a finite number or one number per area")
    if amp.size == 1:
        amp = np.concatenate([amp, np.zeros(n_areas - 1)])
    if amp.size != n_areas:
        raise InputError(f"load needs {n_areas} values (one per area), got {amp.size}")
    tl = np.atleast_1d(np.asarray(t_load, float))
    if tl.size == 1:
        tl = np.full(n_areas, tl[0])
    if tl.size != n_areas or not np.all(np.isfinite(tl)):
        raise InputError(f"t_load needs 1 or {n_areas} finite values")
    return amp, tl


class _Structure:
    """State and input layout shared by the whole batch."""

    def __init__(self, n_areas, reheat, filt, multi, grc, gdb, anti_windup):
        self.n_areas = n_areas
        self.multi = multi
        self.st = []  # per area dict of state indices
        k = 0
        for i in range(n_areas):
            d = {"g": k, "t": k + 1}
            k += 2
            if reheat[i]:
                d["r"] = k
                k += 1
            d["f"] = k
            k += 1
            if multi:
                d["p"] = k
                k += 1
            d["z"] = k
            k += 1
            if filt[i]:
                d["d"] = k
                k += 1
            self.st.append(d)
        self.n = k
        #: per area the state names in index order (derive.models.lfc.loop_state_space)
        self.area_states = tuple(tuple(sorted(d, key=d.get)) for d in self.st)
        # nonlinear blocks in evaluation order: literal rate limiters (input: turbine states),
        # backlashes (input: governor state), limited turbine integrators (input: backlash out)
        self.blocks = []  # (area, kind)
        if grc is not None and anti_windup == "none":
            self.blocks += [(i, "grc_rl") for i in range(n_areas)]
        self.backlash = gdb is not None and gdb["model"] == "backlash"
        if self.backlash:
            self.blocks += [(i, "backlash") for i in range(n_areas)]
        if grc is not None and anti_windup != "none":
            self.blocks += [(i, "grc_aw") for i in range(n_areas)]
        self.nq = len(self.blocks)
        self.one = self.nq
        self.load0 = self.nq + 1
        self.nw = self.nq + 1 + n_areas
        self.bidx = {blk: j for j, blk in enumerate(self.blocks)}
        self.aw = any(kind == "grc_aw" for _i, kind in self.blocks)
        self.clamp = anti_windup == "clamp" and self.aw
        # modes of one area: backlash b (0 disengaged: output held, 1 engaged upwards, 2 engaged
        # downwards) x GRC g (0 linear, 1 rising limit, 2 falling limit; with the integrator
        # clamp 3 rising + PID integrator frozen, 4 falling + frozen); m = b ng + g
        self.nb = 3 if self.backlash else 1
        self.ng = (5 if self.clamp else 3) if self.aw else 1
        self.base = self.nb * self.ng
        self.modal = self.base > 1

    def digits(self, mode_id: int) -> list[tuple[int, int]]:
        """Per area ``(b, g)`` of a mode number."""
        out = []
        for _ in range(self.n_areas):
            m = mode_id % self.base
            mode_id //= self.base
            out.append((m // self.ng, m % self.ng))
        return out


def _assemble(S: _Structure, cases, pid_rows, grc, gdb):
    """Matrices of the batch, generated from :func:`derive.models.lfc.loop_state_space`
    (:mod:`numeric.models.lfc`, one call on the parameter arrays): the base (all modes 0)
    ``A [B, n, n]``, ``Bw [B, n, nw]``, the per-area rows a mode changes (``rows``: turbine row
    ``t``, integrator row ``z``, the limited row ``lim``, the turbine derivative with the
    backlash engaged upwards/downwards ``[B, n + nw]``), the block input rows ``Q`` and the
    governor-output rate rows ``Qdot`` (backlash direction) ``[B, nq, n + nw]``, and the output
    rows ``[B, areas, n + nw]`` (with the error rows ``e`` for the integrator clamp)."""
    from numeric.models import lfc as mlfc

    areas = [c.areas if isinstance(c, MultiArea) else (c,) for c in cases]
    ties = [c.tie_matrix() if isinstance(c, MultiArea) else np.zeros((1, 1)) for c in cases]
    values = mlfc.loop_values(areas, pid_rows, ties, gdb)
    gov_lim = grc is not None and grc["where"] == "governor"
    M = mlfc.loop_matrices(S.area_states, tuple(S.blocks), S.multi,
                           gdb is not None and gdb["model"] == "describing", gov_lim, values)
    Q = M["Q"]
    # the evaluation order of the blocks: block j may use outputs of blocks < j only
    for j in range(S.nq):
        if np.any(Q[:, j, S.n + j:S.n + S.nq] != 0.0):
            raise AssertionError("nonlinear block depends on itself or a later block")
    rows = [{"t": st["t"], "z": st["z"], "one": S.one, "lim": st["g"] if gov_lim else st["t"],
             "up": M["up"][:, i], "down": M["down"][:, i]} for i, st in enumerate(S.st)]
    O = {k: M[k] for k in ("df", "ptie", "ace", "u", "e")}
    return (M["A"], M["Bw"], rows), Q, M["Qd"], O


def _mode_matrices(base, digits, grc):
    """``(A, Bw)`` ``[B, ...]`` of one mode (per area ``(b, g)``, see :class:`_Structure`)."""
    A0, Bw0, rows = base
    n = A0.shape[1]
    A, Bw = A0.copy(), Bw0.copy()
    for info, (b, g) in zip(rows, digits, strict=True):
        if b:  # backlash engaged: the turbine is driven by the valve position -+ w/2
            expr = info["up"] if b == 1 else info["down"]
            A[:, info["t"]] = expr[:, :n]
            Bw[:, info["t"]] = expr[:, n:]
        if g:  # the limited stage (turbine or governor) moves at the limit rate
            row = info["lim"]
            A[:, row] = 0.0
            Bw[:, row] = 0.0
            Bw[:, row, info["one"]] = grc["rate"] if g in (1, 3) else grc["falling"]
            if g in (3, 4):
                A[:, info["z"]] = 0.0
                Bw[:, info["z"]] = 0.0
    return A, Bw


def simulate_lfc(model: str, params, controllers, t, *, load=0.01, t_load=1.0, grc=None,
                 gdb=None, anti_windup: bool | str = True,
                 N: float | None = None) -> LfcResult:
    """Simulate the LFC loop of ``model`` for a batch of cases (see the module docstring).

    ``params``: :class:`AreaParams` / :class:`MultiArea` or a list (the batch); ``controllers``:
    a :class:`numeric.simulate.PID`, a tuple of PIDs (one per area) or a list over the batch;
    both broadcast 1 -> B.  ``t``: uniform grid from 0.  ``load``: step amplitude (p.u. MW)
    at ``t_load``; a scalar hits area 1 only, a sequence gives one amplitude per area (and
    ``t_load`` one time per area, e.g. Case 3: ``load=(0.01, 0.01), t_load=(1, 15)``).
    ``grc``/``gdb``/``anti_windup`` (True = "clamp", "turbine", False = "none"): the nonlinear
    blocks (module docstring).  ``N``: derivative filter for the PIDs that have none (None:
    ideal derivative).

    Parameters
    ----------
    model : {"nonreheat", "reheat", "two_area", "newengland"}
        The model (module docstring).
    params : AreaParams, MultiArea or list of them
        The case(s).
    controllers : PID, tuple of PID or list of them
        One PID per area; a list over the batch.
    t : array_like
        Uniform time grid from 0 (s).
    load : float or sequence of float, optional
        The load step(s) (p.u. MW); keyword only, as every parameter below.
    t_load : float or sequence of float, optional
        When the load steps (s).
    grc : dict, optional
        The generation rate constraint (module docstring).
    gdb : dict, optional
        The governor dead band (module docstring).
    anti_windup : bool or str, optional
        ``True``/``"clamp"``, ``"turbine"`` or ``False``/``"none"``.
    N : float, optional
        Derivative filter for the PIDs that have none.

    Returns
    -------
    LfcResult

    Examples
    --------
    The final value of a load step under a PI(D) is zero (the integral action), as the load
    path's zero at ``s = 0`` says:

    >>> from numeric.simulate import PID
    >>> t = np.linspace(0.0, 60.0, 601)
    >>> r = simulate_lfc("nonreheat", nominal("nonreheat"), PID(1.0, 0.5, 0.2), t)
    >>> r.df.shape, bool(r.df.min() < -1e-3), bool(abs(r.df[0, 0, -1]) < 1e-4)
    ((1, 1, 601), True, True)
    """
    model = _model(model)
    t, dt = uniform_grid(t)
    cases = _as_cases(params, model)
    ctrls = _as_controllers(controllers)
    Bn = max(len(cases), len(ctrls))
    if len(cases) not in (1, Bn) or len(ctrls) not in (1, Bn):
        raise InputError(f"params ({len(cases)}) and controllers ({len(ctrls)}) do not broadcast")
    cases = cases * Bn if len(cases) == 1 else cases
    ctrls = ctrls * Bn if len(ctrls) == 1 else ctrls
    multi = model in _MULTI
    for c in cases:
        if multi != isinstance(c, MultiArea):
            raise InputError(f"model {model!r} needs {'MultiArea' if multi else 'AreaParams'}"
                             " parameters")
        if model == "newengland" and any(a.H is None for a in c.areas):
            raise InputError("the New England model (6.33) needs H and D in every area")
        if model == "reheat" and not c.reheat:
            raise InputError("the reheat model needs T_R and c")
    n_areas = len(cases[0].areas) if multi else 1
    if any((len(c.areas) if multi else 1) != n_areas for c in cases):
        raise InputError("all cases of a batch need the same number of areas")
    reheat = [model == "reheat" or (multi and cases[0].areas[i].reheat)
              for i in range(n_areas)]
    if multi and any(c.areas[i].reheat != reheat[i] for c in cases for i in range(n_areas)):
        raise InputError("all cases of a batch need the same turbine types")
    # controllers per case and area (derivative filter N)
    pid_rows = []
    for c in ctrls:
        row = list(c) if isinstance(c, tuple) else [c] * n_areas
        if len(row) != n_areas:
            raise InputError(f"need one PID per area ({n_areas}), got {len(row)}")
        fixed = []
        for p in row:
            if p.saturated:
                raise InputError("PID output limits are not supported by simulate_lfc")
            if p.N is None and N is not None:
                p = dataclasses.replace(p, N=finite(N, "N"))
            fixed.append(p)
        pid_rows.append(fixed)
    filt = [any(r[i].N is not None and r[i].Kd != 0.0 for r in pid_rows) for i in range(n_areas)]
    grc = _check_grc(grc)
    gdb = _check_gdb(gdb)
    amp, tl = _loads(load, t_load, n_areas)
    aw = _check_anti_windup(anti_windup)
    S = _Structure(n_areas, reheat, filt, multi, grc, gdb, aw)
    n, nw = S.n, S.nw
    W_ = n + nw
    base, Qz, Qdz, outs = _assemble(S, cases, pid_rows, grc, gdb)

    def generator(mode_id: int) -> np.ndarray:
        """``[B, W, W]`` generator of the augmented ``[x, w]`` (w held) in one mode."""
        return hold_generator(*_mode_matrices(base, S.digits(mode_id), grc))

    cache: dict = {}

    def step_matrix(mode_id: int) -> np.ndarray:
        """Exact ZOH step ``[B, n, n + nw]`` of one mode (computed on first use)."""
        M = cache.get(mode_id)
        if M is None:
            M = cache[mode_id] = np.ascontiguousarray(exact_step(generator(mode_id), dt, n))
        return M

    # loads: value at grid points (right limits); the step containing t_load is split
    nt = t.size
    split = {}  # step k -> list of (area, tau = t[k+1] - t_load)
    for i in range(n_areas):
        if amp[i] == 0.0:
            continue
        k = int(np.searchsorted(t, tl[i], side="left")) - 1  # t[k] < tl <= t[k+1]
        if 0 <= k < nt - 1 and t[k] < tl[i] < t[k + 1] - 1e-12 * dt:
            split.setdefault(k, []).append((i, t[k + 1] - tl[i]))
    Ez = outs["e"]  # [B, areas, n + nw]
    # stages: blocks of one kind for all areas at once, in the order of S.blocks
    stages = []
    for kind in ("grc_rl", "backlash", "grc_aw"):
        js = [j for j, (_i, kd) in enumerate(S.blocks) if kd == kind]
        if not js:
            continue
        sl = slice(n + js[0], n + js[-1] + 1)
        if kind == "backlash":
            blk = backlash(gdb["width"]).reset(np.zeros((Bn, len(js))))
        elif kind == "grc_rl":
            blk = rate_limiter(grc["rate"], grc["falling"]).reset(np.zeros((Bn, len(js))))
        else:
            blk = None
        stages.append((kind, sl, np.ascontiguousarray(Qz[:, js]),
                       np.ascontiguousarray(Qdz[:, js]), blk))
    load_on = (t[:, None] >= tl[None, :] - 1e-12 * dt) * amp[None, :]  # [nt, areas]
    Z = np.empty((nt, Bn, W_))
    z = np.zeros((Bn, W_))
    z[:, n + S.one] = 1.0
    bmode = np.zeros((Bn, n_areas), dtype=int)
    gmode = np.zeros((Bn, n_areas), dtype=int)
    pw = S.base ** np.arange(n_areas)
    lo = n + S.load0
    rise, fall = (grc["rate"], grc["falling"]) if grc is not None else (0.0, 0.0)
    h = 0.5 * gdb["width"] if S.backlash else 0.0
    M0 = step_matrix(0)
    with warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        for k in range(nt):
            z[:, lo:] = load_on[k]
            for kind, sl, Qs, Qds, blk in stages:
                q = np.matmul(Qs, z[:, :, None])[:, :, 0]  # [B, areas]
                if kind == "grc_aw":
                    m = (q > rise) * 1 + (q < fall) * 2
                    if S.clamp:  # freeze the PID integrator when the error drives further
                        e = np.matmul(Ez, z[:, :, None])[:, :, 0]
                        m = m + 2 * (((m == 1) & (e > 0)) | ((m == 2) & (e < 0)))
                    gmode = m
                    z[:, sl] = np.clip(q, fall, rise)
                elif kind == "backlash":
                    y = blk._advance(q, dt)
                    z[:, sl] = y
                    qd = np.matmul(Qds, z[:, :, None])[:, :, 0]
                    # engaged for the coming step: at the contact and moving into it
                    bmode = ((y == q - h) & (qd > 0)) * 1 + ((y == q + h) & (qd < 0)) * 2
                else:
                    z[:, sl] = blk._advance(q, dt)
            Z[k] = z
            if k == nt - 1:
                break
            if S.modal:
                ids = (bmode * S.ng + gmode) @ pw
                uniq = np.unique(ids)
                if uniq.size == 1:
                    Mk = step_matrix(int(uniq[0]))
                else:
                    Mk = np.empty_like(M0)
                    for mid in uniq:
                        sel = ids == mid
                        Mk[sel] = step_matrix(int(mid))[sel]
            else:
                ids = None
                Mk = M0
            if k in split:  # the load switches on inside this step: held value is "before"
                zk = z.copy()
                for i, _tau in split[k]:
                    zk[:, lo + i] = 0.0
                x = np.matmul(Mk, zk[:, :, None])[:, :, 0]
                for i, tau in split[k]:
                    for mid in (np.unique(ids) if ids is not None else [0]):
                        sel = slice(None) if ids is None else ids == mid
                        gam = exact_step(generator(int(mid)), tau, n)[:, :, n + S.load0 + i]
                        x[sel] += gam[sel] * amp[i]
            else:
                x = np.matmul(Mk, z[:, :, None])[:, :, 0]
            z[:, :n] = x
        rec = {}
        for key in ("df", "ptie", "ace", "u"):
            rec[key] = np.einsum("ban,kbn->bak", outs[key], Z)  # outs: [B, areas, n + nw]
        X = Z[:, :, :n]
        fin = np.all(np.isfinite(X), axis=(0, 2)) & (np.nanmax(np.abs(X), axis=(0, 2)) < 1e12)
    settings = {
        "model": model,
        "method": ("exact ZOH discretisation of the linear loop between the nonlinear blocks; "
                   "anti-windup GRC and backlash as exactly discretised modes chosen per step; "
                   "literal rate limiter per step with its output held"),
        "dt": dt,
        "load": amp.tolist(),
        "t_load": tl.tolist(),
        "df_unit": "p.u." if model == "newengland" else "Hz",
        "derivative_filter_N": [[p.N for p in r] for r in pid_rows],
        "grc": None if grc is None else {
            **grc, "placement": ("turbine output (generated power)" if grc["where"] == "turbine"
                                 else "governor output (valve position), before the GDB"),
            "model": _GRC_MODELS[aw]},
        "gdb": None if gdb is None else {
            **gdb, "placement": "governor output (valve position) before the turbine"
            if gdb["model"] == "backlash" else "describing function in series with the governor"},
        "anti_windup": aw,
        "ties": [list(tie) for tie in cases[0].ties] if multi else None,
    }
    return LfcResult(t=t, df=rec["df"], ptie=rec["ptie"] if multi else None, ace=rec["ace"],
                     u=rec["u"], settings=settings, finite=fin)
