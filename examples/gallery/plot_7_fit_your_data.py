"""
Your data: ``rigdyn fit`` on a CSV, then ``rigdyn run`` on the fitted TOML
==========================================================================

A measured record in, a scenario with its fitted parameters out. The record here is the run-up of
the drill-string's top-drive motor shipped with rigdyn (synthetic: J_t w' + c_t w = T_t from rest,
with noise; its header says how it was made); put your own file in its place. ``rigdyn fit motor``
identifies the motor inertia J_t and damping c_t with their standard errors and writes, next to a
JSON, a NetCDF file and a figure, a TOML config in the names of the Fig. 4.8 scenario; ``rigdyn run``
runs the drill-string with them. Both are the command-line tools, called here from Python
(``docs/fit.md`` has every kind of fit and the file format).
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import rigdyn


def rigdyn_command(*args):
    """Run ``rigdyn ARGS`` and show what it prints."""
    done = subprocess.run([sys.executable, "-m", "rigdyn", *map(str, args)], capture_output=True, text=True)
    print(done.stdout + done.stderr)
    done.check_returncode()


def show(png):
    """A figure that a command wrote, as a figure of this page."""
    image = plt.imread(png)
    fig, ax = plt.subplots(figsize=(image.shape[1] / 100, image.shape[0] / 100), dpi=100)
    ax.imshow(image)
    ax.set_axis_off()
    fig.subplots_adjust(0, 0, 1, 1)


folder = Path(tempfile.mkdtemp())  # everything below is written here, and deleted at the end
record = Path(rigdyn.__file__).parent / "data" / "records" / "synthetic_motor_run_up_low.csv"
mine = shutil.copy(record, folder / "my_run_up.csv")
print("".join(open(mine).readlines()[:8]))  # comments, the header 'name [unit],...', the first rows

# %%
# The fit
# -------
# ``rigdyn fit motor FILE --out DIR``: the estimates with their standard errors (and the two-point
# method of the thesis next to the least-squares fit), then the TOML it wrote.

rigdyn_command("fit", "motor", mine, "--out", folder / "fit")
print((folder / "fit" / "motor.toml").read_text())
show(folder / "fit" / "motor.png")

# %%
# The scenario with the fitted values
# -----------------------------------
# ``rigdyn run DIR/motor.toml``: Fig. 4.8's drill-string with the fitted motor. A run whose config
# changes the thesis setup is "your configuration": its numbers are reported, not compared with the
# thesis'.

rigdyn_command("run", folder / "fit" / "motor.toml", "--out", folder / "run")
show(folder / "run" / "fig4.8.png")
plt.show()
shutil.rmtree(folder)
