"""Compiled kernels: a block's per-tick arithmetic as one call into C++
(pybind11, built by pip from the .cpp files here; setup.py), each with a
Python wrapper of the same name that keeps the numerics' signature.

  contact_law_kernel.py   control/contact_law.py's contact_law

Layer: numerics.
"""
