"""``APF_MJ_INTERPRETED=1``: the compiled modules are imported from their ``.py`` files.

The compiled extensions and the interpreted files are one text; this lets a test or a CI step
run that text interpreted beside an installed build (``tests/test_compiled_interpreted.py``).
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import os
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec

__all__ = ["ENV_VAR", "SourceFirst", "prefer_sources"]

#: The environment variable that asks for the interpreted modules.
ENV_VAR = "APF_MJ_INTERPRETED"


class SourceFirst(importlib.abc.MetaPathFinder):
    """Finds ``apf_mj`` submodules by their ``.py`` file, ahead of a compiled extension."""

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: object = None) -> ModuleSpec | None:
        if not fullname.startswith("apf_mj.") or not path:
            return None
        name = fullname.rpartition(".")[2]
        for entry in path:
            source = os.path.join(entry, name + ".py")
            if os.path.isfile(source):
                return importlib.util.spec_from_file_location(fullname, source)
        return None


def prefer_sources() -> bool:
    """Put :class:`SourceFirst` first on ``sys.meta_path`` when ``APF_MJ_INTERPRETED=1``;
    True when it is there."""
    if os.environ.get(ENV_VAR, "") not in ("1", "true", "yes"):
        return False
    if not any(isinstance(f, SourceFirst) for f in sys.meta_path):
        sys.meta_path.insert(0, SourceFirst())
    return True
