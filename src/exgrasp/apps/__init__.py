"""Applications on top of the library: the regions pipeline, the demo, the figures and the batch runner."""
