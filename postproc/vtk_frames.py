"""Reading spam-run's particle frames: the particles.pvd collection and its .vtp files (VTK's
Python module, Debian's python3-vtk9)."""
import xml.etree.ElementTree as ET

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader


def frames(run):
    """(time, path) of every frame listed in RUN/particles.pvd (run: a pathlib.Path)."""
    root = ET.parse(run / "particles.pvd").getroot()
    return [(float(d.get("timestep")), run / d.get("file")) for d in root.iter("DataSet")]


def read_frame(path, array=None):
    """The positions (N x 3) of a .vtp frame, and the named per-particle array (None if absent)."""
    r = vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    out = r.GetOutput()
    points = vtk_to_numpy(out.GetPoints().GetData())
    if array is None:
        return points, None
    values = out.GetPointData().GetArray(array)
    return points, (vtk_to_numpy(values) if values is not None else None)
