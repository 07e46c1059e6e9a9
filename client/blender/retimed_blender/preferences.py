"""Add-on preferences: where the daemon listens, and how handles are kept.

The socket path is a preference (not a scene setting) because it belongs to
the machine, not to the .blend: the same file opens on a workstation with a
system daemon and on a laptop with a user daemon.
"""

import bpy
from bpy.props import BoolProperty, StringProperty

from . import client_adapter, session

ADDON = __package__


def _prefs(context):
    addon = context.preferences.addons.get(ADDON)
    return addon.preferences if addon else None


def socket_path(context=None):
    """The configured path, or the default one (docs/protocol.md)."""
    p = _prefs(context or bpy.context)
    path = p.socket_path.strip() if p else ""
    return bpy.path.abspath(path) if path else client_adapter.default_socket_path()


def keep_auto(context=None):
    p = _prefs(context or bpy.context)
    return bool(p.keep_auto_handles) if p else False


def _path_changed(self, context):
    session.start(socket_path(context))


class RetimedPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    socket_path: StringProperty(
        name="Daemon socket", subtype='FILE_PATH', default="",
        update=_path_changed,
        description="Unix socket of the retimed daemon. Empty: $RETIMED_SOCKET, "
                    "else $XDG_RUNTIME_DIR/retimed.sock when it exists, else "
                    "/run/retimed/retimed.sock")
    keep_auto_handles: BoolProperty(
        name="Let Blender recompute auto handles", default=False,
        description="Keep auto, auto-clamped and vector handle types after a retime: "
                    "Blender then redraws those handles for the new key spacing instead "
                    "of keeping the handles the daemon scaled (converted to aligned/free)")

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "socket_path")
        col.label(text="In use: " + socket_path(context))
        ok, why = client_adapter.available()
        if not ok:
            col.label(text=why, icon='ERROR')
        col.prop(self, "keep_auto_handles")


def register():
    bpy.utils.register_class(RetimedPreferences)


def unregister():
    bpy.utils.unregister_class(RetimedPreferences)
