"""A test-only plug-in: the paper's law, except that the first case a worker process builds once
``USVTRACK_TEST_DIE_ONCE`` names a file (which it then creates) kills that worker (a worker dying
mid-chunk). The fault lives here, in the tests, not in the package."""

from __future__ import annotations

import multiprocessing
import os
from dataclasses import dataclass

from usvtrack.control.paper import PaperControllerParams, PaperLaw


@dataclass(frozen=True)
class DieOnceParams(PaperControllerParams):
    """The paper's gains."""


class DieOnce(PaperLaw):
    """The paper's law; its process dies once, when its kernel parameters are first built."""

    name = "die-once"
    params_class = DieOnceParams

    @classmethod
    def kernel_params(cls, params, scenario):
        marker = os.environ.get("USVTRACK_TEST_DIE_ONCE")
        # only a worker dies: the coordinating process builds kernel parameters too (the
        # contract check of a component it loads)
        if marker and multiprocessing.parent_process() is not None:
            try:
                fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pass
            else:
                os.close(fd)
                os._exit(17)
        return super().kernel_params(params, scenario)


@dataclass(frozen=True)
class RaisesParams(PaperControllerParams):
    """The paper's gains."""


class Raises(PaperLaw):
    """The paper's law, except that a case with k1 > 0.04 raises when it is built in a worker
    (after the study was validated): an error the worker must record, not die of."""

    name = "raises"
    params_class = RaisesParams

    @classmethod
    def kernel_params(cls, params, scenario):
        if params.k1 > 0.04:
            raise RuntimeError(f"refusing k1 = {params.k1}")
        return super().kernel_params(params, scenario)
