"""Text alternatives for the figures a notebook shows: the numbers they show, as text.

``import tdlib`` in an IPython kernel calls ``describe_shown_figures``: from then on every
matplotlib figure the kernel displays carries its description
(``tdlib.plotting.describe_figure``) as the ``alt`` metadata of its ``image/png`` output.
The static edition (``tdlib.site``) writes it as the image's alt text, so a screen reader
reads the values a sighted learner sees in the grid. Imports neither IPython nor
matplotlib itself: outside a kernel, or before a figure exists, it does nothing.
"""

from __future__ import annotations

import sys


def describe_shown_figures() -> None:
    """Make the running IPython kernel's PNG formatter attach each figure's description.

    The formatter itself is kept (``%matplotlib inline`` registers the figure printer
    into it again whenever it runs); only its class gains the description, once.
    """
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    if shell is None:
        return
    formatter = shell.display_formatter.formatters["image/png"]
    if not getattr(formatter, "describes_figures", False):
        formatter.__class__ = _describing(type(formatter))


def _describing(formatter_class: type) -> type:
    """``formatter_class`` whose output for a matplotlib figure is ``(png, {"alt": text})``."""

    class DescribingPNGFormatter(formatter_class):
        describes_figures = True

        def __call__(self, obj):
            data = super().__call__(obj)
            figure = sys.modules.get("matplotlib.figure")
            if data is None or isinstance(data, tuple) or figure is None:
                return data
            if not isinstance(obj, figure.Figure):
                return data
            from tdlib.plotting import describe_figure

            try:
                return data, {"alt": describe_figure(obj)}
            except Exception:  # a figure tdlib cannot put in words is still shown
                return data

    DescribingPNGFormatter.__name__ = f"Describing{formatter_class.__name__}"
    return DescribingPNGFormatter
