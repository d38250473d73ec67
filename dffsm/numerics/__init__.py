"""Compiled numerics that know nothing of robots: dense linear algebra, Lie groups, RK4.

Every function here is an allocation-free numba function over flat arrays,
called from the kernels of both loops.
"""
