"""The query file of ``lagbang batch``: one motion per CSV row, keyed for resuming.

Format (a header row, then one row per query; ``<joint>`` is each name of
:attr:`lagbang.Robot.joint_names`, in any column order)::

    start_<joint>           start position of every joint [rad or m]     required
    goal_<joint>            goal position of every joint [rad or m]      required
    start_velocity_<joint>  start velocity [rad/s or m/s]                optional group
    goal_velocity_<joint>   goal velocity [rad/s or m/s]                 optional group
    max_time                this row's budget [s], instead of --max-time optional

A group of columns is given for every joint or for none (absent: at rest).
A row's position among the data rows (from 0; blank lines are skipped) is its
``index``. A header that lacks a column, repeats one or has one not listed
above is an error of the whole file (:class:`~lagbang.exceptions.InvalidInputError`
naming the columns); a row with the wrong number of cells or a cell that is
not a number becomes that query's :class:`~lagbang.batch.worker.PlanFailure`,
and values that are numbers but not valid (NaN, outside the joint limits) are
:func:`lagbang.plan`'s to report, in the worker.

Each query has a :attr:`RowQuery.key`: a hash of its cells and of the batch's
robot and options, with which ``lagbang batch`` recognises the queries a
results file already holds.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..exceptions import InvalidInputError
from .worker import FailureStatus, PlanFailure, Query

#: Column groups of one value per joint, and the :class:`Query` field each fills.
JOINT_GROUPS = {
    "start_velocity": "start_velocity",
    "goal_velocity": "goal_velocity",
    "start": "start",
    "goal": "goal",
}
#: Groups every file has.
REQUIRED_GROUPS = ("start", "goal")
#: Columns of one per-row option of :func:`lagbang.plan` each.
OPTION_COLUMNS = ("max_time",)
#: Largest query file read [bytes] (a million six-joint rows take about 100 MB).
MAX_FILE_BYTES = 2**30


@dataclass(frozen=True)
class RowQuery:
    """One row of a query file: its position among the data rows (from 0), its key,
    and its :class:`Query` or, for a row that is not one, its failure."""

    index: int
    key: str
    query: Query | None
    failure: PlanFailure | None


def _layout(header: list[str], joints: Sequence[str], path: str) -> dict[str, list[int]]:
    """For each group and option present: the column numbers (groups in joint order)."""
    known = {f"{group}_{joint}" for group in JOINT_GROUPS for joint in joints}
    known |= set(OPTION_COLUMNS)
    names = [name.strip() for name in header]
    repeated = sorted({name for name in names if names.count(name) > 1})
    unknown = [name for name in names if name not in known]
    if repeated or unknown:
        problem = f"repeats {repeated}" if repeated else f"has unknown column(s) {unknown}"
        raise InvalidInputError(
            "queries",
            f"the header of {path} {problem}; columns are start_<joint>, goal_<joint>, "
            f"optionally start_velocity_<joint> and goal_velocity_<joint>, and "
            f"{', '.join(OPTION_COLUMNS)}, with <joint> in {list(joints)}",
        )
    layout: dict[str, list[int]] = {}
    for group in JOINT_GROUPS:
        wanted = [f"{group}_{joint}" for joint in joints]
        present = [name for name in wanted if name in names]
        if present or group in REQUIRED_GROUPS:
            missing = [name for name in wanted if name not in names]
            if missing:
                raise InvalidInputError(
                    "queries",
                    f"the header of {path} lacks column(s) {missing}: give the "
                    f"{group}_<joint> columns for every joint {list(joints)}"
                    + ("" if group in REQUIRED_GROUPS else ", or none of them"),
                )
            layout[group] = [names.index(name) for name in wanted]
    for option in OPTION_COLUMNS:
        if option in names:
            layout[option] = [names.index(option)]
    return layout


def _key(header: list[str], cells: list[str], batch: Mapping[str, Any]) -> str:
    text = json.dumps({"header": header, "cells": cells, "batch": batch}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _row(
    index: int, line: int, header: list[str], cells: list[str], layout: dict[str, list[int]]
) -> Query | PlanFailure:
    """The query of one row, or the failure saying which cell is not a number."""
    if len(cells) != len(header):
        return PlanFailure(
            index,
            FailureStatus.INVALID_INPUT,
            f"line {line} has {len(cells)} cells where the header has {len(header)}",
        )
    values: dict[str, list[float]] = {}
    for group, columns in layout.items():
        values[group] = []
        for column in columns:
            text = cells[column].strip()
            try:
                values[group].append(float(text))
            except ValueError:
                return PlanFailure(
                    index,
                    FailureStatus.INVALID_INPUT,
                    f"line {line}, column {header[column].strip()!r}: {text!r} is not a number",
                )
    return Query(
        index=index,
        **{field: values[group] for group, field in JOINT_GROUPS.items() if group in values},
        options={option: values[option][0] for option in OPTION_COLUMNS if option in values},
    )


def read_queries(
    path: str | os.PathLike[str], joints: Sequence[str], batch: Mapping[str, Any]
) -> list[RowQuery]:
    """Every query of the CSV file ``path`` (format: the module docstring).

    Parameters
    ----------
    path
        The query file.
    joints
        The robot's joint names, in state order.
    batch
        What else the results depend on (robot, options; JSON-ready): part of each key.

    Raises
    ------
    InvalidInputError
        If the file has no header, or its header lacks, repeats or does not know a
        column (the message names them); or it is too large or not UTF-8 text.
    OSError
        If it cannot be read.
    """
    name = os.fspath(path)
    if os.path.getsize(name) > MAX_FILE_BYTES:
        raise InvalidInputError("queries", f"{name} is larger than {MAX_FILE_BYTES} bytes")
    try:
        with open(name, encoding="utf-8", newline="") as stream:
            rows = list(csv.reader(stream))
    except (UnicodeDecodeError, csv.Error) as error:
        raise InvalidInputError("queries", f"{name} is not a CSV text file ({error})") from error
    lines = [
        (number, cells) for number, cells in enumerate(rows, 1) if any(c.strip() for c in cells)
    ]
    if not lines:
        raise InvalidInputError(
            "queries", f"{name} is empty; write a header row start_<joint>,...,goal_<joint>,..."
        )
    (_, header), data = lines[0], lines[1:]
    layout = _layout(header, joints, name)
    queries = []
    for index, (line, cells) in enumerate(data):
        made = _row(index, line, header, cells, layout)
        query, failure = (made, None) if isinstance(made, Query) else (None, made)
        queries.append(RowQuery(index, _key(header, cells, batch), query, failure))
    return queries
