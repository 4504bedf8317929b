"""When a campaign stops starting runs, and the signals that say so: in one place.

- :class:`Gate`: whether a run (or a batch) may still start: not once ``time_limit``
  seconds have passed, nor once its stop event is set (SIGUSR1 sets it);
- :func:`stop_signals`: for the length of a command, SIGTERM raises :class:`Terminated`
  (handled like Ctrl-C: stop at once, keep every finished run) and SIGUSR1 sets the
  event a :class:`Gate` watches (start no more runs, let those in flight finish);
- :class:`usr1_blocked`, :class:`no_sigint`: what worker processes inherit when they
  start, so that a signal sent to the whole process group reaches the driver alone;
- :func:`parse_duration`, :func:`format_duration`: ``--time-limit``'s durations.
"""

from __future__ import annotations

import re
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["Gate", "Terminated", "format_duration", "no_sigint", "parse_duration",
           "stop_signals", "usr1_blocked"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (the campaign stops cleanly and says where it is)."""


class Gate:
    """Whether a backend may start another run: not once ``time_limit`` seconds have
    passed since ``start`` (``time.perf_counter``), nor once ``stop`` is set; ``reason``
    says which closed it (and stays)."""

    def __init__(self, start: float, time_limit: float | None,
                 stop: threading.Event | None) -> None:
        self.start, self.time_limit, self.stop = start, time_limit, stop
        self.reason = ""

    def open(self) -> bool:
        if self.reason:
            return False
        if self.stop is not None and self.stop.is_set():
            self.reason = "asked to start no more runs"
        elif (self.time_limit is not None
              and time.perf_counter() - self.start >= self.time_limit):
            self.reason = f"time limit of {format_duration(self.time_limit)} reached"
        return not self.reason

    def deadline(self) -> float | None:
        """The time limit as a ``time.time()`` (what worker processes compare with)."""
        if self.time_limit is None:
            return None
        return time.time() + self.time_limit - (time.perf_counter() - self.start)


def _terminate(signum: int, frame: Any) -> None:
    raise Terminated


@contextmanager
def stop_signals() -> Iterator[threading.Event]:
    """Inside the block SIGTERM raises :class:`Terminated` and SIGUSR1 (POSIX) sets the
    event yielded (give it to ``run_campaign(stop_starting=...)``); both are restored
    after. Main thread only (Python's rule for signal handlers)."""
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, _terminate)
    usr1 = getattr(signal, "SIGUSR1", None)  # not on Windows
    previous_usr1 = signal.signal(usr1, lambda *_: stop.set()) if usr1 is not None else None
    try:
        yield stop
    finally:
        signal.signal(signal.SIGTERM, previous)
        if usr1 is not None:
            signal.signal(usr1, previous_usr1)


class usr1_blocked:
    """Block SIGUSR1 inside the block (POSIX; elsewhere a no-op): processes started inside
    it (pool workers, multiprocessing's resource tracker) inherit the blocked signal, so
    that a SIGUSR1 sent to the whole process group (a batch system's warning signal)
    neither kills a worker before its initializer ignores it nor the tracker; the
    driver's own arrives as soon as the block ends."""

    def __enter__(self) -> None:
        self.previous = None
        usr1 = getattr(signal, "SIGUSR1", None)
        if usr1 is not None and hasattr(signal, "pthread_sigmask"):
            self.previous = signal.pthread_sigmask(signal.SIG_BLOCK, {usr1})

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, self.previous)


class no_sigint:
    """Ignore SIGINT inside the block (main thread only; elsewhere a no-op). Processes
    started inside it inherit the ignored SIGINT, so that Ctrl-C reaches the driver
    alone, which stops its workers itself."""

    def __enter__(self) -> None:
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, signal.SIG_IGN)

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def format_duration(seconds: float) -> str:
    """``5400`` -> ``"1h30m"``, ``90`` -> ``"1m30s"``, ``42.5`` -> ``"42.5s"``."""
    if seconds < 60:
        return f"{seconds:g}s"
    h, rest = divmod(round(seconds), 3600)
    m, s = divmod(rest, 60)
    return "".join(f"{v}{u}" for v, u in ((h, "h"), (m, "m"), (s, "s")) if v) or "0s"


def parse_duration(text: str) -> float:
    """Seconds of a duration: ``"5400"``, ``"90s"``, ``"45m"``, ``"2h30m"``, ``"1.5h"``.

    Raises ValueError for anything else, and for a duration that is not positive.
    """
    t = text.strip().lower()
    number = r"([0-9]+(?:\.[0-9]*)?)"
    parts = re.fullmatch(rf"(?:{number}h)?(?:{number}m)?(?:{number}s?)?", t)
    # a bare number is seconds only alone: "1h30" would read as 1 h 30 s
    bare = t[-1:].isdigit() and ("h" in t or "m" in t)
    if not t or parts is None or not any(parts.groups()) or bare:
        raise ValueError(f"{text!r} is not a duration (e.g. 5400, 90s, 45m, 2h30m)")
    h, m, sec = (float(g) if g else 0.0 for g in parts.groups())
    seconds = 3600 * h + 60 * m + sec
    if seconds <= 0:
        raise ValueError(f"{text!r}: a duration must be positive")
    return seconds
