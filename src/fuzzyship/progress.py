"""Progress bars for long computations: a tqdm bar on stderr, or nothing at all.

The library's long functions (:func:`fuzzyship.monte_carlo`, :func:`fuzzyship.tune`)
take ``progress=True`` and draw their bar through :func:`progress_bar`; the command
line has its own, dependency-free bar (``fuzzyship.cli.Progress``).
"""

from __future__ import annotations

import sys

__all__ = ["progress_bar"]


class _NoBar:
    """What :func:`progress_bar` gives when it is off: every call does nothing."""

    n = 0
    total = None

    def update(self, n=1):
        pass

    def set_postfix(self, **kwargs):
        pass

    def close(self):
        pass


class _Bar:
    """A tqdm bar that ends at the real count: work that stops early (a converged
    optimiser) closes full, at what was done, not stalled at 3/40."""

    def __init__(self, total, desc, unit):
        from tqdm import tqdm

        self._bar = tqdm(total=total, desc=desc, unit=unit, unit_scale=unit != "it",
                         file=sys.stderr, dynamic_ncols=True)
        self.update, self.set_postfix = self._bar.update, self._bar.set_postfix

    def close(self):
        bar = self._bar
        if bar.total is not None and bar.n < bar.total:
            bar.total = bar.n
            bar.refresh()
        bar.close()


def progress_bar(enabled: bool, total: int | None = None, desc: str = "",
                 unit: str = "it"):
    """A progress bar on stderr if ``enabled``, else one that draws nothing.

    Parameters
    ----------
    enabled : bool
        Draw the bar (tqdm, a core dependency).
    total : int, optional
        Items [-] expected, at most; the bar closes at the count reached.
    desc : str
        Its label.
    unit : str
        What an item is (``"scenario"``, ``"it"`` for iterations).

    Returns
    -------
    object
        With ``update(n)``, ``set_postfix(**values)`` and ``close()``.
    """
    return _Bar(total, desc, unit) if enabled else _NoBar()
