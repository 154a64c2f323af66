"""The results file of ``lagbang batch``: JSON Lines, appended one whole record at a time.

Each line is one JSON object, in the order the queries finished::

    index    the query's row among the data rows of QUERIES.csv, from 0
    key      hash of the row's cells and the batch's robot and options
             (:mod:`lagbang.batch.queries`)
    success  the plan's :attr:`~lagbang.Plan.success` (false for a failure)
    status   the plan's :attr:`~lagbang.Plan.status`, or the failure's
             (:class:`~lagbang.batch.worker.FailureStatus`)
    message  what the plan or failure says
    error    the exception's type name for a failure, else null
    plan     the plan in the plan file form (:func:`lagbang.plans.files.plan_to_dict`,
             which :func:`lagbang.plans.motion.plan_from_dict` reads and re-checks), or null

A record is written with one ``write`` of the whole line, then flushed to disk
(``fsync``), so a crash leaves at most a partial last line; :func:`read_done`
drops it (truncating the file) before the batch resumes.
"""

from __future__ import annotations

import json
import os
from typing import Any

from ..exceptions import InvalidInputError, OutputFileError
from ..plans import Plan
from ..plans.files import plan_to_dict
from .worker import PlanFailure


def record(index: int, key: str, result: Plan | PlanFailure) -> dict[str, Any]:
    """The results-file record of query ``index`` with key ``key``."""
    plan = result if isinstance(result, Plan) else None
    return {
        "index": index,
        "key": key,
        "success": result.success,
        "status": str(result.status),
        "message": result.message,
        "error": result.error if isinstance(result, PlanFailure) else None,
        "plan": None if plan is None else plan_to_dict(plan),
    }


def read_done(path: str, keys: list[str]) -> dict[int, dict[str, Any]]:
    """The records already in the results file ``path``, by index (none if it does not exist).

    A partial last line (an interrupted write) is cut off the file.

    Parameters
    ----------
    path
        The results file.
    keys
        The key of every query of the batch, by index.

    Raises
    ------
    InvalidInputError
        If a complete line is not a record, or a record's index or key is not one of
        this batch's (the queries or options changed since it was written).
    """
    try:
        with open(path, "rb") as stream:
            content = stream.read()
    except FileNotFoundError:
        return {}
    complete = content[: content.rfind(b"\n") + 1]
    if len(complete) < len(content):
        os.truncate(path, len(complete))
    done: dict[int, dict[str, Any]] = {}
    for number, line in enumerate(complete.splitlines(), 1):
        try:
            item = json.loads(line)
            index, key = item["index"], item["key"]
        except (ValueError, TypeError, KeyError) as error:
            raise InvalidInputError(
                "--out",
                f"line {number} of {path} is not a lagbang batch record ({error}); give "
                "another --out",
            ) from error
        if not (isinstance(index, int) and 0 <= index < len(keys) and keys[index] == key):
            raise InvalidInputError(
                "--out",
                f"line {number} of {path} holds the result of another batch (query {index!r}, "
                f"key {key!r}): its queries, robot or options differ from these; give "
                "another --out, or remove the file to start again",
            )
        done[index] = item
    return done


class ResultsFile:
    """The results file opened for appending whole records (a context manager)."""

    def __init__(self, path: str) -> None:
        self.path = path
        try:
            self._descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        except OSError as error:
            raise OutputFileError(path, error) from error

    def append(self, item: dict[str, Any]) -> None:
        """Write ``item`` as one line, in one ``write``, and sync it to disk."""
        data = (json.dumps(item) + "\n").encode("utf-8")
        try:
            written = os.write(self._descriptor, data)
            while written < len(data):  # a short write (a signal, a full disk) goes on
                written += os.write(self._descriptor, data[written:])
            os.fsync(self._descriptor)
        except OSError as error:
            raise OutputFileError(self.path, error) from error

    def close(self) -> None:
        os.close(self._descriptor)

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
