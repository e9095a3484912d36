"""Fin numbering of the "+" tail and the mixing of its four fins into pitch, yaw and roll.

Numbering (seen from behind, geometry frame of `prahv_jax._geometry._mesh`, azimuth phi from +y
towards +z, order of `prahv_jax._geometry._fins.FIN_AZIMUTHS`):

    fin 1 (index 0): right,  +y (phi = 0)        fin 2 (index 1): top,    +z (phi = 90 deg)
    fin 3 (index 2): left,   -y (phi = 180 deg)  fin 4 (index 3): bottom, -z (phi = 270 deg)

Deflection of one fin: delta_k [rad] turns fin k rigidly about its own hinge line (through the
hinge point, along its outward span axis e_k = (0, cos phi_k, sin phi_k)), right-handed about
e_k. For fin 1 this is the paper's elevator rotation (trailing edge down for delta_1 > 0); all
four fins deflected by the same positive angle twist the flow one way round the body and roll it
left (Cl < 0).

Channels (SPEC section 7, Missile DATCOM body axes): a positive channel deflection adds to the
incidence its plane already gets from the flow angle, as alpha does in pitch and beta in yaw:

* pitch delta_p: fins 1 and 3 (the paper's elevator; more lift, nose-down moment),
  delta_1 = +delta_p, delta_3 = -delta_p;
* yaw delta_y: fins 2 and 4 (side force to the left, CY < 0, and nose-right yawing moment,
  Cn > 0, like positive beta), delta_2 = +delta_y, delta_4 = -delta_y;
* roll delta_r: all four, delta_k = -delta_r (positive roll command, right wing down, Cl > 0).

So, with fins = (delta_1, delta_2, delta_3, delta_4),

    fins = MIX @ (delta_p, delta_y, delta_r),   MIX = [[1, 0, -1], [0, 1, -1], [-1, 0, -1], [0, -1, -1]],

and back (least squares: exact for any mixed command)
delta_p = (delta_1 - delta_3) / 2, delta_y = (delta_2 - delta_4) / 2,
delta_r = -(delta_1 + delta_2 + delta_3 + delta_4) / 4. The fourth combination,
delta_1 - delta_2 + delta_3 - delta_4 ("squeeze"), is no channel: it gives no moment at zero
incidence, only drag. By the 90-deg symmetry of the "+" body the yaw channel is the pitch channel
turned with the body: CY_delta_y = -CN_delta_p and Cn_delta_y = -Cm_delta_p with undeflected
fins at alpha = beta = 0.

The paper's case: elevator e is fins = (e, 0, -e, 0), i.e. pitch = e, yaw = roll = 0.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, ArrayLike, Float

N_FINS: int = 4
"""Number of fins of the "+" tail."""
CHANNELS: tuple[str, ...] = ("pitch", "yaw", "roll")
"""Control channels, in the column order of `MIX`."""
MIX: np.ndarray = np.array([[1.0, 0.0, -1.0], [0.0, 1.0, -1.0], [-1.0, 0.0, -1.0], [0.0, -1.0, -1.0]])
"""Fin deflections per unit channel deflection [-], (4 fins, 3 channels)."""
UNMIX: np.ndarray = np.array([[0.5, 0.0, -0.5, 0.0], [0.0, 0.5, 0.0, -0.5], [-0.25, -0.25, -0.25, -0.25]])
"""Channel deflections per unit fin deflection [-], (3, 4): the least-squares inverse of `MIX`
(UNMIX @ MIX = I; UNMIX = pinv(MIX), written out exactly)."""


def fins_from_channels(
    pitch: Float[ArrayLike, "*batch"] = 0.0,
    yaw: Float[ArrayLike, "*batch"] = 0.0,
    roll: Float[ArrayLike, "*batch"] = 0.0,
) -> Float[Array, "*batch 4"]:
    """Fin deflections (delta_1..delta_4) [rad] of pitch, yaw and roll channel deflections [rad].

    Example:
        >>> print(fins_from_channels(0.1))  # the paper's elevator of 0.1 rad
        [ 0.1  0.  -0.1  0. ]
    """
    ch = jnp.stack(jnp.broadcast_arrays(*(jnp.asarray(x, float) for x in (pitch, yaw, roll))), axis=-1)
    return ch @ jnp.asarray(MIX.T, ch.dtype)


def channels_from_fins(fins: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3"]:
    """(pitch, yaw, roll) channel deflections [rad] of fin deflections delta_1..delta_4 [rad].

    The squeeze combination (delta_1 - delta_2 + delta_3 - delta_4) is dropped.

    Example:
        >>> print(channels_from_fins([0.1, 0.0, -0.1, 0.0]))
        [0.1 0.  0. ]
    """
    f = jnp.asarray(fins, float)
    return f @ jnp.asarray(UNMIX.T, f.dtype)


def elevator_fins(elevator: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch 4"]:
    """Fin deflections [rad] of the paper's elevator [rad]: the horizontal pair together, vertical pair fixed."""
    return fins_from_channels(pitch=elevator)
