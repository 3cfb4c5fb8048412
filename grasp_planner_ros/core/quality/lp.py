"""Small dense linear programs solved by HiGHS through highspy, one solver per thread.

The planner solves one or two LPs per grasp (force closure, the peak contact force) of
a few hundred columns. Through ``scipy.optimize.linprog`` each cost about 2.5 ms, of
which the solve itself is 0.5 ms: the rest is scipy's input checking and its set-up of
a new HiGHS instance. Here the model goes to a solver kept for the thread, with the
same options (dual simplex, no presolve: it costs more than it saves on these LPs).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

import highspy
import numpy as np

INF = highspy.kHighsInf
_LOCAL = threading.local()


@dataclass(frozen=True)
class Solution:
    """An LP's answer: whether it is optimal, and the objective (nan if not)."""

    optimal: bool
    objective: float


def _solver() -> highspy.Highs:
    solver = getattr(_LOCAL, 'solver', None)
    if solver is None:
        solver = highspy.Highs()
        solver.setOptionValue('output_flag', False)
        solver.setOptionValue('presolve', 'off')
        _LOCAL.solver = solver
    return solver


def minimise(cost: np.ndarray, rows: np.ndarray, row_lower: np.ndarray,
             row_upper: np.ndarray, col_lower: np.ndarray, col_upper: np.ndarray
             ) -> Solution:
    """Minimise ``cost @ x`` s.t. ``row_lower <= rows @ x <= row_upper`` and column bounds.

    ``rows``: the dense (m, n) constraint matrix; bounds may be +-INF (equality rows
    have equal bounds).
    """
    rows = np.asarray(rows, dtype=float)
    m, n = rows.shape
    col, row = np.nonzero(rows.T)  # column-major order of the nonzeros
    columns = Columns(np.searchsorted(col, np.arange(n + 1)), row, rows[row, col], m)
    return minimise_columns(cost, columns, row_lower, row_upper, col_lower, col_upper)


@dataclass(frozen=True)
class Columns:
    """A constraint matrix by columns (CSC): column j's entries are ``start[j]:start[j+1]``.

    ``index``: their row numbers, ``value``: their values, ``rows``: the row count.
    """

    start: np.ndarray
    index: np.ndarray
    value: np.ndarray
    rows: int


def minimise_columns(cost: np.ndarray, columns: Columns, row_lower: np.ndarray,
                     row_upper: np.ndarray, col_lower: np.ndarray, col_upper: np.ndarray
                     ) -> Solution:
    """``minimise`` with the matrix given by its columns (built without a dense copy)."""
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = len(columns.start) - 1, columns.rows
    lp.col_cost_ = np.asarray(cost, dtype=float)
    lp.col_lower_ = np.asarray(col_lower, dtype=float)
    lp.col_upper_ = np.asarray(col_upper, dtype=float)
    lp.row_lower_ = np.asarray(row_lower, dtype=float)
    lp.row_upper_ = np.asarray(row_upper, dtype=float)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = np.asarray(columns.start, dtype=np.int32)
    lp.a_matrix_.index_ = np.asarray(columns.index, dtype=np.int32)
    lp.a_matrix_.value_ = np.asarray(columns.value, dtype=float)
    solver = _solver()
    solver.passModel(lp)
    solver.run()
    if solver.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return Solution(False, float('nan'))
    return Solution(True, float(solver.getInfo().objective_function_value))
