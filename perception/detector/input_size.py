"""Network input sizes: a square side ``S`` or a rectangle ``W×H`` (each a multiple of 32).

A 4:3 camera frame (640×480) letterboxed into a square input wastes a quarter of it on grey
padding; a 4:3 input (e.g. 512×384) spends the same pixels on the image. The anchors of a
model are input pixels at every size: the head's size offsets were learned against them.
"""

from __future__ import annotations

from perception.errors import InputError


def parse_input_size(value: int | str | tuple[int, int] | list[int], where: str = "--img-size"
                     ) -> tuple[int, int]:
    """``416``, ``"416"``, ``"512x384"`` or ``(512, 384)`` → ``(width, height)`` in px.

    Raises:
        InputError: naming ``where``, when the text is not a size or a side is not a
            positive multiple of 32 (at least 64).
    """
    if isinstance(value, tuple | list):
        parts = list(value)
    elif isinstance(value, int):
        parts = [value, value]
    else:
        text = str(value).strip().lower().replace("×", "x")
        try:
            parts = [int(p) for p in text.split("x")] if text else []
        except ValueError:
            parts = []
        if len(parts) == 1:
            parts = parts * 2
    if len(parts) != 2:
        raise InputError(f"{where} {value!r}: expected a side in px (416) or WIDTHxHEIGHT "
                         "(512x384).")
    w, h = (int(p) for p in parts)
    for name, side in (("width", w), ("height", h)):
        if side < 64 or side % 32:
            raise InputError(f"{where} {value!r}: the input {name} must be a multiple of 32, "
                             "at least 64 px.")
    return w, h


def size_text(width: int, height: int) -> str:
    """``416`` for a square, ``512x384`` for a rectangle (the form the CLI takes)."""
    return str(width) if width == height else f"{width}x{height}"


def as_wh(size: int | tuple[int, int] | list[int]) -> tuple[int, int]:
    """A square's side or ``(W, H)`` → ``(W, H)`` (no checks: for sizes already parsed)."""
    if isinstance(size, tuple | list):
        return int(size[0]), int(size[1])
    return int(size), int(size)
