"""Off-screen renders of particle frames with pyvista (no display, no GPU needed).

Spheres are point-Gaussian sprites whose radius is the particle radius in world units, drawn by
one reused plotter (``vtkPointGaussianMapper``), so a 300k-sphere frame renders in seconds.
Views use a parallel projection that frames the box exactly:

- ``top``: from +z, coloured by height z + r above the floor (the paper's Figs. 4, 6, 9-13),
  the colour range being that of the visible top surface (its height field on cells of two
  largest diameters, so that every cell holds a surface grain);
- ``side``: from -y, coloured by diameter (Figs. 16-21);
- ``3d``: an oblique view, coloured by diameter.

pyvista is imported only here (the `render` extra: ``pip install ".[render]"``). Returned images are
(height, width, 3) uint8 arrays as on screen: row 0 is the top of the picture (largest y in a
top view); ``height_field_from_image(..., origin="upper")`` reads top views back as heights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MissingExtraError


def _pyvista():
    """pyvista, off screen, with VTK's log on stderr limited to errors.

    Without a display VTK logs "bad X server connection" at every render window although
    off-screen rendering works; only errors are worth a user's attention.
    """
    try:
        import pyvista as pv
        from vtkmodules.vtkCommonCore import vtkLogger
    except ImportError:
        raise MissingExtraError("rendering", "pyvista", "render") from None
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
    pv.OFF_SCREEN = True
    return pv


@dataclass(frozen=True)
class Render:
    image: np.ndarray  # (h, w, 3) uint8
    clim: tuple[float, float]  # colour range of the scalars
    scalars: str  # what the colours show
    unit: str


class FrameRenderer:
    """Reusable off-screen renderer.

    Args:
        pixels: size of the longer image side [px].
        cmap: matplotlib colormap name; lighting: shade the spheres (False: flat colours that map
            exactly to the colormap).
    """

    def __init__(self, *, pixels=1024, cmap="viridis", lighting=True, background="white"):
        self.pv = _pyvista()
        self.pixels = int(pixels)
        self.cmap = cmap
        self.lighting = lighting
        self.background = background
        self._plotter = None
        self._cloud = None
        self._size = None

    def _plotter_for(self, size, n):
        if self._plotter is None or self._size != (size, n):
            if self._plotter is not None:
                self._plotter.close()
            self._plotter = self.pv.Plotter(off_screen=True, window_size=size)
            self._plotter.set_background(self.background)
            self._size = (size, n)
            self._cloud = None
        return self._plotter

    def render(self, positions, diameters, lengths, *, view="top", scalars=None, clim=None, path=None) -> Render:
        """Render one frame; ``lengths`` (Lx, Ly, Lz) [m]; ``scalars`` default per view."""
        x = np.asarray(positions, dtype=np.float64)
        r = 0.5 * np.asarray(diameters, dtype=np.float64)
        Lx, Ly, Lz = (float(v) for v in lengths)
        if scalars is None:
            scalars, name, unit = (x[:, 2] + r, "height", "m") if view == "top" else (2 * r, "diameter", "m")
        else:
            name, unit = "scalars", "1"
        scalars = np.asarray(scalars, dtype=np.float64)
        if clim is None:
            if view == "top" and name == "height":
                # the range of the visible surface: buried layers must not set the colour scale
                from .analysis.heightfield import height_field

                cells = max(2, int(Lx / (4.0 * float(r.max()))))  # cells of 2 d_max: each holds a surface grain
                surface = height_field(x, 2 * r, (Lx, Ly), cells).z
                lo, hi = float(surface.min()), float(surface.max())
            else:
                lo, hi = float(scalars.min()), float(scalars.max())
            clim = (lo, hi if hi > lo else lo + 1e-12)
        top = max(float(np.max(x[:, 2] + r)), 1e-12)
        if view == "top":
            wide, tall = Lx, Ly
        elif view == "side":
            wide, tall = Lx, max(1.1 * top, 1e-12)
        else:
            wide, tall = 1.0, 0.75
        scale = self.pixels / max(wide, tall)
        size = (max(8, int(round(wide * scale))), max(8, int(round(tall * scale))))
        p = self._plotter_for(size, len(x))
        colour = np.clip(scalars, clim[0], clim[1])
        if self._cloud is None:
            cloud = self.pv.PolyData(x)
            cloud["radius"] = r
            cloud["colour"] = colour
            actor = p.add_mesh(cloud, style="points_gaussian", emissive=False, render_points_as_spheres=True,
                               scalars="colour", cmap=self.cmap, clim=clim, show_scalar_bar=False,
                               lighting=self.lighting, interpolate_before_map=False)
            actor.mapper.SetScaleArray("radius")
            actor.mapper.SetScaleFactor(1.0)
            self._cloud, self._actor = cloud, actor
        else:  # reuse the actor: update its arrays in place (re-adding meshes breaks sprite scaling)
            self._cloud.points = x
            self._cloud["radius"][:] = r
            self._cloud["colour"][:] = colour
            self._actor.mapper.scalar_range = clim  # also sets the lookup table's range
            if "__rgba__" in self._cloud.point_data:  # pyvista colours from the RGBA it mapped at add_mesh
                from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

                rgba = self._actor.mapper.lookup_table.MapScalars(numpy_to_vtk(colour, deep=True), 0, -1)
                self._cloud["__rgba__"][:] = vtk_to_numpy(rgba).reshape(len(x), 4) / 255.0
            self._cloud.Modified()
        cam = p.camera
        p.enable_parallel_projection()
        if view == "top":
            cam.focal_point = (0.5 * Lx, 0.5 * Ly, 0.0)
            cam.position = (0.5 * Lx, 0.5 * Ly, Lz + 10 * max(Lx, Ly))
            cam.up = (0.0, 1.0, 0.0)
            cam.parallel_scale = 0.5 * Ly
        elif view == "side":
            cam.focal_point = (0.5 * Lx, 0.5 * Ly, 0.5 * tall)
            cam.position = (0.5 * Lx, -10 * max(Lx, Ly), 0.5 * tall)
            cam.up = (0.0, 0.0, 1.0)
            cam.parallel_scale = 0.5 * tall
        else:
            p.disable_parallel_projection()
            cam.focal_point = (0.5 * Lx, 0.5 * Ly, 0.5 * top)
            cam.position = (1.6 * Lx, -1.2 * Ly, 1.1 * max(Lx, Ly))
            cam.up = (0.0, 0.0, 1.0)
        cam.clipping_range = (1e-6 * max(Lx, Ly), 100 * max(Lx, Ly, Lz))
        p.render_window.Render()  # pyvista's render() does nothing before show(): a reused plotter kept its first picture
        image = p.screenshot(filename=None, return_img=True)
        if path is not None:
            _save_png(path, image)
        return Render(image=np.asarray(image, dtype=np.uint8), clim=tuple(clim), scalars=name, unit=unit)

    def close(self):
        if self._plotter is not None:
            self._plotter.close()
            self._plotter = None


def colormap_rgb(values, clim, cmap="viridis") -> np.ndarray:
    """RGB (uint8) that the renderer's colormap gives to ``values`` within ``clim``."""
    import matplotlib

    t = np.clip((np.asarray(values, float) - clim[0]) / (clim[1] - clim[0]), 0, 1)
    return (np.asarray(matplotlib.colormaps[cmap](t))[..., :3] * 255).round().astype(np.uint8)


def _save_png(path, image):
    import pyvista as pv

    pv.wrap(image)  # ensure the module is loaded for vtk's PNG writer
    from vtkmodules.vtkIOImage import vtkPNGWriter
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData

    h, w, _ = image.shape
    data = vtkImageData()
    data.SetDimensions(w, h, 1)
    arr = numpy_to_vtk(np.ascontiguousarray(np.flipud(image)).reshape(-1, 3), deep=True)
    arr.SetNumberOfComponents(3)
    data.GetPointData().SetScalars(arr)
    writer = vtkPNGWriter()
    writer.SetFileName(str(path))
    writer.SetInputData(data)
    writer.Write()
