"""The studio: the browser app of ``apf-mj studio`` (Panel on Bokeh's server).

:class:`~apf_mj.studio.session.StudioSession` is the engine, usable without a page (fans of
seeds, a run's files, sweeps, on a kept pool); :mod:`~apf_mj.studio.app` builds a page over it
and :mod:`~apf_mj.studio.server` serves it. Only the page needs Panel (``pip install
'apf-mj[studio]'``). See docs/studio.md.
"""

__all__: list[str] = []
