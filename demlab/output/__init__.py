"""Outputs for the tools people already use: ParaView (VTK series, vtk.py) and OVITO or LAMMPS
(text dumps, dump.py). Both read one `Frame` per kept frame (frame.py)."""
from .frame import Frame
from .dump import DumpWriter
from .vtk import VTKSeries

__all__ = ["Frame", "DumpWriter", "VTKSeries"]
