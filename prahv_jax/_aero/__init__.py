"""Aerodynamics: the aero-model interface, pressure models and the panel engine."""
