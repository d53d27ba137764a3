"""LFC matrices (Chapter 6) as generated code: the loop of :func:`numeric.lfc.simulate_lfc` and
the open plant of :func:`numeric.adaptive.lfc_state_space`, from the block equations of
:mod:`derive.models.lfc` (:func:`~derive.models.lfc.loop_state_space`,
:func:`~derive.models.lfc.plant_state_space`) through :func:`derive.codegen.generate_cached`.

Each structure (areas, turbine kinds, derivative filters, nonlinear blocks) is one generated
NumPy function of the parameters, evaluated once on arrays over the batch (``[B]`` per
parameter -> ``[B, rows, cols]`` per matrix).  Once generated, a structure's module is loaded
from its manifest without importing SymPy (:func:`derive.codegen.generate_cached`).

- :func:`loop_matrices` ``(area_states, blocks, multi, describing, grc_governor, values)`` ->
  ``{"A", "Bw", "Q", "Qd", "df", "ptie", "ace", "u", "e", "up", "down"}`` arrays ``[B, ...]``.
- :func:`loop_values` ``(areas, pids, ties, gdb)`` -> the argument arrays of one batch.
- :func:`plant_matrices` ``(reheat, values)`` -> ``{"A", "B", "E", "C"}`` and the state and
  output names.
"""

from __future__ import annotations

import functools

import numpy as np

from derive import codegen

__all__ = ["loop_matrices", "loop_values", "plant_matrices", "plant_values"]

#: One common-subexpression pass in the loop's generated code (fewer operations).  Neither
#: choice reproduces the former hand assembly's operation order in every entry (measured: runs
#: agree to about 1e-15 relative either way); the plant is generated without it (bit-identical).
CSE_LOOP = True
#: derive.models.lfc.AREA_PARAMS (kept here so that loading generated code needs no SymPy;
#: tests/test_lfc_models.py checks they agree)
_AREA = ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c", "B")


@functools.cache
def _loop_fn(area_states: tuple, blocks: tuple, multi: bool, describing: bool,
             grc_governor: bool):
    key = {"area_states": [list(a) for a in area_states], "blocks": [list(b) for b in blocks],
           "multi": multi, "describing": describing, "grc_governor": grc_governor}

    def build():
        from derive.models import lfc as dlfc

        r = dlfc.loop_state_space(area_states, blocks, multi, describing, grc_governor)
        doc = ("LFC loop between its nonlinear blocks (derive.models.lfc.loop_state_space): "
               f"areas {[list(a) for a in area_states]}, blocks {[list(b) for b in blocks]}, "
               f"multi={multi}, describing={describing}, grc_governor={grc_governor}.")
        exprs = {k: m for k, m in r.M.items() if 0 not in m.shape}
        empty = {k: list(m.shape) for k, m in r.M.items() if 0 in m.shape}
        return exprs, r.params, doc, {"args": [p.name for p in r.params], "empty": empty}

    fn, meta = codegen.generate_cached("lfc_loop", key, build, cse=CSE_LOOP)
    return fn, tuple(meta["args"]), meta["empty"]


def loop_values(areas, pids, ties, gdb) -> dict[str, np.ndarray]:
    """Argument arrays ``[B]`` of :func:`loop_matrices` for a batch: ``areas[b][i]`` an
    :class:`numeric.lfc.AreaParams`, ``pids[b][i]`` a :class:`numeric.simulate.PID`,
    ``ties[b]`` the symmetric ``[areas, areas]`` matrix of T_ij, ``gdb`` the checked GDB dict
    or None.  Unused parameters (no reheat, no bias) are 0; a PID without a derivative filter
    (or with ``Kd = 0``) gets ``F = 0`` (ideal derivative) and ``N = 0``.

    Parameters
    ----------
    areas : sequence of sequence of AreaParams
        Per case, per area.
    pids : sequence of sequence of PID
        Per case, per area.
    ties : sequence of ndarray
        Per case, the ``[areas, areas]`` matrix of the T_ij.
    gdb : dict or None
        The checked GDB (keys ``N1 N2 omega0 width``; missing ones are 0).

    Examples
    --------
    >>> from numeric.lfc import nominal
    >>> from numeric.simulate import PID
    >>> a = nominal("nonreheat")
    >>> v = loop_values([[a], [a.scaled(2.0)]], [[PID(1.0, 0.5, 0.2)]] * 2,
    ...                 [np.zeros((1, 1))] * 2, None)
    >>> v["T_P1"].tolist() == [a.T_P, 2 * a.T_P], v["F1"].tolist(), v["gdb_width"].tolist()
    (True, [0.0, 0.0], [0.0, 0.0])
    """
    n_areas = len(areas[0])
    vals: dict[str, list] = {}
    for b, row in enumerate(areas):
        for i, a in enumerate(row):
            for nm in _AREA:
                v = getattr(a, nm)
                vals.setdefault(f"{nm}{i + 1}", []).append(0.0 if v is None else v)
            p = pids[b][i]
            filt = p.N is not None and p.Kd != 0.0
            for nm, v in (("Kp", p.Kp), ("Ki", p.Ki), ("Kd", p.Kd),
                          ("N", p.N if filt else 0.0), ("F", 1.0 if filt else 0.0)):
                vals.setdefault(f"{nm}{i + 1}", []).append(v)
        for i in range(n_areas):
            for j in range(i + 1, n_areas):
                vals.setdefault(f"T{i + 1}{j + 1}", []).append(float(ties[b][i, j]))
        g = gdb or {}
        for nm in ("N1", "N2", "omega0", "width"):
            vals.setdefault(f"gdb_{nm}", []).append(float(g.get(nm, 0.0)))
    return {k: np.asarray(v, dtype=float) for k, v in vals.items()}


