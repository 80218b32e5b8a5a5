"""The bottom layer: validated parameters, the compilation policy, component contracts."""

from pathlib import Path

#: the ``usvtrack`` package directory: what lies below it is the package's own (its kernel
#: sources hash the compile cache; a component outside it is a plug-in)
PACKAGE_ROOT = Path(__file__).resolve().parent.parent
