"""trimesh export, STL/OBJ round trip, and checked import of user meshes."""

import numpy as np
import pytest
import trimesh

from prahv_jax import FIN_ROOT, PrahvInputError, build_mesh, panel_geometry, load_mesh, mesh_properties, save_mesh, to_trimesh
from prahv_jax._geometry._mesh import BASE, BODY
from tests.helpers import assert_allclose


@pytest.fixture(scope="module")
def mesh():
    return build_mesh(resolution="coarse")


def test_to_trimesh(mesh):
    tm = to_trimesh(mesh)
    assert tm.is_watertight and tm.is_winding_consistent
    assert len(tm.faces) == len(mesh.faces)
    assert_allclose(tm.volume, mesh_properties(mesh).volume, rtol=1e-12)
    assert np.array_equal(tm.face_attributes["tag"], mesh.tags)


@pytest.mark.parametrize("suffix, rtol", [(".stl", 1e-6), (".obj", 1e-7)])  # STL stores float32
def test_round_trip(mesh, tmp_path, suffix, rtol):
    path = save_mesh(mesh, tmp_path / f"prahv{suffix}")
    back = load_mesh(path)
    q0, q1 = mesh_properties(mesh), mesh_properties(back)
    assert len(back.faces) == len(mesh.faces)
    # fin root caps become ordinary faces on import (no FIN_ROOT tag in STL/OBJ)
    root_caps = float(np.sum(np.asarray(panel_geometry(mesh).areas)[mesh.tags == FIN_ROOT]))
    assert_allclose(q1.wetted_area, float(q0.wetted_area) + root_caps, rtol=rtol)
    assert_allclose(q1.volume, q0.volume, rtol=rtol)
    assert_allclose(q1.base_area, q0.base_area, rtol=rtol)
    assert int(np.sum(back.tags == BASE)) == int(np.sum(mesh.tags == BASE))
    assert set(np.unique(back.tags)) == {BODY, BASE}


def test_save_refuses_overwrite_and_bad_suffix(mesh, tmp_path):
    path = save_mesh(mesh, tmp_path / "a.stl")
    with pytest.raises(PrahvInputError, match="already exists"):
        save_mesh(mesh, path)
    save_mesh(mesh, path, force=True)
    with pytest.raises(PrahvInputError, match="suffix"):
        save_mesh(mesh, tmp_path / "a.vtk")
    assert [p.name for p in tmp_path.iterdir()] == ["a.stl"]  # no temporary files left behind


def test_import_user_cylinder_tags_base(tmp_path):
    cyl = trimesh.creation.cylinder(radius=0.5, height=4.0, sections=48)
    cyl.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))  # axis along x
    cyl.apply_translation([5.0, 0, 0])
    cyl.export(tmp_path / "cyl.stl")
    m = load_mesh(tmp_path / "cyl.stl")
    v = np.asarray(m.vertices)
    assert_allclose([v[:, 0].min(), v[:, 0].max()], [0.0, 4.0], atol=1e-6)  # nose moved to x = 0
    base = m.tags == BASE
    assert int(base.sum()) == 48
    assert_allclose(mesh_properties(m).base_area, 0.5 * 48 * 0.25 * np.sin(2 * np.pi / 48), rtol=1e-6)


def _write(tmp_path, name, tm):
    path = tmp_path / name
    tm.export(path)
    return path


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: trimesh.Trimesh(*(lambda b: (b.vertices, b.faces[:-1]))(trimesh.creation.box()), process=False), "not watertight"),
        (lambda: (lambda b: (b.invert(), b)[1])(trimesh.creation.box()), "wound inward"),
        (
            lambda: trimesh.Trimesh(
                trimesh.creation.box().vertices,
                np.vstack([trimesh.creation.box().faces[:1, ::-1], trimesh.creation.box().faces[1:]]),
                process=False,
            ),
            "inconsistent winding",
        ),
    ],
)
def test_import_rejects_defects(tmp_path, make, match):
    path = _write(tmp_path, "bad.obj", make())
    with pytest.raises(PrahvInputError, match=match):
        load_mesh(path)


def test_import_rejects_degenerate_triangles(tmp_path):
    """A zero-area (collinear) triangle is named as such (checked before closure)."""
    box = trimesh.creation.box()
    a, b = box.faces[0][:2]
    v = np.vstack([box.vertices, 0.5 * (box.vertices[a] + box.vertices[b])])
    faces = np.vstack([box.faces, [[a, b, len(v) - 1]]])
    text = "".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in v)
    text += "".join(f"f {i + 1} {j + 1} {k + 1}\n" for i, j, k in faces)
    path = tmp_path / "degenerate.obj"
    path.write_text(text)
    with pytest.raises(PrahvInputError, match="degenerate"):
        load_mesh(path)


def test_import_rejects_unreadable_and_missing(tmp_path):
    (tmp_path / "junk.stl").write_text("this is not a mesh")
    with pytest.raises(PrahvInputError, match="junk.stl"):
        load_mesh(tmp_path / "junk.stl")
    with pytest.raises(PrahvInputError, match="does not exist"):
        load_mesh(tmp_path / "missing.stl")
    (tmp_path / "x.vtk").write_text("")
    with pytest.raises(PrahvInputError, match="suffix"):
        load_mesh(tmp_path / "x.vtk")
