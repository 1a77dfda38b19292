"""`sasctl stats`: the paper's tables, statistical tests, figures, report and sensitivity sweeps."""
