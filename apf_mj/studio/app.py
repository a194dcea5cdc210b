"""The studio's page: :func:`studio_page` builds one for each browser tab.

Every tab gets its own widgets and figures over the one :class:`~apf_mj.studio.session.
StudioSession`: two tabs work side by side, and a closed tab's jobs are dropped. Work done on
the session's thread reaches the page through its document's next-tick callbacks, so runs never
block the page.
"""

from __future__ import annotations

import functools
import html
import uuid
from collections.abc import Callable
from typing import Any

import panel as pn

from apf_mj.studio.compare_view import CompareView
from apf_mj.studio.session import StudioSession
from apf_mj.studio.sweep_view import SweepView
from apf_mj.studio.tune_view import TuneView

__all__ = ["studio_page", "PAGE_TITLE"]

#: The browser tab's title.
PAGE_TITLE = "apf-mj studio"


def _later(doc: Any) -> Callable[[Callable[[], None]], None]:
    """``later(fn)``: run ``fn`` on ``doc``'s event loop (dropped once the page is gone)."""

    def later(fn: Callable[[], None]) -> None:
        try:
            doc.add_next_tick_callback(fn)
        except Exception:  # the page closed meanwhile: nothing to draw on
            pass

    return later


def studio_page(session: StudioSession, opened: Any = None) -> Any:
    """A new page (one browser tab) over ``session``; ``opened`` adds the tab of a folder
    opened from the command line (:mod:`apf_mj.studio.opened`)."""
    owner = uuid.uuid4().hex[:12]
    doc = pn.state.curdoc
    later = _later(doc) if doc is not None else (lambda fn: fn())
    tune = TuneView(session, owner, later)
    sweep = SweepView(session, owner, later, lambda: dict(tune.values))
    compare = CompareView(tune)
    s = session.base
    title = pn.pane.HTML(
        f"<h2 style='margin:4px 0'>apf-mj studio · {html.escape(s.name)}</h2>"
        f"<span class='apf-what'>robot <b>{html.escape(str(s.robot))}</b> · controller "
        f"<b>{html.escape(s.controller.kind)}</b> · map <b>{html.escape(s.controller.map)}</b>"
        f" · {session.pool.workers} workers · files in <code>{html.escape(str(session.out_dir))}"
        "</code></span>", sizing_mode="stretch_width")
    tabs = [("Tune", tune.panel()), ("Sweep", sweep.panel()), ("Compare", compare.panel())]
    if opened is not None:
        tabs.insert(0, (opened.title, opened.panel(session, owner, later)))
    tab_set = pn.Tabs(*tabs, dynamic=False, sizing_mode="stretch_width")
    compare_index = [name for name, _ in tabs].index("Compare")
    tab_set.param.watch(lambda event: compare.show(event.new == compare_index), "active")
    page = pn.Column(title, tab_set, sizing_mode="stretch_width")
    if pn.state.curdoc is not None:
        pn.state.on_session_destroyed(functools.partial(_closed, session, owner))
        pn.state.onload(tune.rerun)
    page.tune, page.sweep, page.compare = tune, sweep, compare  # for tests and scripts
    page.tabs = tab_set
    return page


def _closed(session: StudioSession, owner: str, context: Any) -> None:
    session.cancel(owner)
    session.cancel(f"{owner}/cell")
