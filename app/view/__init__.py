"""What the dashboard draws and exports: the 3-D view, the plots' data, the maneuver GIF, the files.

- ``scene``          the 3-D view (NED shown as (x, -y, -z)) and the helicopter
- ``view_geometry``  the view frame, the camera and the exaggerated deviation, without viser
- ``plot_data``      what the uPlot plots draw
- ``maneuver``       the maneuver GIF (matplotlib)
- ``export``         sanitized file names, PNG of the view, Fig. 6-8 analogs, run files
- ``make_mesh``      writes static/helicopter.glb and static/quadrotor.glb (trimesh)
- ``text``           md_text: user text as literal text in viser's Markdown
- ``page``           the page's own script (static/mrtrack-page.js) and its tag in viser's index.html
"""
