"""Planning around obstacles and away from singularities (:func:`plan`).

Modules: :mod:`.api` (the phases of :func:`plan`), :mod:`.aspects` (aspects and
crossings), :mod:`.goal` (IK choice of a pose goal), :mod:`.search` (OMPL),
:mod:`.validity` (collision + certified σ_min checks), :mod:`.verify`
(verification and refinement of the timed trajectory).
"""

from .api import plan
from .search import PLANNERS

__all__ = ["PLANNERS", "plan"]
