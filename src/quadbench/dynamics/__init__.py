"""Plant models: the paper's small-angle Euler model, the full rigid body, the mixer."""

from .mixer import mix, unmix
from .paper import paper_dynamics
from .rigid_body import full_dynamics, full_state_from_paper, paper_state_from_full

__all__ = [
    "full_dynamics",
    "full_state_from_paper",
    "mix",
    "paper_dynamics",
    "paper_state_from_full",
    "unmix",
]
