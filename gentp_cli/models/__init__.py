"""Learned models of gentp (Sec. III of the paper): the representation (f_enc, f_syb, f_seg),
the spatially-grounded transition model (f_aff, f_trans) and the DAF baseline.

Model code never imports rerun or the data reader: inputs are plain tensors (see
:mod:`gentp_cli.models.observation`). The planner depends only on :mod:`.protocol`.
"""

from .daf import DAFModel
from .protocol import TransitionModel
from .representation import Representation
from .transition import GroundedTransition

__all__ = ["Representation", "GroundedTransition", "DAFModel", "TransitionModel"]
