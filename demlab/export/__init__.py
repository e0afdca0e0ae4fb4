"""Bridges from a demlab scene to other DEM codes (LAMMPS: `demlab.export.lammps`)."""
from .lammps import compare, export_lammps, read_lammps_dump

__all__ = ["export_lammps", "read_lammps_dump", "compare"]
