"""Bonded-particle DEM in warp kernels: Model (micro-parameters), State (arrays), laws, Solver.

PFC3D-style linear contacts, parallel and contact bonds, rigid platens, central-difference
integration with Cundall local damping. float64 SI units inside the kernels.
"""
