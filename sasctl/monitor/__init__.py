"""`sasctl monitor`: follow growing audit logs and show what the robots are doing, live."""
