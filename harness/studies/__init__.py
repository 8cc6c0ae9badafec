"""Studies: campaigns of runs, where they run (a pool, Dask), their results, tuning."""
