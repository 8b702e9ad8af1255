"""Progress of a study stage that stays readable in a log file.

On a terminal a tqdm bar is shown while the stage runs; in a log (stderr not a
terminal) there is no bar, but a line at most every 30 s. Either way, the stage
ends with one line such as ``[fsji] msd models: 15/15 tasks in 12.3 s``.
"""

from __future__ import annotations

import contextlib
import sys
import time

__all__ = ["progress_bar"]


class _LogProgress:
    def __init__(self, total, desc, unit, initial, every):
        self.total, self.desc, self.unit = total, desc, unit
        self.n = initial
        self.every = every
        self._last = time.perf_counter()

    def update(self, k: int = 1) -> None:
        self.n += k
        now = time.perf_counter()
        if now - self._last >= self.every and self.n < self.total:
            self._last = now
            print(f"[fsji] {self.desc}: {self.n}/{self.total} {self.unit}s", file=sys.stderr)


@contextlib.contextmanager
def progress_bar(total: int, desc: str, *, unit: str = "task", initial: int = 0, every=30.0):
    """Context manager yielding an object with ``update(k)``; see the module docstring."""
    t0 = time.perf_counter()
    if sys.stderr.isatty():
        from tqdm.auto import tqdm

        bar = tqdm(total=total, desc=desc, unit=unit, initial=initial, leave=False)
        try:
            yield bar
        finally:
            n = bar.n
            bar.close()
    else:
        bar = _LogProgress(total, desc, unit, initial, every)
        yield bar
        n = bar.n
    if total:  # nothing to do (all cached): the study's summary line says so
        print(
            f"[fsji] {desc}: {n}/{total} {unit}s in {time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
            flush=True,
        )
