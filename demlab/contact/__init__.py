"""Contact laws, composed from sub-models as in LAMMPS' granular model.

A `ContactLaw` holds a normal model and its dashpot, and optionally a tangential model (and its
dashpot), a rolling and a cohesion model. A sub-model left as None is not compiled into the
kernels. Every sub-model declares its parameters, history, energy, stiffness and LAMMPS words next
to its force (model.py); `registry.MODELS` maps names to classes so a scene (or a student's
exercise) can name or replace any piece: a new law is one file plus one `register` line.

>>> law = ContactLaw.from_names(normal="hooke", tangential="linear_history")
>>> law.physics()
['normal', 'tangential']
"""
from .damping import CONSTANT, MASS, NONE, RESTITUTION, DampingMode, zeta_from_restitution, restitution_from_zeta
from .geometry import contact_geometry, geometry_type
from .law import ContactLaw
from .model import Param, SubModel
from .normal import LinearSpringDashpot
from .registry import MODELS, lookup, register
from .rolling import RollingSpring
from .tangential import CoulombSpring

__all__ = ["ContactLaw", "MODELS", "register", "lookup", "Param", "SubModel", "LinearSpringDashpot",
           "CoulombSpring", "RollingSpring", "DampingMode", "NONE", "RESTITUTION", "CONSTANT", "MASS",
           "zeta_from_restitution", "restitution_from_zeta", "contact_geometry", "geometry_type"]
