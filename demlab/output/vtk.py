"""ParaView time series: one VTK XML file per frame and kind, and a `.pvd` collection of times.

    from demlab.output import VTKSeries
    with Simulation(scene) as sim, VTKSeries("out/vtk") as vtk:
        vtk.add(sim)                       # the initial frame
        sim.run(callback=vtk.add)          # one frame every output_every steps

`demlab run scene.toml --out DIR --vtk` does the same into DIR/vtk/. The folder then holds

    grains.pvd     grains_NNNNNN.vtu    grains as points (vertex cells)
    contacts.pvd   contacts_NNNNNN.vtu  contacts (force chains) as lines between centres, and
                                        from a centre to the touching point of a wall
    walls.pvd      walls_NNNNNN.vtu     walls as lines (an infinite line cut to the scene's box)

Open a `.pvd` in ParaView (or VisIt); its time steps are the frames' simulated times. Grain
arrays: radius, diameter, mass, velocity (3), angular_velocity (omega_z), contact_count, id
(input index), fixed, plus any user array. Contact arrays (per line): normal_force (> 0 in
compression), tangential_force, normal (unit, first end to second), force (on the second end by
the first: normal_force n - tangential_force t), first, second (grain; -1 - w for wall w), kind
(0 grain-grain, 1 grain-wall). 2D vectors are written with z = 0.

The files are written by meshio (an optional extra: `pip install demlab[vtk]`): pure Python on
numpy, widely used for mesh exchange, and it writes the VTU format (zlib-compressed binary)
that ParaView reads natively, empty sets included (a frame before the first contact). meshio
writes datasets, not collections: the `.pvd` index is a short XML list of (time, file) written
here with the standard library.
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np

from ..errors import SceneError
from .frame import Frame, wall_contact_point, wall_polyline

KINDS = ("grains", "contacts", "walls")


def require_meshio():
    try:
        import meshio
    except ImportError:
        raise SceneError("VTK output needs meshio; fix: pip install 'demlab[vtk]' (or pip install meshio)") from None
    return meshio


def _xyz(a) -> np.ndarray:
    """(k, 2) -> (k, 3) with z = 0 (ParaView's vectors and points are 3D)."""
    a = np.asarray(a, float)
    a = a.reshape(len(a), -1) if a.size else a.reshape(len(a), 2)
    return np.ascontiguousarray(np.concatenate([a, np.zeros((len(a), 3 - a.shape[1]))], 1)) if a.shape[1] < 3 else a


class VTKSeries:
    """Writes frames into `folder` (created); `close()` (or the end of a with block) writes the
    .pvd collections. `add(sim_or_frame, point_data=None)`: point_data maps a name to a per-grain
    array, (n,) scalars or (n, 2) / (n, 3) vectors, in input order."""

    def __init__(self, folder: str, resume_at: float | None = None):
        """resume_at: a resumed run's time; the series already in `folder` keeps its frames
        before that time (later ones are dropped) and goes on from there."""
        self.folder = str(folder)
        os.makedirs(self.folder, exist_ok=True)
        self.meshio = require_meshio()
        self.entries = {kind: [] for kind in KINDS}    # kind -> [(t, file name)]
        self._bounds = None
        if resume_at is not None:
            for kind in KINDS:
                self.entries[kind] = [e for e in read_pvd(os.path.join(self.folder, f"{kind}.pvd")) if e[0] < resume_at]

    # a Simulation callback: vtk.add(sim)
    def add(self, source, point_data: dict | None = None) -> None:
        frame = source if isinstance(source, Frame) else Frame.of(source)
        self._write("grains", frame.t, self._grains(frame, point_data or {}))
        self._write("contacts", frame.t, self._contacts(frame))
        if frame.walls:
            if self._bounds is None:        # infinite lines keep one length over the series
                self._bounds = frame.bounds()
            self._write("walls", frame.t, self._walls(frame))

    def _write(self, kind, t, mesh):
        name = f"{kind}_{len(self.entries[kind]):06d}.vtu"
        self.meshio.write(os.path.join(self.folder, name), mesh, file_format="vtu")
        self.entries[kind].append((float(t), name))

    def _grains(self, f: Frame, extra: dict):
        n = f.n
        data = dict(radius=f.r, diameter=2.0 * f.r, velocity=_xyz(f.v), angular_velocity=np.asarray(f.omega, float),
                    contact_count=f.contact_count(), id=np.arange(n, dtype=np.int64))
        if f.m is not None:
            data["mass"] = np.asarray(f.m, float)
        if f.fixed is not None:
            data["fixed"] = np.asarray(f.fixed, np.int64)
        for name, a in extra.items():
            a = np.asarray(a)
            if a.shape[:1] != (n,) or a.ndim > 2 or (a.ndim == 2 and a.shape[1] not in (2, 3)):
                raise SceneError(f"VTK point_data[{name!r}] has shape {a.shape}; fix: one value or one 2- or "
                                 f"3-vector per grain, shape ({n},), ({n}, 2) or ({n}, 3)")
            if name in data:
                raise SceneError(f"VTK point_data[{name!r}]: the name is taken by a built-in array; fix: rename it")
            data[name] = _xyz(a) if a.ndim == 2 else a.astype(float if a.dtype.kind == "f" else np.int64)
        return self.meshio.Mesh(_xyz(f.x), [("vertex", np.arange(n, dtype=np.int64)[:, None])],
                                point_data={k: np.ascontiguousarray(v) for k, v in data.items()})

    def _contacts(self, f: Frame):
        # a pair's line joins its two grains' points; across a periodic boundary its second end is
        # the partner's nearest image (a point of its own), so the contact is drawn where it acts
        pairs = f.pairs.reshape(-1, 2).copy()
        partners = f.partner_points()
        across = np.flatnonzero(np.any(partners != f.x[pairs[:, 1]], axis=1))
        points = [f.x, partners[across]]
        pairs[across, 1] = f.n + np.arange(len(across))
        c = len(across)
        lines = [pairs]
        second = [f.pairs[:, 1] if len(f.pairs) else np.zeros(0, np.int64)]
        keep = []
        for k, (g, w) in enumerate(f.wall_pairs):
            p = wall_contact_point(f.walls[w], f.x[g]) if w < len(f.walls) else None
            if p is not None:
                keep.append(k)
                points.append(p[None, :])
        keep = np.asarray(keep, np.int64)
        wall_lines = np.stack([f.wall_pairs[keep, 0], f.n + c + np.arange(len(keep))], 1) if len(keep) else \
            np.zeros((0, 2), np.int64)
        lines.append(wall_lines)
        second.append(-1 - f.wall_pairs[keep, 1] if len(keep) else np.zeros(0, np.int64))
        pts = np.concatenate(points)
        cells = np.concatenate(lines).astype(np.int64)
        fn = np.concatenate([f.fn, f.wall_fn[keep] if len(keep) else np.zeros(0)])
        ft = np.concatenate([f.ft, f.wall_ft[keep] if len(keep) else np.zeros(0)])
        d = pts[cells[:, 1]] - pts[cells[:, 0]] if len(cells) else np.zeros((0, 2))
        length = np.linalg.norm(d, axis=1)
        normal = d / np.where(length > 0, length, 1.0)[:, None]
        tangent = np.stack([-normal[:, 1], normal[:, 0]], 1)
        force = fn[:, None] * normal - ft[:, None] * tangent
        kind = np.concatenate([np.zeros(len(f.pairs), np.int64), np.ones(len(keep), np.int64)])
        cell_data = dict(normal_force=fn, tangential_force=ft, normal=_xyz(normal), force=_xyz(force),
                         first=cells[:, 0].copy(), second=np.concatenate(second).astype(np.int64), kind=kind)
        return self.meshio.Mesh(_xyz(pts), [("line", cells)],
                                cell_data={k: [np.ascontiguousarray(v)] for k, v in cell_data.items()})

    def _walls(self, f: Frame):
        points, cells, index, velocity = [], [], [], []
        start = 0
        for w, wall in enumerate(f.walls):
            pts = wall_polyline(wall, self._bounds)
            if pts is None:
                continue
            points.append(pts)
            k = len(pts)
            cells.append(np.stack([np.arange(start, start + k - 1), np.arange(start + 1, start + k)], 1))
            index += [w] * (k - 1)
            velocity += [np.asarray(getattr(wall, "velocity", np.zeros(2)), float)] * (k - 1)
            start += k
        pts = np.concatenate(points) if points else np.zeros((0, 2))
        lines = np.concatenate(cells).astype(np.int64) if cells else np.zeros((0, 2), np.int64)
        vel = np.array(velocity).reshape(-1, 2)
        return self.meshio.Mesh(_xyz(pts), [("line", lines)],
                                cell_data={"wall": [np.asarray(index, np.int64)], "velocity": [_xyz(vel)]})

    def close(self) -> list[str]:
        """Write the .pvd collections (one per kind that has frames); returns their paths."""
        paths = []
        for kind, entries in self.entries.items():
            if entries:
                paths.append(write_pvd(os.path.join(self.folder, f"{kind}.pvd"), entries))
        return paths

    def __enter__(self) -> "VTKSeries":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_pvd(path: str) -> list:
    """The (time, file name) entries of a collection written by write_pvd; [] when there is none."""
    if not os.path.exists(path):
        return []
    return [(float(d.get("timestep")), d.get("file")) for d in ET.parse(path).getroot().iter("DataSet")]


def write_pvd(path: str, entries) -> str:
    """A ParaView collection: entries are (time, file name relative to the .pvd's folder)."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=name)
    ET.indent(root)
    tmp = path + ".tmp"
    ET.ElementTree(root).write(tmp, xml_declaration=True, encoding="utf-8")
    os.replace(tmp, path)
    return path
