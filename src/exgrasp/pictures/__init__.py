"""Pictures: the numpy renderer, glb export, the HTML viewer and the planar plots."""
