"""Helpers shared by the test modules (imported as ``helpers``: pytest puts tests/ on the path)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

#: MJCF elements that must carry a name (outside <default> classes).
NAMED_TAGS = ("body", "geom", "joint", "freejoint", "site", "general", "gyro", "material",
              "exclude", "light", "texture", "camera", "numeric")


def unnamed_elements(path: Path) -> list[str]:
    """Tags of the MJCF elements in ``path`` that should be named and are not."""
    tree = ET.parse(path)
    parents = {child: parent for parent in tree.iter() for child in parent}

    def in_default(element: ET.Element) -> bool:
        node = element
        while node in parents:
            node = parents[node]
            if node.tag == "default":
                return True
        return False

    return [el.tag for el in tree.iter()
            if el.tag in NAMED_TAGS and "name" not in el.attrib and not in_default(el)]


def fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle through the points: ``(centre_x, centre_y, radius)``."""
    a = np.c_[2 * x, 2 * y, np.ones_like(x)]
    cx, cy, c = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    return float(cx), float(cy), math.sqrt(c + cx**2 + cy**2)
