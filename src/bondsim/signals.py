"""Input signals for simulations: ``from bondsim.signals import step, sine``.

The same objects as `bondsim.simulate.signals`, under their public address.
"""

from .simulate.signals import *  # noqa: F403
from .simulate.signals import __all__  # noqa: F401
