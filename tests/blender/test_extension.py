"""Acceptance test (4): the extension zip's package imports and registers
the way Blender 4.2+ loads an extension, as
``bl_ext.<repository>.retimed_blender`` rather than ``retimed_blender``,
with no sys.path edit of its own.

    blender -b --factory-startup --python tests/blender/test_extension.py -- \
        --build build

Run here in Debian's Blender 3.4 (no extension system): the zip is
unpacked under WORK/ext/bl_ext/user_default/retimed_blender/ and imported
by that dotted name (this test, not the add-on, puts WORK/ext on
sys.path, as Blender does for its extension repositories). Checks: the
package imports; its sys.path is unchanged by the import; the Python
client is the vendored copy (bl_ext.user_default.retimed_blender.vendor.
retimed_client), not a top-level retimed_client; register() and
unregister() run (preferences are looked up under the dotted name).
"""

import os
import sys
import zipfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import rtb_common as rt  # noqa: E402

import bpy  # noqa: E402,F401

PKG = "bl_ext.user_default.retimed_blender"


def main(checks, a):
    ext = os.path.join(a.build, "retimed_blender-ext.zip")
    root = os.path.join(a.work, "ext")
    dest = os.path.join(root, "bl_ext", "user_default", "retimed_blender")
    os.makedirs(dest, exist_ok=True)
    with zipfile.ZipFile(ext) as z:
        z.extractall(dest)
    sys.path.insert(0, root)
    before = list(sys.path)
    import importlib
    m = importlib.import_module(PKG)
    checks.ok(m.__name__ == PKG, "the package imports as %s" % m.__name__)
    ok, why = m.client_adapter.available()
    checks.ok(sys.path == before, "importing it leaves sys.path as it was")
    client = m.client_adapter._client
    checks.ok(ok and client is not None and client.__name__ == PKG + ".vendor.retimed_client",
              "the client is the vendored copy: %s %s" % (client.__name__ if client else None, why))
    checks.ok("retimed_client" not in sys.modules, "no top-level retimed_client was imported")
    checks.ok(m.preferences.ADDON == PKG, "preferences are keyed by the dotted name (%s)" % m.preferences.ADDON)
    m.register()
    checks.ok(hasattr(bpy.types.Scene, "retimed") and hasattr(bpy.ops.retimed, "retime"),
              "register(): the scene settings and operators exist")
    checks.ok(m.session.get() is not None, "register(): the session started (%s)"
              % (m.session.get().socket_path if m.session.get() else None))
    m.unregister()
    checks.ok(not hasattr(bpy.types.Scene, "retimed"), "unregister() removes them again")


if __name__ == "__main__":
    rt.run("blender_extension", main)
