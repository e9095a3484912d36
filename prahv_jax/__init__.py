"""prahv_jax: a differentiable JAX model of the PRAHV power-law-nose hypersonic vehicle.

Shape -> panel aerodynamics -> aero database and fit -> heating -> dynamics, trim and
linearisation -> glide trajectory optimisation, in one JAX code path. SI units and radians
inside; degrees, km and Mach only at the edges, with ``_deg`` / ``_km`` in the name.

Every public name is importable from here (``prahv_jax.solve_glide``) and from its sub-namespace
(``prahv_jax.trajectory.solve_glide``, ``prahv_jax.aero.PanelAeroModel``, ...). Names are loaded
on first use (PEP 562 ``__getattr__`` over `_PUBLIC`), so ``import prahv_jax`` costs little more
than ``import jax`` and a command imports only what it needs. To add a public name, add one
``"Name": ".module"`` line to its namespace in `_PUBLIC` (docs/architecture.md).
"""

from __future__ import annotations

import importlib as _importlib

from . import constants as constants
from . import units as units
from ._errors import PrahvError as PrahvError
from ._errors import PrahvFailure as PrahvFailure
from ._errors import PrahvInputError as PrahvInputError
from ._namespace import load_public as _load_public
from ._version import __version__ as __version__

_PUBLIC: dict[str, dict[str, str]] = {
    # --- atmosphere and gravity ---
    "environment": {
        "AbstractAtmosphere": "._atmosphere",
        "AtmosphereState": "._atmosphere",
        "US1976": "._atmosphere",
        "SmoothUS1976": "._atmosphere",
        "geopotential_altitude": "._atmosphere",
        "AbstractGravity": "._gravity",
        "ConstantGravity": "._gravity",
        "InverseSquareGravity": "._gravity",
    },
    # --- geometry ---
    "geometry": {
        "Mesh": "._geometry._mesh",
        "Topology": "._geometry._mesh",
        "elevator_rotation": "._geometry._mesh",
        "FIN_ROOT": "._geometry._mesh",
        "GeometryParams": "._geometry._parameters",
        "profile_radius": "._geometry._profile",
        "nose_shape": "._geometry._profile",
        "body_reference": "._geometry._profile",
        "fin_reference": "._geometry._fins",
        "Resolution": "._geometry._assembly",
        "resolution_preset": "._geometry._assembly",
        "build_mesh": "._geometry._assembly",
        "PanelGeometry": "._geometry._quantities",
        "MeshProperties": "._geometry._quantities",
        "triangle_geometry": "._geometry._quantities",
        "panel_geometry": "._geometry._quantities",
        "mesh_properties": "._geometry._quantities",
        "to_trimesh": "._geometry._io",
        "save_mesh": "._geometry._io",
        "load_mesh": "._geometry._io",
        # (mass properties from the mesh, issue 14)
        "MassProperties": "._geometry._mass_properties",
        "AbstractMassModel": "._geometry._mass_properties",
        "UniformSolid": "._geometry._mass_properties",
        "UniformShell": "._geometry._mass_properties",
        "PointMasses": "._geometry._mass_properties",
        "CompositeMass": "._geometry._mass_properties",
        "mass_properties": "._geometry._mass_properties",
        "combine_mass_properties": "._geometry._mass_properties",
        "to_body_axes": "._geometry._mass_properties",
    },
    # --- aerodynamics ---
    "aero": {
        "AbstractAeroModel": "._aero._model",
        "AeroCoefficients": "._aero._model",
        "Envelope": "._aero._model",
        "AbstractPressureModel": "._aero._pressure",
        "DahlemBuck": "._aero._pressure",
        "ModifiedNewtonian": "._aero._pressure",
        "Newtonian": "._aero._pressure",
        "TangentCone": "._aero._pressure",
        "pressure_model_from_name": "._aero._pressure",
        "stagnation_pressure_coefficient": "._aero._pressure",
        # (aero fidelity, issue 17: exact pressure methods per component, compressible friction)
        "SmoothDahlemBuck": "._aero._pressure",
        "TangentWedge": "._aero._oblique_shock",
        "PrandtlMeyer": "._aero._prandtl_meyer",
        "TaylorMaccollCone": "._aero._taylor_maccoll",
        "ComponentPressureModel": "._aero._component_methods",
        "pressure_model_from_spec": "._aero._component_methods",
        "FrictionModel": "._aero._compressible_friction",
        "base_pressure_coefficient": "._aero._base_drag",
        "base_drag_coefficient": "._aero._base_drag",
        "reynolds_number": "._aero._friction",
        "skin_friction_coefficient": "._aero._friction",
        "friction_drag_coefficient": "._aero._friction",
        "PanelCoefficients": "._aero._coefficients",
        "PanelAeroModel": "._aero._panel_model",
        "panel_coefficients": "._aero._panel_batch",
        "panel_grid": "._aero._panel_batch",
        # (6-DOF aero: sideslip, body rates, four fins; derivatives by autodiff)
        "SixDofCoefficients": "._aero._six_dof",
        "fins_from_channels": "._aero._fin_mixing",
        "channels_from_fins": "._aero._fin_mixing",
        "stability_derivatives": "._aero._derivatives",
    },
    # --- aero database ---
    "database": {
        "SweepGrid": "._database",
        "grid_by_name": "._database",
        "make_grid": "._database",
        "run_sweep": "._database",
        "model_chunk_evaluator": "._database",
        "panel_chunk_evaluator": "._database",
        "load_database": "._database",
        "save_netcdf": "._database",
        "save_mat": "._database",
        # (6-DOF lookup tables, issue 14)
        "SixDofGrid": "._database._six_dof_tables",
        "make_six_dof_grid": "._database._six_dof_tables",
        "six_dof_tables": "._database._six_dof_tables",
        "six_dof_layout": "._database._six_dof_tables",
        "PanelSixDofEvaluator": "._database._six_dof_tables",
        "interpolate_six_dof": "._database._six_dof_lookup",
        "interpolate_table": "._database._six_dof_lookup",
        "save_six_dof_mat": "._database._six_dof_files",
        "save_six_dof_netcdf": "._database._six_dof_files",
        "load_six_dof_database": "._database._six_dof_files",
    },
    # --- fitted models ---
    "fit": {
        "PolynomialAeroModel": "._fit._polynomial",
        "design_matrix": "._fit._polynomial",
        "paper_model": "._fit._paper",
        "FitResult": "._fit._least_squares",
        "FittedModels": "._fit._database_fit",
        "fit_basis": "._fit._least_squares",
        "fit_database": "._fit._database_fit",
        "regress_statistics": "._fit._least_squares",
        "SelectionResult": "._fit._basis_selection",
        "candidate_basis": "._fit._basis_selection",
        "cross_validated_rms": "._fit._basis_selection",
        "select_basis": "._fit._basis_selection",
        "compare_with_paper": "._fit._comparison",
        "reference_factors": "._fit._comparison",
        "geometry_drivers": "._fit._comparison",
        "aero_model_by_name": "._model_resolver",
        "fitted_panel_model": "._models",
        # (fitted 6-DOF model, issue 14)
        "SixDofFittedModel": "._fit._six_dof",
        "SixDofFit": "._fit._six_dof",
        "fit_six_dof": "._fit._six_dof",
        "check_mirror_symmetry": "._fit._six_dof",
    },
    # --- heating ---
    "heating": {
        "FlightCorridor": "._heating",
        "HeatingFit": "._heating",
        "fit_heating_coefficient": "._heating",
        "heating_map": "._heating",
        "heating_rate_from_density": "._heating",
        "paper_heating_rate": "._heating",
        "sutton_graves_coefficient": "._heating",
        "sutton_graves_heating_rate": "._heating",
        # (surface heating, issue 17)
        "fay_riddell_heating": "._surface_heating",
        "surface_heating": "._surface_heating",
    },
    # --- dynamics, trim, linearisation, stability ---
    "dynamics": {
        "Vehicle": "._dynamics",
        "Forces": "._dynamics",
        "aero_forces": "._dynamics",
        "longitudinal_dynamics": "._dynamics",
        "longitudinal_vector_field": "._dynamics",
        "LongitudinalArgs": "._dynamics",
        "point_mass_dynamics": "._dynamics",
        "point_mass_vector_field": "._dynamics",
        "PointMassArgs": "._dynamics",
        "trim_elevator": "._trim",
        "check_trim": "._trim",
        "check_state": "._dynamics",
        "pitch_trim": "._trim",
        "equilibrium_trim": "._equilibrium",
        "EquilibriumTrim": "._equilibrium",
        "Linearization": "._linearize",
        "linearize": "._linearize",
        "linearize_batch": "._linearize",
        "convert_units": "._linearize",
        "operating_point": "._linearize",
        "poles": "._linearize",
        "to_control": "._linearize",
        "controllability_rank": "._linearize",
        "observability_rank": "._linearize",
        "static_stability": "._stability",
        "identify_modes": "._stability",
        "participation_factors": "._stability",
        "Mode": "._stability",
    },
    # --- trajectory ---
    "trajectory": {
        "Boundary": "._trajectory._problem",
        "GlideProblem": "._trajectory._problem",
        "glide_problem": "._trajectory._problem",
        "parse_case": "._trajectory._problem",
        "TABLE3_CASES": "._trajectory._problem",
        "Transcription": "._trajectory._transcription",
        "interior_point": "._trajectory._solver",
        "autodiff_derivatives": "._trajectory._solver",
        "SolverOptions": "._trajectory._solver",
        "NLPResult": "._trajectory._solver",
        "InteriorPoint": "._trajectory._interior_point",
        "NLPDerivatives": "._trajectory._interior_point",
        "RESULTS": "._trajectory._interior_point",
        "resimulate": "._trajectory._verification",
        "Resimulation": "._trajectory._verification",
        "solve_glide": "._trajectory._glide",
        "enable_compilation_cache": "._trajectory._compile_cache",
        "ProgramCache": "._trajectory._compile_cache",
        "GlideSolution": "._trajectory._glide",
        "solution_summary": "._trajectory._glide",
        "solve_by_continuation": "._trajectory._continuation",
        "solve_heating_limited": "._trajectory._continuation",
        "table3_results": "._trajectory._continuation",
        "save_trajectory": "._trajectory._io",
        # optimal-control problems as data (issue 16): generic multiple shooting, Betts' re-entry, 3-D glide
        "OptimalControlProblem": "._trajectory._ocp",
        "Variable": "._trajectory._ocp",
        "OCPGuess": "._trajectory._ocp",
        "ShootingTranscription": "._trajectory._shooting",
        "OCPSolution": "._trajectory._ocp_solve",
        "solve_ocp": "._trajectory._ocp_solve",
        "solve_ocp_batch": "._trajectory._ocp_solve",
        "solve_ocp_queue": "._trajectory._ocp_queue",
        "glide_ocp": "._trajectory._glide_ocp",
        "shuttle_reentry_problem": "._trajectory._shuttle",
        "shuttle_guess": "._trajectory._shuttle",
        "shuttle_heating": "._trajectory._shuttle",
        "spherical_point_mass_rates": "._dynamics_3d",
        "great_circle_coordinates": "._dynamics_3d",
        "glide_3d_problem": "._trajectory._glide_3d",
        "solve_glide_3d": "._trajectory._glide_3d",
        "solve_footprint": "._trajectory._glide_3d",
        "FootprintPoint": "._trajectory._glide_3d",
    },
    # --- design ---
    "design": {
        "DESIGN_PARAMETERS": "._design._gradients",
        "DesignQuantities": "._design._gradients",
        "design_vector": "._design._gradients",
        "design_geometry": "._design._gradients",
        "design_quantities": "._design._gradients",
        "design_jacobian": "._design._gradients",
        "central_difference_jacobian": "._design._gradients",
        "minimum_drag_exponent": "._design._nose",
        "compare_pressure_models": "._design._nose",
        "recover_geometry": "._design._calibrate",
        "longer_glide": "._design._glide",
        "surrogate_fit": "._design._surrogate",
        "GlideSurrogate": "._design._surrogate",
        "glide_lagrangian_gradient": "._design._glide_optimum",
        "GlideOptimum": "._design._glide_optimum",
        "GlideOptimumStudy": "._design._glide_optimum",
        "optimum_gradient_check": "._design._glide_optimum",
        "design_on_glide_optimum": "._design._glide_design_loop",
        "panel_resimulation": "._design._glide_optimum",
    },
    # --- several processes (jax.distributed) and design batches (issue 20) ---
    "cluster": {
        "Cluster": "._distributed",
        "initialize_cluster": "._distributed",
        "family_from_json": "._design._batch",
        "geometry_family": "._design._batch",
        "run_design_batch": "._design._batch",
        "monte_carlo_in_blocks": "._monte_carlo_blocks",
    },
    # --- 6-DOF flight, autopilot, closed-loop glides, Monte Carlo, tuning (issue 15) ---
    "gnc": {
        "SixDofVehicle": "._six_dof._rigid_body",
        "SixDofArgs": "._six_dof._rigid_body",
        "six_dof_vector_field": "._six_dof._rigid_body",
        "rigid_body_derivative": "._six_dof._rigid_body",
        "initial_rigid_state": "._six_dof._rigid_body",
        "flight_condition": "._six_dof._rigid_body",
        "FlatEarth": "._six_dof._earth",
        "SphericalEarth": "._six_dof._earth",
        "FirstOrderActuator": "._six_dof._actuators",
        "SecondOrderActuator": "._six_dof._actuators",
        "AbstractSixDofAero": "._six_dof._aero6",
        "PanelSixDofAero": "._six_dof._aero6",
        "panel_six_dof_aero": "._six_dof._aero6",
        "paper_six_dof_aero": "._six_dof._aero6",
        "FittedSixDofAero": "._six_dof._fitted_aero",
        "fitted_six_dof_aero": "._six_dof._fitted_aero",
        "LongitudinalSixDofView": "._six_dof._fitted_aero",
        "linearize6": "._six_dof._linearize6",
        "trim_point": "._six_dof._linearize6",
        "LqrWeights": "._six_dof._autopilot",
        "ScheduledAutopilot": "._six_dof._autopilot",
        "design_autopilot": "._six_dof._autopilot",
        "loop_margins": "._six_dof._autopilot",
        "step_responses": "._six_dof._autopilot",
        "GlidePlan": "._six_dof._closed_loop",
        "make_plan": "._six_dof._closed_loop",
        "TrackingGuidance": "._six_dof._closed_loop",
        "ClosedLoop": "._six_dof._closed_loop",
        "closed_loop_vector_field": "._six_dof._closed_loop",
        "initial_closed_loop_state": "._six_dof._closed_loop",
        "simulate": "._six_dof._closed_loop",
        "glide_vehicle": "._six_dof._vehicle",
        "nominal_closed_loop": "._six_dof._vehicle",
        "glide_plan": "._six_dof._workflow",
        "Dispersions": "._six_dof._monte_carlo",
        "draw_dispersions": "._six_dof._monte_carlo",
        "run_monte_carlo": "._six_dof._monte_carlo",
        "shard_runs": "._six_dof._monte_carlo",
        "summarize": "._six_dof._monte_carlo",
        "save_monte_carlo": "._six_dof._monte_carlo",
        "TuningWeights": "._six_dof._tuning",
        "tune_autopilot": "._six_dof._tuning",
    },
    # --- reproduction of the paper ---
    "reproduction": {
        "eq12_rows": "._reproduce._paper_eq12",
        "eq12_summary": "._reproduce._paper_eq12",
        "eq12_linearization": "._reproduce._paper_reading",
        "paper_reading_linearization": "._reproduce._paper_reading",
        "altitude_in_metres": "._reproduce._paper_reading",
        "FrozenAtmosphere": "._reproduce._paper_reading",
        "reproduce": "._reproduce._pipeline",
    },
}
"""Public names by sub-namespace: name -> module (relative to this package) that defines it."""

