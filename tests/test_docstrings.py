"""Every public name of prahv_jax has a docstring (issue 7: API docs)."""

import inspect

import prahv_jax


def _public_names():
    return [n for n in dir(prahv_jax) if not n.startswith("_")]


def test_every_public_callable_has_a_docstring():
    missing = []
    for name in _public_names():
        obj = getattr(prahv_jax, name)
        if inspect.ismodule(obj):
            continue
        if callable(obj):
            doc = inspect.getdoc(obj)
            if not doc or len(doc.strip()) < 10:
                missing.append(name)
    assert not missing, f"public names without a docstring: {missing}"


def test_public_methods_of_public_classes_have_docstrings():
    missing = []
    for name in _public_names():
        obj = getattr(prahv_jax, name)
        if not inspect.isclass(obj):
            continue
        for attr, member in vars(obj).items():
            if attr.startswith("_") or not inspect.isfunction(member):
                continue
            if not inspect.getdoc(member):
                missing.append(f"{name}.{attr}")
    assert not missing, f"public methods without a docstring: {missing}"
