"""The compiled kernels (drake_handover/kernels/*.cpp), built by pip with
pybind11; everything else about the package is in pyproject.toml."""

from pybind11.setup_helpers import Pybind11Extension
from setuptools import setup

setup(ext_modules=[
    Pybind11Extension("drake_handover.kernels._contact_law_kernel",
                      ["drake_handover/kernels/contact_law_kernel.cpp"],
                      cxx_std=17),
])
