"""retimed for Blender: record the supervisor's gestures in step with the
animation and retime keyframed F-curves to a new performance, through the
retimed daemon (client/python's retimed_client over its Unix socket).

Layout: client_adapter.py (the Python client), session.py (worker threads,
the main-thread queue and timer), recording.py (takes in sync with
playback), animdata.py (where each Blender keeps F-curves: legacy, slots
and channelbags), fcurves.py (F-curves <-> curves JSON, backups),
retiming.py (one retime pass), props.py, operators.py, panels.py,
preferences.py.

Packaged twice by `make blender-addon`: a legacy add-on zip (bl_info
below, Blender 3.4+) and a 4.2+ extension zip (blender_manifest.toml, which
Blender reads instead of bl_info; keep the versions equal).
"""

bl_info = {
    "name": "retimed: retime animation from gestures",
    "author": "retimed developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Graph Editor / Dope Sheet > Sidebar (N) > Retime",
    "description": "Record a reference and a new performance with a webcam and "
                   "retime the bound F-curves to the new timing",
    "category": "Animation",
    "doc_url": "",
    "tracker_url": "",
}

if "bpy" in locals():   # F8 / script reload: pick up edited submodules
    import importlib
    for _m in ("client_adapter", "session", "animdata", "fcurves", "props", "recording",
               "retiming", "preferences", "operators", "panels"):
        if _m in locals():
            importlib.reload(locals()[_m])

import bpy  # noqa: E402

from . import (animdata, client_adapter, fcurves, operators, panels, preferences,  # noqa: E402,F401
               props, recording, retiming, session)


def register():
    props.register()
    preferences.register()
    operators.register()
    panels.register()
    recording.register()
    try:
        path = preferences.socket_path(bpy.context)
    except Exception:       # preferences not reachable yet while enabling
        path = client_adapter.default_socket_path()
    session.LISTENERS[:] = [panels.on_session_change]
    session.TICKERS[:] = [recording.pump_tick]
    session.start(path)


def unregister():
    session.stop()
    session.LISTENERS[:] = []
    session.TICKERS[:] = []
    recording.unregister()
    panels.unregister()
    operators.unregister()
    preferences.unregister()
    props.unregister()
