"""Resolving the drawing argument of run/demo: a path, or the bundled drawing."""

from __future__ import annotations

from planners.types import Drawing


def resolve_drawing(image: str | None) -> Drawing:
    """``None`` → the bundled pavilion; a bundled name (``tiger``, ``qinqing``) or a path."""
    from pathlib import Path

    from robodraw_env.corpus import bundled_drawing_path, bundled_drawing_paths, load_image_drawing

    if image is None:
        return load_image_drawing(bundled_drawing_path())
    if not Path(image).exists() and image in {p.stem for p in bundled_drawing_paths()}:
        return load_image_drawing(bundled_drawing_path(image))
    return load_image_drawing(image)
