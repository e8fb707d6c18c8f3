"""Shows the snapshots of a bdem run in ParaView: the disks as circles of their true radius,
coloured by a particle field, the contacts as lines between the centres over them, and the walls.

Usage (ParaView's Python, with a display or under xvfb-run, whose Xvfb needs -noreset: see
docs/snapshots.md):

    xvfb-run -a -s "-noreset -screen 0 1280x1024x24" pvpython tools/paraview_view.py OUTDIR
        [--color FIELD] [--contact-color FIELD] [--step N] [--png FILE] [--size WxH]
        [--disks glyph|gaussian]

OUTDIR is a run's output folder; the script opens OUTDIR/snapshots/particles.xdmf,
contacts.xdmf and walls.xdmf with ParaView's XDMF 3 reader (docs/snapshots.md).

--color FIELD          particle field the disks are coloured by (default velocity): id, radius,
                       velocity, omega, theta, force, torque, bonds; FIELD:X, FIELD:Y or
                       FIELD:Magnitude picks a component of a vector (default its magnitude)
--contact-color FIELD  colour the contact lines by a contact field (fn, fs, bonded, mode) instead
                       of drawing them black
--step N               the snapshot of step N (default the last one)
--png FILE             save the picture to FILE and exit; without it the view opens in a window
--size WxH             picture size in pixels (default 1200x1200)
--disks glyph          (default) a filled circle glyph per disk, of diameter 2 r
--disks gaussian       ParaView's Point Gaussian representation with radius r (cheaper for
                       millions of disks)

Exits 2 on a usage error (an unknown field or step, a folder without snapshots).
"""
import argparse
import os
import re
import sys
import xml.etree.ElementTree as ET

GRIDS = ("particles", "contacts", "walls")
PARTICLE_FIELDS = ("id", "radius", "velocity", "omega", "theta", "force", "torque", "bonds")
CONTACT_FIELDS = ("fn", "fs", "bonded", "mode")
VECTOR_FIELDS = ("velocity", "force")
CIRCLE_SIDES = 64  # sides of the polygon a disk is drawn as
UNITS = {"radius": "m", "velocity": "m/s", "omega": "rad/s", "theta": "rad", "force": "N", "torque": "N m",
         "fn": "N", "fs": "N"}
FIXED_RANGES = {"bonded": (0, 1), "mode": (0, 3)}  # codes: the colours keep their meaning


def usage_error(message):
    print(f"paraview_view.py: {message}", file=sys.stderr)
    sys.exit(2)


def snapshot_steps(outdir):
    """The snapshots the particle index lists: [(step, time in s)] in time order. The step is
    read from each time step's file name (snap_STEP.h5)."""
    root = ET.parse(os.path.join(outdir, "snapshots", "particles.xdmf")).getroot()
    out = []
    for grid in root.iter():
        if grid.tag.rsplit("}", 1)[-1] != "Grid" or grid.get("GridType") != "Uniform":
            continue
        time = next(float(t.get("Value")) for t in grid if t.tag.rsplit("}", 1)[-1] == "Time")
        item = next(d for d in grid.iter() if d.tag.rsplit("}", 1)[-1] == "DataItem")
        m = re.search(r"snap_(\d+)\.h5:", item.text or "")
        out.append((int(m.group(1)) if m else -1, time))
    return out


def open_grids(outdir):
    """One reader per grid, ParaView's default for .xdmf (XDMF 3): dict name -> proxy."""
    from paraview import simple

    return {g: simple.OpenDataFile(os.path.join(outdir, "snapshots", g + ".xdmf")) for g in GRIDS}


