"""The plant and its world: vessel models, references, disturbances, actuators, links,
thrusters.

One registry per kind (:data:`usvtrack.core.component.REGISTRIES`); a new component is one
module here plus its registry line.
"""

import importlib
import pkgutil

from ..core.component import REGISTRIES
from .actuator import Saturation
from .current import Current
from .disturbance import ConstantForces, NoDisturbance, Sinusoid
from .gauss_markov import GaussMarkov
from .hulls import CyberShip2, SupplyVessel
from .link import IdealLink, LossyLink
from .otter import Otter
from .paper_vessel import PaperVessel
from .paths import Circle, CsvTrajectory, Lemniscate, Line, SinusoidPath, Waypoints
from .rate_limit import RateLimited
from .target import VirtualTarget
from .thrusters import CyberShip2Thrusters, IdealThruster, OtterThrusters, ThrustLag
from .waves import Waves

__all__ = ["VESSELS", "REFERENCES", "DISTURBANCES", "ACTUATORS", "LINKS", "THRUSTERS"]

VESSELS = REGISTRIES["vessel"]
VESSELS.add(PaperVessel)
VESSELS.add(SupplyVessel)
VESSELS.add(CyberShip2)
VESSELS.add(Otter)

REFERENCES = REGISTRIES["reference"]
REFERENCES.add(VirtualTarget)
for _ref in (Line, Circle, SinusoidPath, Lemniscate, Waypoints, CsvTrajectory):
    REFERENCES.add(_ref)

DISTURBANCES = REGISTRIES["disturbance"]
DISTURBANCES.add(Sinusoid)
DISTURBANCES.add(NoDisturbance)
DISTURBANCES.add(GaussMarkov)
DISTURBANCES.add(Current)
DISTURBANCES.add(Waves)
DISTURBANCES.add(ConstantForces)

ACTUATORS = REGISTRIES["actuator"]
ACTUATORS.add(Saturation)
ACTUATORS.add(RateLimited)

LINKS = REGISTRIES["link"]
LINKS.add(IdealLink)
LINKS.add(LossyLink)

THRUSTERS = REGISTRIES["thruster"]
THRUSTERS.add(IdealThruster)
THRUSTERS.add(ThrustLag)
THRUSTERS.add(OtterThrusters)
THRUSTERS.add(CyberShip2Thrusters)

# every other module of this layer is imported too: a module may register its own components
# (``REGISTRIES[kind].add(...)`` at its end), which is how the built-ins of a kind added to
# the slot table join without a line here (docs/components.md, "Adding a kind")
for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
