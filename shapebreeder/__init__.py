"""shapebreeder: breed vertex-shader deformations of 3D models with interactive GP."""

__version__ = "0.1.0"