def disk_glyphs(particles):
    """Filled circles of diameter 2 r at the disk centres (the circle glyph has unit diameter)."""
    from paraview import simple

    g = simple.Glyph(Input=particles, GlyphType="2D Glyph")
    g.GlyphType.GlyphType = "Circle"
    g.GlyphType.Filled = 1
    g.ScaleArray = ["POINTS", "radius"]
    g.ScaleFactor = 2.0
    g.GlyphMode = "All Points"
    g.OrientationArray = ["POINTS", "No orientation array"]
    # ParaView does not expose the circle's resolution (8 sides); in a local session the glyph
    # source can be reached and refined.
    source = g.GlyphType.GetClientSideObject()
    if CIRCLE_SIDES and source is not None and hasattr(source, "SetResolution"):
        source.SetResolution(CIRCLE_SIDES)
        g.MarkModified(g)
    return g


def parse_field(text, allowed):
    """FIELD or FIELD:COMPONENT -> (name, component or None); exits 2 on an unknown field."""
    name, _, comp = text.partition(":")
    if name not in allowed:
        usage_error(f"unknown field {name!r}; one of {', '.join(allowed)}")
    if comp and comp not in ("X", "Y", "Magnitude"):
        usage_error(f"component {comp!r} of {name}: X, Y or Magnitude")
    if comp and name not in VECTOR_FIELDS:
        usage_error(f"{name} is a scalar, it has no component {comp}")
    if name in VECTOR_FIELDS and not comp:
        comp = "Magnitude"
    return name, comp or None


def color_by(display, view, association, field, location, preset=None):
    """Colours a display by a field (name, component), with the colour map `preset` (ParaView's
    default if None) and a horizontal scalar bar at `location` (a ParaView window location)."""
    from paraview import simple

    name, comp = field
    if comp is None:
        simple.ColorBy(display, (association, name))
    else:
        simple.ColorBy(display, (association, name, comp))
    lut = simple.GetColorTransferFunction(name)
    if preset:
        lut.ApplyPreset(preset, True)
    if name in FIXED_RANGES:
        lo, hi = FIXED_RANGES[name]
    else:
        data = display.Input.PointData if association == "POINTS" else display.Input.CellData
        lo, hi = data[name].GetRange({None: 0, "X": 0, "Y": 1, "Magnitude": -1}[comp])
        if not hi > lo:  # one value everywhere: a range around it
            lo, hi = lo - 0.5, lo + 0.5
    lut.RescaleTransferFunction(lo, hi)
    display.SetScalarBarVisibility(view, True)
    bar = simple.GetScalarBar(lut, view)
    bar.Orientation = "Horizontal"
    bar.WindowLocation = location
    bar.ScalarBarLength = 0.4
    what = name if comp in (None, "Magnitude") else f"{name} {comp.lower()}"
    bar.Title = f"{what} ({UNITS[name]})" if name in UNITS else what
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]


