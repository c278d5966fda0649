"""Line-of-sight channels of the paper, eq. (6)-(8).

Every link has amplitude sqrt(rho) / distance and phase -2 pi distance / lambda (eq. 6). A link that
ends at the IRS also carries the UPA steering vector u_x (x) u_z (eq. 7-8): element
l = ix * Lz + iz (ix = 0..Lx-1 along x, iz = 0..Lz-1 along z) has the extra phase
-2 pi d (ix phi_x + iz phi_z) / lambda, with phi_x = (x - x_r) / dist and phi_z = (z - z_r) / dist
for the other node at (x, y, z) and the IRS's reference element at (x_r, y_r, z_r).
The same model serves the GN-IRS, jammer-IRS and IRS-UAV links (the paper: "the same model is adopted").

Derivations: docs/model.md.
"""

from __future__ import annotations

import numpy as np

from irs_lib.core.geometry import distance_m
from irs_lib.model.system import System


def los_channel(tx_m, rx_m, rho: float, wavelength_m: float) -> np.ndarray:
    """Scalar LoS channel sqrt(rho / d^2) exp(-j 2 pi d / lambda) (eq. 6); broadcasts (..., 3) positions."""
    d = distance_m(tx_m, rx_m)
    return np.sqrt(rho) / d * np.exp(-2j * np.pi * d / wavelength_m)


def element_indices(lx: int, lz: int) -> tuple[np.ndarray, np.ndarray]:
    """(ix, iz) of element l = ix * Lz + iz, each of shape (L,): the order of u_x (x) u_z."""
    ix, iz = np.meshgrid(np.arange(lx), np.arange(lz), indexing="ij")
    return ix.ravel(), iz.ravel()


def upa_steering(node_m, irs_m, lx: int, lz: int, spacing_m: float, wavelength_m: float) -> np.ndarray:
    """UPA steering vector u_x (x) u_z of eq. (8) towards a node; node_m (..., 3) -> (..., L) unit modulus."""
    rel = np.asarray(node_m, dtype=float) - np.asarray(irs_m, dtype=float)
    dist = distance_m(node_m, irs_m)
    k = 2.0 * np.pi * spacing_m / wavelength_m
    u_x = np.exp(-1j * k * (rel[..., 0] / dist)[..., None] * np.arange(lx))      # (..., Lx)
    u_z = np.exp(-1j * k * (rel[..., 2] / dist)[..., None] * np.arange(lz))      # (..., Lz)
    # Kronecker product per node: element l = ix * Lz + iz
    return (u_x[..., :, None] * u_z[..., None, :]).reshape(u_x.shape[:-1] + (lx * lz,))


def irs_channel(node_m, system: System) -> np.ndarray:
    """Channel between a node and the IRS elements, eq. (7): (..., 3) -> (..., L)."""
    if system.irs_m is None:
        shape = np.shape(node_m)[:-1]
        return np.zeros(shape + (0,), dtype=complex)
    scalar = los_channel(node_m, system.irs_m, system.rho, system.wavelength_m)
    steer = upa_steering(node_m, system.irs_m, system.irs_lx, system.irs_lz, system.element_spacing_m,
                         system.wavelength_m)
    return scalar[..., None] * steer
