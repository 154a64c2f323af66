"""Progress of a batch: a bar redrawn in place on a terminal, plain lines otherwise."""

from __future__ import annotations

import math
import time
from typing import TextIO

#: Seconds [s] between the plain progress lines written to a file or pipe.
PLAIN_INTERVAL = 10.0
#: Width of the terminal bar [characters].
BAR_WIDTH = 24


def _duration(seconds: float) -> str:
    """``"1h02m"``, ``"3m05s"``, ``"12s"``; ``"?"`` when unknown."""
    if not math.isfinite(seconds):
        return "?"
    whole = round(seconds)
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours}h{minutes:02d}m"
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


class Progress:
    """Counts finished and failed queries and shows them on ``stream``.

    Parameters
    ----------
    total
        Queries in the batch.
    done, failed
        Of them, already finished (and of those, failed) before this run: a resumed batch.
    stream
        Where to show it; a terminal gets a bar redrawn in place, anything else a
        line every :data:`PLAIN_INTERVAL` seconds and one at the end.
    """

    def __init__(self, total: int, done: int, failed: int, stream: TextIO) -> None:
        self.total, self.done, self.failed = total, done, failed
        self._resumed = done
        self._stream = stream
        self._terminal = stream.isatty()
        self._started = self._shown = time.monotonic()
        self._shown_done = -1
        self._show(final=False, force=True)

    def add(self, success: bool) -> None:
        """Count one more finished query."""
        self.done += 1
        self.failed += not success
        self._show(final=False, force=self.done == self.total)

    def close(self) -> None:
        """The last line (a terminal's bar is left on screen)."""
        self._show(final=True, force=True)

    def line(self) -> str:
        """``"120/1000 done, 3 failed, 4.2 plans/s, ETA 3m29s"``."""
        elapsed = time.monotonic() - self._started
        made = self.done - self._resumed
        rate = made / elapsed if elapsed > 0.0 else 0.0
        left = (self.total - self.done) / rate if rate > 0.0 else math.inf
        eta = "" if self.done == self.total else f", ETA {_duration(left)}"
        return f"{self.done}/{self.total} done, {self.failed} failed, {rate:.3g} plans/s{eta}"

    def _show(self, final: bool, force: bool) -> None:
        now = time.monotonic()
        if self._terminal:
            filled = BAR_WIDTH * self.done // max(self.total, 1)
            bar = "#" * filled + "." * (BAR_WIDTH - filled)
            self._stream.write(f"\r\033[K[{bar}] {self.line()}" + ("\n" if final else ""))
        elif (force or now - self._shown >= PLAIN_INTERVAL) and self.done != self._shown_done:
            self._stream.write(f"lagbang batch: {self.line()}\n")
        else:
            return
        self._shown, self._shown_done = now, self.done
        self._stream.flush()
