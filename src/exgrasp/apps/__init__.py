"""Applications on top of the library: the work of each ``exgrasp`` command (regions
pipeline, quality, draw, space, pictures, schema, simulate, snap, built-in lists), the
demo, the figures and the batch runner. Plain functions; the command line is ``exgrasp.cli``."""