# --- error boundary (issue 19) ---
# These public functions raise PrahvInputError for bad input, never a raw ValueError / TypeError /
# MemoryError (prahv_jax/_boundary.py; JAX's tracing errors and the project's own pass unchanged):
# they are wrapped by `_boundary.public_function` when they are first loaded.
_BOUNDARY: frozenset[str] = frozenset((
    "geopotential_altitude", "resolution_preset", "build_mesh", "triangle_geometry", "panel_geometry", "mesh_properties",
    "to_trimesh", "save_mesh", "load_mesh", "pressure_model_from_name", "panel_coefficients", "panel_grid",
    "design_matrix", "grid_by_name", "make_grid", "run_sweep", "load_database", "save_netcdf", "save_mat",
    "fit_basis", "fit_database", "select_basis", "compare_with_paper", "fit_heating_coefficient", "heating_map",
    "heating_rate_from_density", "paper_heating_rate", "sutton_graves_coefficient", "sutton_graves_heating_rate",
    "aero_model_by_name", "fitted_panel_model", "check_trim", "pitch_trim", "equilibrium_trim", "linearize",
    "linearize_batch", "operating_point", "poles", "static_stability", "identify_modes", "glide_problem", "parse_case",
    "solve_glide", "solve_by_continuation", "save_trajectory", "minimum_drag_exponent", "recover_geometry",
    "longer_glide", "reproduce",
    "mass_properties", "combine_mass_properties", "to_body_axes", "make_six_dof_grid", "six_dof_tables",
    "interpolate_six_dof", "interpolate_table", "save_six_dof_mat", "save_six_dof_netcdf", "load_six_dof_database",
    "fit_six_dof", "check_mirror_symmetry",
))

_NAMESPACES: tuple[str, ...] = tuple(_PUBLIC)
_LOCATION: dict[str, str] = {name: module for names in _PUBLIC.values() for name, module in names.items()}


def __getattr__(name: str):
    if name in _LOCATION:
        return _load_public(name, _LOCATION, globals(), boundary=_BOUNDARY)
    if name in _NAMESPACES:
        return _importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LOCATION) | set(_NAMESPACES))


__all__ = ["constants", "units", "PrahvError", "PrahvFailure", "PrahvInputError", "__version__", *_LOCATION]
