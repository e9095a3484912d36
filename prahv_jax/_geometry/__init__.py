"""Geometry: parameters, profile, fins, mesh assembly, mesh quantities and trimesh I/O."""
