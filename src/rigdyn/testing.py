"""Checks a scenario's output must pass, shared by the tests of every rig (and usable by a user's own)."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from rigdyn.scenarios.base import check_dataset


def assert_dataset_roundtrips(ds: xr.Dataset, folder: Path) -> None:
    """``ds`` follows the output conventions (units, long names, provenance) and survives NetCDF."""
    check_dataset(ds)
    path = Path(folder) / "roundtrip.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as saved:
        xr.testing.assert_allclose(saved.load(), ds)
