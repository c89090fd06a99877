"""One Drake LeafSystem per block of the hand-over diagram.

Each is a thin wrapper around the numerics one layer below."""
