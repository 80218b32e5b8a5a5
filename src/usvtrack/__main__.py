"""``python -m usvtrack``: the command line."""

from .cli import entry

entry()
