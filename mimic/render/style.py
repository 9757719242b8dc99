"""What every picture of the character shares, so that the backends (and the browser viewer) agree: the colours
that tell the character from its reference ghost, and which goal markers have anything to draw.
"""

from __future__ import annotations

import numpy as np

from mimic.markers import Marker

CHARACTER_RGBA = (0.86, 0.52, 0.24, 1.0)
GHOST_RGBA = (0.32, 0.58, 0.95, 0.3)


def is_drawn(marker: Marker) -> bool:
    """Whether a marker has anything to draw (an arrow of zero length has not)."""
    return marker.kind != "arrow" or not np.allclose(marker.position, marker.tip)
