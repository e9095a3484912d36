"""API docs (issue 7): every public name has a docstring, physical arguments have units in
brackets, public functions show an example, and docs/api.md can be generated from them."""

import importlib.util
import inspect
from pathlib import Path

import prahv_jax

ROOT = Path(__file__).resolve().parents[1]

PHYSICAL_ARGUMENT_PARTS = (
    "altitude", "alpha", "elevator", "speed", "velocity", "mass", "inertia", "s_ref", "l_ref", "density",
    "radius", "temperature", "x_cg", "z_cg", "_deg", "_km", "_m2", "_kg", "_w_m2", "q_max", "x0", "u0",
)
"""Argument-name fragments that mean a dimensional quantity: the docstring must give units ``[...]``."""

UNIT_EXEMPT = {
    "Linearization": "its units follow its `units` field (si / paper / deg), tabulated in the module docstring",
}
"""Public callables with physical arguments whose docstring is exempt from the "[" rule, and why."""

EXAMPLE_MISSING_KNOWN = {
    "check_trim", "cross_validated_rms", "design_matrix", "elevator_rotation", "fitted_panel_model",
    "geometry_drivers", "geopotential_altitude", "longitudinal_vector_field", "make_grid", "model_chunk_evaluator",
    "panel_chunk_evaluator", "point_mass_vector_field", "regress_statistics", "save_mat", "save_netcdf",
    "save_trajectory", "solution_summary",
}
"""Public functions without an ``Example:`` section when this test was written (documentation debt of
their modules). The test fails for any *other* public function without one; shrink this set as
examples are added."""


def _public():
    for name in dir(prahv_jax):
        if name.startswith("_"):
            continue
        obj = getattr(prahv_jax, name)
        if inspect.ismodule(obj) or not callable(obj):
            continue
        yield name, obj


def _params(obj) -> list[str]:
    try:
        return list(inspect.signature(obj).parameters)
    except (TypeError, ValueError):
        return []


def test_every_public_callable_has_a_docstring():
    missing = []
    for name, obj in _public():
        doc = inspect.getdoc(obj)
        if not doc or len(doc.strip()) < 10:
            missing.append(name)
    assert not missing, f"public names without a docstring: {missing}"


def test_public_methods_of_public_classes_have_docstrings():
    missing = []
    for name, obj in _public():
        if not inspect.isclass(obj):
            continue
        for attr, member in vars(obj).items():
            if attr.startswith("_") or not inspect.isfunction(member):
                continue
            if not inspect.getdoc(member):
                missing.append(f"{name}.{attr}")
    assert not missing, f"public methods without a docstring: {missing}"


def test_physical_arguments_have_units_in_brackets():
    missing = []
    for name, obj in _public():
        if name in UNIT_EXEMPT or issubclass(type(obj), type) and issubclass(obj, BaseException):
            continue
        physical = [p for p in _params(obj) if any(part in p for part in PHYSICAL_ARGUMENT_PARTS)]
        doc = inspect.getdoc(obj) or ""
        if inspect.isclass(obj):
            doc += "\n" + "\n".join(inspect.getdoc(m) or "" for m in vars(obj).values() if inspect.isfunction(m))
        if physical and "[" not in doc:
            missing.append(f"{name}({', '.join(physical)})")
    assert not missing, f"docstrings without units in brackets for physical arguments: {missing}"


def test_public_functions_show_an_example():
    missing = sorted(
        name for name, obj in _public()
        if inspect.isfunction(obj) and "Example" not in (inspect.getdoc(obj) or "") and name not in EXAMPLE_MISSING_KNOWN
    )
    assert not missing, f"public functions without an 'Example:' section: {missing}"


def test_api_reference_renders_every_public_name(tmp_path):
    spec = importlib.util.spec_from_file_location("gen_api_docs", ROOT / "scripts" / "gen_api_docs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "api.md"
    assert mod.main(["--out", str(out)]) == 0
    text = out.read_text()
    exported = [n for _, names in mod.public_sections((ROOT / "prahv_jax" / "__init__.py").read_text()) for n in names]
    missing = [n for n in exported if f"### `{n}`" not in text]
    assert not missing, f"docs/api.md lacks {missing}"
    assert (ROOT / "docs" / "api.md").is_file(), "run python scripts/gen_api_docs.py"
