"""Numba kernels of the filament model: forces, flow, right-hand side, Jacobian."""
