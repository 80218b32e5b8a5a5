"""Interoperability with other tools of the field (``pip install usvtrack[control]``)."""

from .pycontrol import to_nlsys

__all__ = ["to_nlsys"]
