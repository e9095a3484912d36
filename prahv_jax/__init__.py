"""prahv_jax: a differentiable JAX model of the PRAHV power-law-nose hypersonic vehicle.

Shape -> panel aerodynamics -> aero database and fit -> heating -> dynamics, trim and
linearisation -> glide trajectory optimisation, in one JAX code path. SI units and radians
inside; degrees, km and Mach only at the edges, with ``_deg`` / ``_km`` in the name.
"""

__version__ = "0.1.0"

from . import constants as constants
from . import units as units
from ._errors import PrahvError as PrahvError
from ._errors import PrahvFailure as PrahvFailure
from ._errors import PrahvInputError as PrahvInputError

# --- atmosphere and gravity ---------------------------------------------------------------
from ._atmosphere import AbstractAtmosphere as AbstractAtmosphere
from ._atmosphere import AtmosphereState as AtmosphereState
from ._atmosphere import US1976 as US1976
from ._atmosphere import geopotential_altitude as geopotential_altitude
from ._gravity import AbstractGravity as AbstractGravity
from ._gravity import ConstantGravity as ConstantGravity
from ._gravity import InverseSquareGravity as InverseSquareGravity

# --- geometry -----------------------------------------------------------------------------
from ._geometry._mesh import Mesh as Mesh
from ._geometry._mesh import Topology as Topology
from ._geometry._mesh import elevator_rotation as elevator_rotation
# (geometry section: parameters, mesh builder, quantities, io)

# --- aerodynamics -------------------------------------------------------------------------
from ._aero._model import AbstractAeroModel as AbstractAeroModel
from ._aero._model import AeroCoefficients as AeroCoefficients
from ._aero._model import Envelope as Envelope
# (aero section: pressure models, panel engine)

# --- fitted models, database, heating ----------------------------------------------------------
from ._fit._polynomial import PolynomialAeroModel as PolynomialAeroModel
from ._fit._polynomial import design_matrix as design_matrix
from ._fit._paper import paper_model as paper_model
# (database / fit / heating section)

# --- dynamics, trim, linearisation, stability --------------------------------------------
from ._dynamics import Vehicle as Vehicle
from ._dynamics import Forces as Forces
from ._dynamics import aero_forces as aero_forces
from ._dynamics import longitudinal_dynamics as longitudinal_dynamics
from ._dynamics import longitudinal_vector_field as longitudinal_vector_field
from ._dynamics import LongitudinalArgs as LongitudinalArgs
from ._dynamics import point_mass_dynamics as point_mass_dynamics
from ._dynamics import point_mass_vector_field as point_mass_vector_field
from ._dynamics import PointMassArgs as PointMassArgs
from ._trim import trim_elevator as trim_elevator
from ._trim import check_trim as check_trim
# (dynamics section: linearisation, stability)

# --- trajectory ---------------------------------------------------------------------------
# (trajectory section)

# --- design -------------------------------------------------------------------------------
# (design section)
