"""The shared kernel under every other layer: errors and checks, atomic file I/O for EXR,
PNG and GeoTIFF with one permission policy, named random streams and order statistics.

Nothing here knows about terrain, sensors or hazard; every other package may import it,
and it imports none of them.
"""
