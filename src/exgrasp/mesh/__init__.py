"""Object meshes: array geometry, the ObjectMesh type, repair, loading and the built-in objects."""
