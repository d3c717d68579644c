"""Files: measured FRFs in, result tables, figures and run records out (atomically)."""
