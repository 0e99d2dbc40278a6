"""python -m rigdyn: the command line (same as the ``rigdyn`` script)."""

from rigdyn.cli import main

if __name__ == "__main__":
    main()
