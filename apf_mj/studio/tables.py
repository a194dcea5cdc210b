"""Tables in the studio's page: :func:`data_table`, a Bokeh ``DataTable`` whose rows a click
picks (the opened sweep's and benchmark's tabs)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["data_table"]


def data_table(columns: Sequence[tuple[str, str, str]], data: Mapping[str, Sequence[Any]],
               name: str, height: int | None = None) -> tuple[Any, Any]:
    """A Bokeh ``DataTable`` of ``columns`` (``(field, title, kind)``, kind ``text``,
    ``int``, ``share`` (a percentage), ``0.000``-style number formats) over ``data``, and its
    source (named ``name``: a browser test finds it; a row picked is in its
    ``selected.indices``)."""
    from bokeh.models import (
        ColumnDataSource,
        DataTable,
        NumberFormatter,
        StringFormatter,
        TableColumn,
    )

    table_columns = []
    for field, title, kind in columns:
        if kind == "text":
            formatter: Any = StringFormatter()
        elif kind == "int":
            formatter = NumberFormatter(format="0", nan_format="-", null_format="-")
        elif kind == "share":
            formatter = NumberFormatter(format="0 %", nan_format="-", null_format="-")
        else:
            formatter = NumberFormatter(format=kind, nan_format="-", null_format="-")
        table_columns.append(TableColumn(field=field, title=title, formatter=formatter))
    source = ColumnDataSource({k: list(v) for k, v in data.items()}, name=name)
    rows = len(next(iter(data.values()), []))
    table = DataTable(source=source, columns=table_columns, index_position=None,
                      sizing_mode="stretch_width", height=height or min(420, 32 + 28 * rows),
                      selectable=True, name=f"{name}_table")
    return table, source