def loop_matrices(area_states: tuple, blocks: tuple, multi: bool, describing: bool,
                  grc_governor: bool, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The matrices of :func:`derive.models.lfc.loop_state_space` for the layout and the batch
    ``values`` (:func:`loop_values`): each ``[B, rows, cols]``.

    Parameters
    ----------
    area_states : tuple of tuple of str
        Each area's state letters (:func:`derive.models.lfc.loop_state_space`).
    blocks : tuple of (int, str)
        The nonlinear blocks ``(area, kind)`` in evaluation order.
    multi : bool
        Whether the areas are joined by tie lines.
    describing : bool
        The GDB's describing function in series with each governor.
    grc_governor : bool
        A literal rate limiter limits the valve position.
    values : dict of str to ndarray
        The argument arrays ``[B]`` (:func:`loop_values`).

    Examples
    --------
    One non-reheat area, PID, no nonlinear block: ``A`` has the governor, turbine, frequency
    and PID integral states.

    >>> from numeric.lfc import nominal
    >>> from numeric.simulate import PID
    >>> v = loop_values([[nominal("nonreheat")]], [[PID(1.0, 0.5, 0.2)]], [np.zeros((1, 1))],
    ...                 None)
    >>> M = loop_matrices((("g", "t", "f", "z"),), (), False, False, False, v)
    >>> M["A"].shape, M["Q"].shape[0]
    ((1, 4, 4), 1)
    """
    fn, args, empty = _loop_fn(tuple(map(tuple, area_states)), tuple(map(tuple, blocks)),
                               bool(multi), bool(describing), bool(grc_governor))
    out = fn(*(values[a] for a in args))
    size = np.shape(values[args[0]])
    out.update({k: np.zeros((*size, *shape)) for k, shape in empty.items()})
    return out


@functools.cache
def _plant_fn(reheat: tuple):
    key = {"reheat": list(reheat)}

    def build():
        from derive.models import lfc as dlfc

        r = dlfc.plant_state_space(reheat)
        doc = ("Open LFC plant (derive.models.lfc.plant_state_space) of "
               f"{len(reheat)} area(s), reheat {list(reheat)}.")
        meta = {"args": [p.name for p in r.params], "states": r.states, "outputs": r.outputs}
        return {"A": r.A, "B": r.B, "E": r.E, "C": r.C}, r.params, doc, meta

    # cse=False: each entry printed as derived, (K_P c)/T_P, -1/(R T_G), ...: the same
    # floating-point operations as the former hand assembly (bit-identical, tested)
    return codegen.generate_cached("lfc_plant", key, build, cse=False)


def plant_values(areas, ties) -> dict[str, np.ndarray]:
    """Argument arrays (0-d) of :func:`plant_matrices` for one system: ``areas`` a list of
    :class:`numeric.lfc.AreaParams`, ``ties`` the symmetric matrix of T_ij.

    Parameters
    ----------
    areas : sequence of AreaParams
        The areas.
    ties : ndarray
        The symmetric ``[areas, areas]`` matrix of the T_ij.

    Examples
    --------
    >>> from numeric.lfc import nominal
    >>> two = nominal("two_area")
    >>> v = plant_values(two.areas, two.tie_matrix())
    >>> float(v["T12"]) == two.T12, float(v["T_R1"])            # no reheat: T_R = 0
    (True, 0.0)
    """
    vals = {}
    for i, a in enumerate(areas):
        for nm in _AREA:
            v = getattr(a, nm)
            vals[f"{nm}{i + 1}"] = np.asarray(0.0 if v is None else v, dtype=float)
        for j in range(i + 1, len(areas)):
            vals[f"T{i + 1}{j + 1}"] = np.asarray(float(ties[i, j]))
    return vals


def plant_matrices(reheat: tuple, values: dict) -> tuple[dict[str, np.ndarray], list, list]:
    """``({"A", "B", "E", "C"}, states, outputs)`` of
    :func:`derive.models.lfc.plant_state_space` ``(reheat)`` at ``values``
    (:func:`plant_values`).

    Parameters
    ----------
    reheat : tuple of bool
        Per area, whether it has a reheat turbine.
    values : dict of str to ndarray
        The argument arrays (:func:`plant_values`).

    Examples
    --------
    One non-reheat area: the poles of ``A`` are those of the droop-closed plant (6.1).

    >>> from numeric.lfc import loop_plant, nominal
    >>> a = nominal("nonreheat")
    >>> m, states, outputs = plant_matrices((False,), plant_values([a], np.zeros((1, 1))))
    >>> states, outputs
    (['f1', 't1', 'g1'], ['ACE1', 'df1', 'ptie1'])
    >>> poles = np.sort_complex(np.linalg.eigvals(m["A"]))
    >>> bool(np.allclose(poles, np.sort_complex(np.roots(loop_plant("nonreheat", a)[1]))))
    True
    """
    fn, meta = _plant_fn(tuple(bool(r) for r in reheat))
    out = fn(*(values[a] for a in meta["args"]))
    return out, meta["states"], meta["outputs"]
