"""The batch runner: a manifest of jobs, run by workers on a local pool or dask, summarised."""
