"""`python -m sasctl` runs the command-line interface."""

from sasctl.cli import entry

entry()
