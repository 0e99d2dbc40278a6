"""The record reader: units to SI at the edge, and every malformed file refused with a one-line error."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from rigdyn.errors import ConfigError
from rigdyn.identify.records import cut_window, read_record, require, sha256

RECORDS = resources.files("rigdyn.data") / "records"


def write(tmp_path: Path, text: str, name: str = "r.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_csv_time_series_is_converted_to_si_with_units_and_provenance(tmp_path):
    path = write(tmp_path, "# a run-up, seed 1\n# second line\ntime [ms],motor_speed [rpm],command [%],tob [kN m]\n"
                           "0,0,-2,0.001\n10,30,-2.5,0.002\n20,60,-3,0.003\n")
    ds = read_record(path)
    assert list(ds.coords) == ["time"] and ds.attrs["kind"] == "time series"
    assert np.allclose(ds["time"], [0.0, 0.01, 0.02]) and ds["time"].attrs["units"] == "s"
    assert np.allclose(ds["motor_speed"], [0.0, math.pi, 2 * math.pi])  # 30 rpm = pi rad/s
    assert ds["motor_speed"].attrs == {"units": "rad/s", "source_unit": "rpm", "long_name": "motor speed"}
    assert np.allclose(ds["command"], [-0.02, -0.025, -0.03]) and ds["command"].attrs["units"] == "1"
    assert np.allclose(ds["tob"], [1.0, 2.0, 3.0]) and ds["tob"].attrs["units"] == "N m"
    assert ds.attrs["comments"] == "a run-up, seed 1\nsecond line"
    assert ds.attrs["sha256"] == sha256(path) and len(ds.attrs["sha256"]) == 64


def test_a_table_has_a_row_dimension_and_unit_spellings_are_read(tmp_path):
    ds = read_record(write(tmp_path, "bit_speed [rev/min],tob [Nm],wob [kN],angle [deg],x [mm]\n60,1,2,180,5\n"
                                     "30,2,3,90,6\n"))
    assert ds.sizes == {"row": 2} and list(ds["row"].values) == [1, 2] and ds.attrs["kind"] == "table"
    assert np.allclose(ds["bit_speed"], [2 * math.pi, math.pi]) and np.allclose(ds["wob"], [2000, 3000])
    assert np.allclose(ds["angle"], [math.pi, math.pi / 2]) and np.allclose(ds["x"], [0.005, 0.006])
    assert ds["tob"].attrs["units"] == "N m"


def test_netcdf_with_units_attributes(tmp_path):
    src = xr.Dataset({"motor_speed": ("time", [0.0, 60.0, 120.0], {"units": "rpm"})},
                     coords={"time": ("time", [0.0, 0.5, 1.0], {"units": "s"})})
    src.to_netcdf(tmp_path / "r.nc", engine="h5netcdf")
    ds = read_record(tmp_path / "r.nc")
    assert np.allclose(ds["motor_speed"], [0.0, 2 * math.pi, 4 * math.pi]) and "time" in ds.coords
    src["motor_speed"].attrs = {}
    src.to_netcdf(tmp_path / "bad.nc", engine="h5netcdf")
    with pytest.raises(ConfigError, match="bad.nc: variable motor_speed: got 'no units attribute'"):
        read_record(tmp_path / "bad.nc")


@pytest.mark.parametrize("text, message", [
    ("time,speed [rad/s]\n0,1\n1,2\n", "r.csv: line 1: column 'time': got 'no unit'"),
    ("time [s],speed []\n0,1\n1,2\n", "column speed: got 'an empty unit []'"),
    ("time [s],speed [furlong/fortnight]\n0,1\n1,2\n", "column speed [unit]: got 'furlong/fortnight'"),
    ("time [s],speed [MV]\n0,1\n1,2\n", "got 'MV'"),  # not mV: case is not guessed
    ("time [s],speed [rad/s]\n0,1\n1,nan\n", "line 3: column speed: got 'nan'; allowed: a finite number"),
    ("time [s],speed [rad/s]\n0,1\n1,\n", "line 3: column speed: got 'an empty cell'"),
    ("time [s],speed [rad/s]\n0,1\n1,fast\n", "line 3: column speed: got 'fast'"),
    ("time [s],speed [rad/s]\n0,1\n1,2,3\n", "line 3: got '3 cells'; allowed: 2, one per column"),
    ("time [s],speed [rad/s]\n0,1\n0,2\n", "column time: sample 2: got '0 s (repeats)'"),
    ("time [s],speed [rad/s]\n0,1\n2,2\n1,3\n", "column time: sample 3: got '1 s (goes back)'"),
    ("time [rad],speed [rad/s]\n0,1\n1,2\n", "column time: got 'rad'; allowed: a unit of time"),
    ("time [s],time [s]\n0,1\n", "column 'time' twice"),
    ("# only comments\n", "got 'no header'"),
    ("time [s],speed [rad/s]\n", "got 'a header and no rows'"),
])
def test_malformed_files_are_refused_naming_file_column_and_line(tmp_path, text, message):
    with pytest.raises(ConfigError) as error:
        read_record(write(tmp_path, text))
    assert message in str(error.value) and "\n" not in str(error.value)


def test_unknown_suffix_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="a .csv or .nc file"):
        read_record(write(tmp_path, "x", name="r.xlsx"))
    with pytest.raises(ConfigError, match="no such file"):
        read_record(tmp_path / "absent.csv")


def test_require_names_the_missing_column_and_the_wrong_quantity(tmp_path):
    ds = read_record(write(tmp_path, "time [s],speed [rpm],tob [rpm]\n0,1,1\n1,2,2\n"))
    with pytest.raises(ConfigError, match="column motor_speed: got 'missing'.*the file has: speed, tob"):
        require(ds, {"motor_speed": "rad/s"})
    with pytest.raises(ConfigError, match=r"column tob: got 'rpm'; allowed: a unit of a torque \(N m"):
        require(ds, {"tob": "N m"})
    with pytest.raises(ConfigError, match="got '2 samples'; allowed: at least 8"):
        require(ds, {"speed": "rad/s"}, minimum=8)
    with pytest.raises(ConfigError, match="a table of rows"):
        require(ds, {}, time_series=False)


def test_cut_window_checks_the_record_covers_it(tmp_path):
    ds = read_record(write(tmp_path, "time [s],x [m]\n" + "".join(f"{i},{i}\n" for i in range(11))))
    assert cut_window(ds, (2.0, 5.0), 3).sizes["time"] == 4
    with pytest.raises(ConfigError, match="a window inside the record r.csv, which runs from 0 to 10 s"):
        cut_window(ds, (2.0, 50.0), 3)
    with pytest.raises(ConfigError, match=r"got '2 to 3 s \(2 samples\)'"):
        cut_window(ds, (2.0, 3.0), 8)
    with pytest.raises(ConfigError, match="START < END"):
        cut_window(ds, (5.0, 2.0), 3)


def test_every_packaged_record_reads():
    names = sorted(p.name for p in RECORDS.iterdir() if p.name.endswith(".csv"))
    assert {"table_3_1_torque_law.csv", "table_3_2_torque_law.csv", "table_3_3_curves.csv",
            "table_4_1_motor_torque.csv", "synthetic_delay_low.csv", "synthetic_free_decay_high.csv"} <= set(names)
    for name in names:
        ds = read_record(Path(str(RECORDS / name)))
        assert all(v.attrs["units"] for v in ds.variables.values())
        if name.startswith("synthetic"):
            assert "truth:" in ds.attrs["comments"] and "seed = " in ds.attrs["comments"]
