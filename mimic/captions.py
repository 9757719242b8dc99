"""Text written on video frames (e.g. the skill a selector is asked for, the expert a composite lets act)."""

from __future__ import annotations

import numpy as np

__all__ = ["caption_frame"]

_TEXT_RGB = (20, 20, 20)
_BOX_RGB = (255, 255, 255)


def caption_frame(frame: np.ndarray, text: str, size: int = 20) -> np.ndarray:
    """``frame`` ([H, W, 3] uint8) with ``text`` written in its top-left corner on a white box (a new array)."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(np.ascontiguousarray(frame))
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=size)
    left, top, right, bottom = draw.textbbox((10, 8), text, font=font)
    draw.rectangle((left - 6, top - 4, right + 6, bottom + 4), fill=_BOX_RGB)
    draw.text((10, 8), text, fill=_TEXT_RGB, font=font)
    return np.asarray(image)
