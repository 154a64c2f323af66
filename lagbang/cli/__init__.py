"""The ``lagbang`` command: plan a time-optimal motion, play a plan, list the thesis examples.

::

    lagbang plan ROBOT --start Q... --goal Q... [--start-velocity V...] [--goal-velocity V...]
                 [--gravity G] [--torque-limit L...] [--json F] [--csv F] [--dt DT]
                 [--html F] [--plot F.png] [--strict-limits]
    lagbang batch ROBOT QUERIES.csv --out RESULTS.jsonl [--scheduler ADDRESS] [--workers N]
                  [--gravity G] [--torque-limit L...] [--velocity-limit V...] [--max-time S]
    lagbang play PLAN.json [--speed S] [--once] [--unverified]
    lagbang examples [KEY...] [--no-seed]

``ROBOT`` is a URDF file or an example-robot-data name (:data:`lagbang.robot.EXAMPLE_ROBOTS`).
Joint values are given one per joint in the robot's joint order, in radians or
metres, or in degrees with a ``deg`` suffix: ``--goal -60deg 120deg``.

Exit status: 0 on success; 1 when the plan fails (solver did not reach the
goal, a joint limit is violated) or on an error; 2 on bad command-line usage;
130 on Ctrl-C and 143 on SIGTERM (an output being written is removed).
Errors are one line on stderr, never a traceback.

``--max-time`` is the budget of the whole command: the solve, the limit check,
and sampling, plotting and writing the outputs (``play``: loading and
re-checking the plan and sampling its frames). Outputs whose sample count would
exceed :data:`lagbang.plans.sampling.MAX_SAMPLES` are refused before anything is written.

``batch`` plans every row of a CSV file (format: :mod:`lagbang.batch.queries`)
on local processes or a Dask cluster, appending each result to a JSON Lines
file (:mod:`lagbang.batch.results`) as it arrives; run again, it resumes. Its
``--max-time`` is the budget of each query. It exits 0 once every query has a
result (failed ones included: the summary counts them).

``play`` re-checks the plan file on the robot it names (:meth:`lagbang.Plan.from_json`)
and plays only a plan that checks out (status ``certified``, no limit
violated); any other exits 1 saying what the re-check found, unless
``--unverified`` is given, which plays it after a one-line warning.
"""

from .main import main

__all__ = ["main"]
