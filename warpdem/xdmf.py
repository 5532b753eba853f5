"""XDMF 3 description of a trajectory, so that ParaView (and meshio) open the frames as particles.

One temporal collection with one uniform grid per frame: N ``Polyvertex`` cells (one vertex
each), ``XYZ`` geometry from the frame's position dataset, and point data ``diameter`` and
``species`` (the same arrays for every frame) plus ``velocity`` and ``angular_velocity`` when
they were written. Positions and diameters are in the same unit (nm, see :mod:`warpdem.h5md`), so
a Glyph filter or the Point Gaussian representation scaled by ``diameter`` draws the spheres at
their size.

Each frame's arrays are whole HDF5 datasets of shape (N, 3), referenced by their real location
(the segment files ``frames/segment_NNNN.h5`` of a run folder, or the frame datasets inside an
exported file), never through the virtual datasets of ``trajectory.h5md``: a reader of a copy that
lacks ``frames/`` then fails on the missing file instead of drawing fill values.
"""

from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import escape

FIELD_ATTRIBUTES = {"velocity": "Vector", "angular_velocity": "Vector"}


def _item(dims, ref, number="Float", precision=4):
    return (f'<DataItem Dimensions="{dims}" NumberType="{number}" Precision="{precision}" Format="HDF">'
            f"{escape(ref)}</DataItem>")


def xdmf_text(*, n, times, sources, master) -> str:
    """XDMF text; ``sources``: field -> per-frame (file, dataset) pairs, file "." meaning ``master``."""

    def ref(file, name):
        return f"{master if file == '.' else file}:/{name}"

    static = [
        ("diameter", "Scalar", _item(n, ref(".", "particles/all/diameter"), precision=8)),
        ("species", "Scalar", _item(n, ref(".", "particles/all/species"), number="Int")),
    ]
    lines = ['<?xml version="1.0" encoding="utf-8"?>', '<Xdmf Version="3.0">', "<Domain>",
             '<Grid Name="particles" GridType="Collection" CollectionType="Temporal">']
    connectivity = _item(f"{n} 1", ref(".", "xdmf/connectivity"), number="Int")
    for k, t in enumerate(times):
        lines += [f'<Grid Name="frame_{k:06d}" GridType="Uniform">', f'<Time Value="{float(t)!r}"/>',
                  f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1">{connectivity}'
                  "</Topology>",
                  f'<Geometry GeometryType="XYZ">{_item(f"{n} 3", ref(*sources["position"][k]))}</Geometry>']
        for name, kind, item in static:
            lines.append(f'<Attribute Name="{name}" AttributeType="{kind}" Center="Node">{item}</Attribute>')
        for field, kind in FIELD_ATTRIBUTES.items():
            if field in sources and sources[field][k] is not None:
                lines.append(f'<Attribute Name="{field}" AttributeType="{kind}" Center="Node">'
                             f'{_item(f"{n} 3", ref(*sources[field][k]))}</Attribute>')
        lines.append("</Grid>")
    lines += ["</Grid>", "</Domain>", "</Xdmf>", ""]
    return "\n".join(lines)


def write_xdmf(path, *, n, times, sources, master):
    """Atomically write :func:`xdmf_text` to ``path`` (HDF5 paths relative to its folder)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as fh:
        fh.write(xdmf_text(n=n, times=times, sources=sources, master=master))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
