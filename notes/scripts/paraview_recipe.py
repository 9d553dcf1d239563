# The notes/paraview.md recipe as a pvbatch script: xvfb-run -a pvbatch paraview_recipe.py PVD OUT.png
import sys
from paraview.simple import *
pvd, png = sys.argv[1], sys.argv[2]
src = PVDReader(FileName=pvd)
discs = ExtractBlock(Input=src, Selectors=['/Root/discs'])
contacts = ExtractBlock(Input=src, Selectors=['/Root/contacts'])
walls = ExtractBlock(Input=src, Selectors=['/Root/walls'])
g = Glyph(Input=discs, GlyphType='2D Glyph')
g.GlyphType.GlyphType = 'Circle'
g.GlyphType.Filled = 1
g.ScaleArray = ['POINTS', 'radius']
g.ScaleFactor = 2.0
g.OrientationArray = ['POINTS', 'No orientation array']
g.GlyphMode = 'All Points'
t = Tube(Input=contacts)
t.Scalars = ['POINTS', 'abs_normal_force']
t.VaryRadius = 'By Scalar'
t.Radius = 0.05
t.RadiusFactor = 10.0
v = GetActiveViewOrCreate('RenderView')
v.ViewSize = [1200, 640]
v.OrientationAxesVisibility = 0
v.Background = [1, 1, 1]
try:
    v.UseColorPaletteForBackground = 0
except Exception:
    pass
gd = Show(g, v); ColorBy(gd, None); gd.DiffuseColor = [0.85, 0.85, 0.85]; gd.Opacity = 1.0
td = Show(t, v); ColorBy(td, ('POINTS', 'normal_force'))
lut = GetColorTransferFunction('normal_force'); lut.ApplyPreset('Cool to Warm', True)
r = max(abs(x) for x in t.PointData['normal_force'].GetRange())
lut.RescaleTransferFunction(-r, r)
td.SetScalarBarVisibility(v, True)
bar = GetScalarBar(lut, v); bar.Title = 'normal force (F_c)'; bar.ComponentTitle = ''
bar.TitleColor = [0, 0, 0]; bar.LabelColor = [0, 0, 0]; bar.WindowLocation = 'Any Location'; bar.Position = [0.92, 0.25]
wd = Show(walls, v); wd.DiffuseColor = [0, 0, 0]; wd.LineWidth = 2
v.InteractionMode = '2D'
v.CameraParallelProjection = 1
ResetCamera(v)
v.GetActiveCamera().Zoom(1.6)
Render(v)
SaveScreenshot(png, v, ImageResolution=[1200, 640])
print('discs', discs.GetDataInformation().GetNumberOfPoints(), 'contacts', contacts.GetDataInformation().GetNumberOfCells())
