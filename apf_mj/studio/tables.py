"""Tables in the studio's page: :func:`data_table`, a Panel ``Tabulator`` whose row a click
picks (the opened sweep's and benchmark's tabs).

Tabulator rather than Bokeh's ``DataTable``: in Bokeh 3.9 under Panel 1.9 a ``DataTable`` on a
page that also holds a collapsed ``Card`` (the Tune tab's key groups) fails to render the whole
page (``Cannot read properties of undefined (reading 'resizeCanvas')`` in the browser's
console).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["data_table"]


def _formatter(kind: str) -> Any:
    from bokeh.models import NumberFormatter

    number = {"int": "0", "share": "0 %"}.get(kind, kind)
    return NumberFormatter(format=number, nan_format="-", null_format="-")


def data_table(columns: Sequence[tuple[str, str, str]], data: Mapping[str, Sequence[Any]],
               name: str, height: int | None = None) -> Any:
    """A read-only table of ``columns`` (``(field, title, kind)``; kind ``text``, ``int``,
    ``share`` (a fraction shown as a percentage) or a number format such as ``0.000``; None
    and NaN shown as ``-``) over ``data``, one row picked at a time (its index in
    ``selection``); CSS class ``apf-<name>`` (a browser test finds it)."""
    import pandas as pd
    import panel as pn

    frame = pd.DataFrame({field: list(data[field]) for field, _, _ in columns})
    rows = len(frame)
    return pn.widgets.Tabulator(
        frame, show_index=False, disabled=True, selectable=1, sortable=False,
        titles={field: title for field, title, _ in columns},
        formatters={field: _formatter(kind) for field, _, kind in columns if kind != "text"},
        sizing_mode="stretch_width", height=height or min(420, 40 + 30 * max(rows, 1)),
        layout="fit_data_stretch", css_classes=[f"apf-{name}"])
