"""``python -m usvtrack`` — same as the ``usvtrack`` command."""

from .cli import main

raise SystemExit(main())
