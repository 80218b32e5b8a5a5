"""The plant and its world: vessel models, references, disturbances, actuators.

One registry per kind; a new component is one module here plus its registry line.
"""

from ..core.component import Actuator, Disturbance, Reference, Registry, Vessel
from .actuator import Saturation
from .disturbance import NoDisturbance, Sinusoid
from .reference import VirtualTarget
from .vessel import PaperVessel
from .vessels import CyberShip2, SupplyVessel

__all__ = ["VESSELS", "REFERENCES", "DISTURBANCES", "ACTUATORS"]

VESSELS = Registry(Vessel, "model")
VESSELS.add(PaperVessel)
VESSELS.add(SupplyVessel)
VESSELS.add(CyberShip2)

REFERENCES = Registry(Reference, "kind")
REFERENCES.add(VirtualTarget)

DISTURBANCES = Registry(Disturbance, "kind")
DISTURBANCES.add(Sinusoid)
DISTURBANCES.add(NoDisturbance)

ACTUATORS = Registry(Actuator, "kind")
ACTUATORS.add(Saturation)
