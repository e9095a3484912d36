"""Writing a glide solution to NetCDF (xarray, h5netcdf engine, atomic write)."""

from __future__ import annotations

import numpy as np

from .._atomic import atomic_path, check_overwrite
from .._data_integrity import CONTENT_HASH_ATTR, variables_hash
from .._source_fingerprint import source_fingerprint
from .._version import __version__


def trajectory_dataset(sol):
    """The dense trajectory of a `GlideSolution` as an `xarray.Dataset` (SI units in attrs).

    Example:
        >>> # ds = trajectory_dataset(sol); ds.altitude.attrs["units"]
    """
    import xarray as xr

    tr = sol.trajectory
    t = np.asarray(tr["time"]).ravel()
    keep = np.concatenate([[True], np.diff(t) > 0])
    units = {
        "altitude": "m", "speed": "m/s", "flight_path_angle": "rad", "alpha": "rad", "elevator": "rad",
        "heating": "W/m^2", "path": "m", "range": "m",
    }
    data = {k: ("time", np.asarray(tr[k]).ravel()[keep], {"units": u}) for k, u in units.items()}
    ds = xr.Dataset(data, coords={"time": ("time", t[keep], {"units": "s"})})
    ds["alpha_nodes"] = ("alpha_node_time", np.asarray(tr["alpha_nodes"]), {"units": "rad"})
    ds = ds.assign_coords(alpha_node_time=("alpha_node_time", np.asarray(tr["alpha_node_time"]), {"units": "s"}))
    if sol.resim is not None:
        r = sol.resim
        ds = ds.assign_coords(resim_time=("resim_time", r.time, {"units": "s"}))
        for k, u in (("altitude", "m"), ("speed", "m/s"), ("flight_path_angle", "rad"), ("alpha", "rad")):
            ds[f"resim_{k}"] = ("resim_time", np.asarray(getattr(r, k)), {"units": u})
    p = sol.transcription.problem
    ds.attrs.update(
        case=p.boundary.name, objective=p.objective, converged=int(sol.converged), final_time_s=sol.final_time,
        path_length_m=sol.path_length, range_m=sol.range, peak_heating_w_m2=sol.peak_heating,
        max_constraint_violation=sol.max_constraint_violation, iterations=sol.iterations,
        q_max_w_m2=-1.0 if p.q_max is None else float(p.q_max),
        elevator_limit_rad=-1.0 if p.elevator_limit is None else float(p.elevator_limit),
    )
    ds.attrs.update(_provenance(sol))
    return ds


def _provenance(sol) -> dict:
    """Version, vehicle, bounds and transcription settings that produced `sol` (NetCDF attrs)."""
    import json

    tr = sol.transcription
    p = tr.problem
    veh = p.vehicle
    settings = {
        "aero_model": type(veh.aero).__name__, "mass_kg": float(np.asarray(veh.mass)),
        "s_ref_m2": float(np.asarray(veh.s_ref)), "l_ref_m": float(np.asarray(veh.l_ref)),
        "atmosphere": type(veh.atmosphere).__name__, "gravity": type(veh.gravity).__name__,
        "alpha_limit_rad": float(p.alpha_limit), "ceiling_m": float(p.ceiling), "mach_max": float(p.mach_max),
        "heating_coefficient": float(p.heating_coefficient), "trim_iterations": int(p.trim_iterations),
        "n_segments": int(tr.n_segments), "intervals_per_segment": int(tr.intervals_per_segment),
        "steps_per_interval": int(tr.steps_per_interval),
    }
    return {"prahv_jax_version": __version__, "prahv_jax_source_fingerprint": source_fingerprint(),
            "creation_settings_json": json.dumps(settings, sort_keys=True)}


def save_trajectory(sol, path, *, force: bool = False, inputs: dict | None = None):
    """Write `trajectory_dataset(sol)` to `path` atomically; refuses to overwrite unless `force`.

    `inputs` (e.g. the CLI arguments) is recorded as the ``creation_inputs_json`` attribute.
    Every variable carries HDF5's fletcher32 checksum and the attribute ``content_sha256`` a hash
    of all variables (`prahv_jax._data_integrity.variables_hash`), checked when the file is read.
    """
    import json

    check_overwrite(path, force=force)
    ds = trajectory_dataset(sol)
    if inputs is not None:
        ds.attrs["creation_inputs_json"] = json.dumps(inputs, sort_keys=True, default=str)

    ds.attrs[CONTENT_HASH_ATTR] = variables_hash(ds)  # verified by readers (prahv heating --trajectory)
    encoding = {k: {"fletcher32": True} for k in ds.data_vars}
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
    return path
