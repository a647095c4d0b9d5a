"""The core math: contacts, wrenches, grasps, tasks, hulls, quality and grasp families.

Imports nothing of the rest of exgrasp except :mod:`exgrasp.errors` and :mod:`exgrasp.tol`.
"""
