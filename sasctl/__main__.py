"""`python -m sasctl` runs the command-line interface."""

from sasctl.console import entry

entry()
