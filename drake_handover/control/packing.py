"""Named slices of a flat state vector: `packed_slices`.

A block that keeps several quantities in one discrete-state group (one read
and one write per tick) names their places in it with these slices.

Layer: numerics (no Drake).
"""

from __future__ import annotations


def packed_slices(fields) -> tuple[dict[str, slice], int]:
    """({name: slice}, total size) of the (name, size) `fields` laid end to
    end in their order."""
    layout, offset = {}, 0
    for name, size in fields:
        layout[name] = slice(offset, offset + size)
        offset += size
    return layout, offset
