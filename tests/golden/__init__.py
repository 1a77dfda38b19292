"""Golden files: `make golden` regenerates fixtures/golden/ from the fixture logs."""
