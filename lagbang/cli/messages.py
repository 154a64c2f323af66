"""Library messages in the command line's words: option names for API arguments."""

from __future__ import annotations

import re

from ..exceptions import InvalidInputError

#: API argument names that are no English word, and the ``lagbang plan`` option of each.
_CLI_OPTIONS_BY_ARGUMENT = {
    "start_velocity": "--start-velocity",
    "goal_velocity": "--goal-velocity",
    "torque_limits": "--torque-limit",
    "max_time": "--max-time",
    "velocity_limits": "--velocity-limit",
}
#: The argument an :class:`InvalidInputError` names, and its option.
_CLI_OPTION_OF_NAME = {
    **_CLI_OPTIONS_BY_ARGUMENT,
    "start": "--start",
    "goal": "--goal",
    "gravity": "--gravity",
    "dt": "--dt",
    "workers": "--workers",
    "torque_limits lower": "--torque-limit",
    "torque_limits upper": "--torque-limit",
}
#: Phrases of library messages that only make sense in Python, and their CLI wording.
_CLI_PHRASES = {
    "torque_limits= (a number, one per actuated joint, or a (lower, upper) pair)": (
        "--torque-limit (one limit for all actuated joints, or one each)"
    ),
    "(torque_limits=...)": "(--torque-limit)",
    "(Plan.limit_violations lists them all)": "(--json writes them all)",
    " (give a (lower, upper) pair for asymmetric bounds)": "",
    "raise it or pass a guess": "raise it",
    "or pass a guess with more switches": "or raise --max-time",
}


def one_line(text: str) -> str:
    return " ".join(text.split())


def for_cli(text: str) -> str:
    """``text`` with the API's argument names replaced by the ``lagbang plan`` options."""
    for api, option in _CLI_PHRASES.items():
        text = text.replace(api, option)
    return re.sub(
        r"\b(" + "|".join(_CLI_OPTIONS_BY_ARGUMENT) + r")\b",
        lambda match: _CLI_OPTIONS_BY_ARGUMENT[match.group(1)],
        text,
    )


def error_text(exc: BaseException) -> str:
    """One line for ``exc``, naming ``lagbang plan``'s options instead of the API's arguments."""
    if isinstance(exc, InvalidInputError) and exc.name in _CLI_OPTION_OF_NAME:
        text = f"{_CLI_OPTION_OF_NAME[exc.name]}: {for_cli(exc.reason)}"
    else:
        text = for_cli(str(exc))
    return one_line(text)
