"""Control: the laws, the quantizers between them and the thrusters, and their parts
(prescribed performance, RBF networks).

One registry per kind (:data:`usvtrack.core.component.REGISTRIES`); a new component is one
module here plus its registry line.
"""

import importlib
import pkgutil

from ..core.component import REGISTRIES
from .adaptive_nn import AdaptiveNN
from .backstepping import Backstepping
from .openloop import OpenLoop, ZigZag
from .paper import PaperLaw, RobustLaw
from .pid_los import PIDLOS
from .quantizer import HLQ, StaticLog, Unquantized
from .smc import SlidingMode
from .uniform import UniformQuantizer

__all__ = ["CONTROLLERS", "QUANTIZERS"]

CONTROLLERS = REGISTRIES["controller"]
CONTROLLERS.add(PaperLaw)
CONTROLLERS.add(RobustLaw)
CONTROLLERS.add(OpenLoop)
CONTROLLERS.add(ZigZag)
CONTROLLERS.add(PIDLOS)
CONTROLLERS.add(Backstepping)
CONTROLLERS.add(SlidingMode)
CONTROLLERS.add(AdaptiveNN)

QUANTIZERS = REGISTRIES["quantizer"]
QUANTIZERS.add(HLQ)
QUANTIZERS.add(StaticLog)
QUANTIZERS.add(Unquantized)
QUANTIZERS.add(UniformQuantizer)

# every other module of this layer is imported too: a module may register its own components
# (``REGISTRIES[kind].add(...)`` at its end), which is how the built-ins of a kind added to
# the slot table join without a line here (docs/components.md, "Adding a kind")
for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
