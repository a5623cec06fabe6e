"""wig-gym: Gymnasium environments for the longitudinal flight of a WIG vehicle."""

__version__ = "0.1.0"
