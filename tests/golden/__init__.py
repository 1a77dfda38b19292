"""Golden files: `make golden` regenerates fixtures/golden/ from fixture logs; review the diff."""
