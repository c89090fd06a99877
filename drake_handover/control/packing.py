"""Named places in a flat state vector: `packed_slices` (and
`packed_indices`, its form for scalar fields).

The package's one idiom for named state: a block that keeps several
quantities in one discrete-state group (one read and one write per tick)
names their places in it with these slices, and reads and writes nothing
by an index literal (docs/speed.md: why not a namedview).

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


def packed_indices(names) -> tuple[dict[str, int], int]:
    """({name: index}, total size) of scalar fields laid end to end:
    `packed_slices` of size-1 fields, as indices."""
    layout, size = packed_slices((name, 1) for name in names)
    return {name: place.start for name, place in layout.items()}, size
