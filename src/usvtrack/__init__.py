"""usvtrack — trajectory-tracking control of underactuated USVs, simulated and evaluated.

The first system implemented is Jiang, Mao, Su, Zheng, *Trajectory Tracking Control for
Underactuated USV with Prescribed Performance and Input Quantization*, Symmetry 2021, 13, 2208.

Public API
----------
simulate(config) -> Result
simulate_batch(configs, workers=None) -> list of summaries
paper_scenario("I") -> Scenario
load_config(path) -> Scenario
quantize(samples, delta, tau_min) -> ndarray
"""

from .batch import iter_batch, simulate_batch
from .config import Scenario, dumps, load_config, loads, paper_scenario
from .params import ConfigError
from .quantizer import quantize
from .result import Result
from .simulate import simulate

__version__ = "0.1.0"

__all__ = ["simulate", "simulate_batch", "iter_batch", "paper_scenario", "load_config", "loads",
           "dumps", "quantize", "Result",
           "Scenario", "ConfigError", "__version__"]
