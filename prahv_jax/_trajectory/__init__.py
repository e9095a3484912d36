"""Glide trajectory optimisation (paper Eq. 13, Table 3): problem, multiple shooting, solver, checks."""
