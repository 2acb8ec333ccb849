"""Statistics, tables, plots and the run store."""
