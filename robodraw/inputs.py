"""Resolving the drawing argument of run/demo: a path, or the bundled drawing."""

from __future__ import annotations

from planners.types import Drawing


def resolve_drawing(image: str | None) -> Drawing:
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

    return load_image_drawing(image if image else bundled_drawing_path())
