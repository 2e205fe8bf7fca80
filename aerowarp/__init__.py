"""aerowarp: silica-aerogel mechanics with DLCA structures and bonded-particle DEM in warp.

Units are SI at every boundary (files, CLI, API): metres, pascals, newtons, kilograms, seconds.
"""

__version__ = "0.5.0"
