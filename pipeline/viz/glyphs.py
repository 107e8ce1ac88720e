"""The characters a recording may hold: the ones the Rerun viewer's bundled fonts can draw.

The viewer lays text out with the fonts compiled into its binary (Inter for proportional text,
JetBrains Mono for monospace) and panics on a character neither has: one stalled trial named
with ``∼`` (U+223C, not in Inter) made a whole file unopenable. Every text a recording holds
(recording names, log lines, the outcome document, properties) goes through :func:`drawable`,
which keeps :data:`DRAWABLE` and writes anything else as ``?``, and the writers refuse a chunk
that holds anything else (:func:`check_drawable`). :func:`viewer_fonts` reads the
fonts out of the installed viewer, so a test can check :data:`DRAWABLE` against the real thing.
"""

from __future__ import annotations

import io
import re
import struct
from functools import lru_cache
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc

_SYMBOLS = "–—‘’“”…·→←↑↓×±≈≤≥√∞°−✓✗∅₀₁₂₃₄₅₆₇₈₉⁰¹²³⁴⁵⁶⁷⁸⁹"

# Printable ASCII, Latin-1 (without the soft hyphen), Greek letters and the symbols above.
DRAWABLE: frozenset[str] = frozenset(
    [chr(c) for c in range(0x20, 0x7F)]
    + [chr(c) for c in range(0xA0, 0x100) if c != 0xAD]
    + [chr(c) for c in [*range(0x391, 0x3A2), *range(0x3A3, 0x3AA), *range(0x3B1, 0x3CA)]]
    + list(_SYMBOLS)
    + ["\n", "\t"]
)

# The families the viewer lays text out in; a character must be in each, since a label may be
# drawn in either.
VIEWER_FONT_FAMILIES = ("Inter", "JetBrains Mono")


def drawable(text: str) -> str:
    """``text`` with every character outside :data:`DRAWABLE` written as ``?``."""
    if DRAWABLE.issuperset(text):
        return text
    return "".join(c if c in DRAWABLE else "?" for c in text)


def undrawable(text: str) -> set[str]:
    """The characters of ``text`` outside :data:`DRAWABLE`."""
    return set(text) - DRAWABLE


def strings_in(array: pa.Array | pa.ChunkedArray, out: set[str]) -> set[str]:
    """Add every string in ``array`` to ``out`` (nested lists, structs, unions and dictionaries
    included); returns ``out``."""
    if isinstance(array, pa.ChunkedArray):
        for chunk in array.chunks:
            strings_in(chunk, out)
        return out
    t = array.type
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        out.update(s for s in pc.unique(array).to_pylist() if s is not None)
    elif pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
        strings_in(array.flatten(), out)
    elif pa.types.is_struct(t) or pa.types.is_union(t):
        for i in range(t.num_fields):
            strings_in(array.field(i), out)
    elif pa.types.is_dictionary(t):
        strings_in(array.dictionary, out)
    return out


def check_drawable(batch: pa.RecordBatch) -> None:
    """Raise ``ValueError`` if a string of ``batch`` holds a character outside :data:`DRAWABLE`:
    text that reached a recording without :func:`drawable` (a bug), named with its entity."""
    bad = sorted(s for s in strings_in_batch(batch) if not DRAWABLE.issuperset(s))
    if bad:
        entity = (batch.schema.metadata or {}).get(b"rerun:entity_path", b"?").decode()
        chars = sorted(undrawable(bad[0]))
        raise ValueError(
            f"entity {entity}: text {bad[0][:60]!r} holds {chars}, which the Rerun viewer cannot draw "
            f"(a bug: text for a recording goes through pipeline.viz.glyphs.drawable)"
        )


def strings_in_batch(batch: pa.RecordBatch) -> set[str]:
    out: set[str] = set()
    for column in batch.columns:
        strings_in(column, out)
    return out


def _viewer_binary() -> Path:
    import rerun_cli  # the viewer of the installed rerun-sdk

    return Path(rerun_cli.__file__).parent / "rerun"


@lru_cache(maxsize=1)
def viewer_fonts() -> dict[str, frozenset[str]]:
    """The characters of each font compiled into the installed viewer: family → characters.

    The fonts are found by their sfnt table directory (``cmap`` and ``glyf`` among 5–40 tables)
    and read with fontTools."""
    from fontTools.ttLib import TTFont

    data = _viewer_binary().read_bytes()
    fonts: dict[str, frozenset[str]] = {}
    for m in re.finditer(rb"\x00\x01\x00\x00\x00[\x05-\x28]", data):
        start = m.start()
        (n,) = struct.unpack(">H", data[start + 4 : start + 6])
        records = [data[start + 12 + 16 * k : start + 28 + 16 * k] for k in range(n)]
        tags = [r[:4] for r in records]
        if b"cmap" not in tags or b"glyf" not in tags:
            continue
        end = max(offset + length for offset, length in (struct.unpack(">II", r[8:16]) for r in records))
        try:
            font = TTFont(io.BytesIO(data[start : start + end]))
            family = str(font["name"].getDebugName(1))
            chars = frozenset(chr(c) for c in font.getBestCmap())
        except Exception:  # bytes that only look like a table directory
            continue
        fonts[family] = fonts.get(family, frozenset()) | chars
    return fonts


def viewer_characters() -> frozenset[str]:
    """The characters every one of :data:`VIEWER_FONT_FAMILIES` draws, in the installed viewer."""
    fonts = viewer_fonts()
    sets = []
    for family in VIEWER_FONT_FAMILIES:
        found = [chars for name, chars in fonts.items() if name.startswith(family)]
        if not found:
            raise LookupError(f"no {family} font in the viewer binary {_viewer_binary()} (found: {sorted(fonts)})")
        sets.append(frozenset().union(*found))
    return frozenset.intersection(*sets)
