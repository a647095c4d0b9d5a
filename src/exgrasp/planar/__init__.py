"""The 2-D variant: planar contact models, grasps, tasks, outlines and built-in examples."""