def build_view(outdir, color="velocity", contact_color=None, step=None, size=(1200, 1200), disks="glyph"):
    """Sets up the picture of one snapshot. Returns (view, {grid: reader}, (step, time))."""
    from paraview import simple

    steps = snapshot_steps(outdir)
    if not steps:
        usage_error(f"{outdir}: the snapshot index lists no snapshot")
    if step is None:
        chosen = steps[-1]
    else:
        match = [s for s in steps if s[0] == step]
        if not match:
            usage_error(f"no snapshot of step {step}; steps: {', '.join(str(s) for s, _ in steps)}")
        chosen = match[0]
    field = parse_field(color, PARTICLE_FIELDS)
    cfield = parse_field(contact_color, CONTACT_FIELDS) if contact_color else None

    readers = open_grids(outdir)
    view = simple.GetActiveViewOrCreate("RenderView")
    view.ViewSize = list(size)
    view.ViewTime = chosen[1]
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = [1.0, 1.0, 1.0]
    view.InteractionMode = "2D"
    view.CameraParallelProjection = 1

    if disks == "gaussian":
        d = simple.Show(readers["particles"], view)
        d.SetRepresentationType("Point Gaussian")
        d.ShaderPreset = "Plain circle"
        d.GaussianRadius = 1.0
        d.ScaleByArray = 1
        d.SetScaleArray = ["POINTS", "radius"]
        d.UseScaleFunction = 0
    else:
        d = simple.Show(disk_glyphs(readers["particles"]), view)
    color_by(d, view, "POINTS", field, "Lower Center")

    # Contacts and walls a little in front of the disks (the camera looks along -z).
    b = _bounds(readers["walls"], readers["particles"], chosen[1])
    span = max(b[1] - b[0], b[3] - b[2])
    c = simple.Show(readers["contacts"], view)
    c.SetRepresentationType("Wireframe")
    c.Position = [0.0, 0.0, 1e-3 * span]
    c.LineWidth = 1.5
    if cfield is None:
        simple.ColorBy(c, None)
        c.AmbientColor = c.DiffuseColor = [0.0, 0.0, 0.0]
    else:
        c.LineWidth = 3.0
        color_by(c, view, "CELLS", cfield, "Upper Right Corner", "Viridis (matplotlib)")
    w = simple.Show(readers["walls"], view)
    w.SetRepresentationType("Wireframe")
    w.Position = [0.0, 0.0, 2e-3 * span]
    w.LineWidth = 4.0
    simple.ColorBy(w, None)
    w.AmbientColor = w.DiffuseColor = [0.2, 0.2, 0.2]

    label = simple.Text(Text=f"step {chosen[0]}, t = {chosen[1]:.6g} s")
    t = simple.Show(label, view)
    t.WindowLocation = "Upper Left Corner"
    t.Color = [0.1, 0.1, 0.1]
    t.FontSize = 14

    # The specimen in the middle, with room above and below it for the scalar bars.
    cx, cy = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
    view.CameraFocalPoint = [cx, cy, 0.0]
    view.CameraPosition = [cx, cy, 10.0 * span]
    view.CameraViewUp = [0.0, 1.0, 0.0]
    aspect = size[0] / size[1]
    view.CameraParallelScale = 0.5 * max(b[3] - b[2], (b[1] - b[0]) / aspect) * 1.4
    return view, readers, chosen


def _bounds(walls, particles, time):
    """xmin, xmax, ymin, ymax of the walls and the disk centres at `time`, m."""
    b = None
    for r in (walls, particles):
        r.UpdatePipeline(time)
        rb = r.GetDataInformation().GetBounds()
        if rb[0] <= rb[1]:
            b = list(rb[:4]) if b is None else [min(b[0], rb[0]), max(b[1], rb[1]), min(b[2], rb[2]), max(b[3], rb[3])]
    return b or [-0.5, 0.5, -0.5, 0.5]


def main(argv):
    ap = argparse.ArgumentParser(prog="paraview_view.py", description=__doc__.split("\n")[0])
    ap.add_argument("outdir")
    ap.add_argument("--color", default="velocity")
    ap.add_argument("--contact-color", default=None)
    ap.add_argument("--step", type=int, default=None)
    ap.add_argument("--png", default=None)
    ap.add_argument("--size", default="1200x1200")
    ap.add_argument("--disks", choices=("glyph", "gaussian"), default="glyph")
    a = ap.parse_args(argv)
    m = re.fullmatch(r"(\d+)x(\d+)", a.size)
    if not m:
        ap.error(f"--size {a.size}: WIDTHxHEIGHT in pixels")
    for g in GRIDS:
        if not os.path.isfile(os.path.join(a.outdir, "snapshots", g + ".xdmf")):
            usage_error(f"{a.outdir}/snapshots/{g}.xdmf missing (a run with output.snapshot_*)")
    from paraview import simple

    view, _, chosen = build_view(a.outdir, a.color, a.contact_color, a.step, (int(m.group(1)), int(m.group(2))),
                                 a.disks)
    if a.png:
        simple.SaveScreenshot(a.png, view, ImageResolution=list(view.ViewSize))
        print(f"{a.png}: step {chosen[0]} (t = {chosen[1]:.6g} s), disks coloured by {a.color}")
    else:
        simple.Interact(view)
    return 0


if __name__ == "__main__":
    # pvpython tears the render window down properly only when the script ends on its own: a
    # sys.exit after rendering ends it with an X error (GLXBadContext) and exit code 1.
    if main(sys.argv[1:]):
        sys.exit(1)
