"""The slotted-action branch of retimed_blender/animdata.py (Blender 4.4+)
run against a stand-in of that API, in plain Python 3 (no Blender here
has slots: Debian ships 3.4).

    python3 tests/blender/check_animdata_slotted.py client/blender/retimed_blender

What it proves and what not: the stand-in is written from the same
docs.blender.org pages as animdata.py (api/4.4 and 4.5: Action.slots,
ActionSlot.identifier, AnimData.action_slot, ActionKeyframeStrip.
channelbag(slot, ensure=), channelbag.fcurves.new(data_path, index=,
group_name=); api/5.0: bpy_extras.anim_utils helpers, no Action.fcurves),
so it catches slips in our logic (a channel of a second slot reported
gone, a backup or Compare losing the slot, a 5.x call of Action.fcurves),
not a misreading of the docs. Two stand-ins: "4.4" without the anim_utils
helpers (Action.fcurves a proxy for the first slot only), "5.0" with them
and without Action.fcurves/groups/id_root.
Prints one FAIL line per failed check, exits 1 on any.
"""

import importlib
import os
import sys
import types

FAILED = []


def ok(cond, what):
    print("  %s %s" % ("ok  " if cond else "FAIL", what))
    if not cond:
        FAILED.append(what)


# ---------------------------------------------------------------- stand-in

class Coll(list):
    def get(self, name, default=None):
        return next((x for x in self if x.name == name), default)


class KP:
    def __init__(self):
        self.co = [0.0, 0.0]
        self.handle_left = [0.0, 0.0]
        self.handle_right = [0.0, 0.0]
        self.handle_left_type = self.handle_right_type = "FREE"
        self.interpolation, self.easing, self.type = "BEZIER", "AUTO", "KEYFRAME"


class KPs(list):
    def add(self, n):
        self.extend(KP() for _ in range(n))


class FCurve:
    def __init__(self, data_path, index, group):
        self.data_path, self.array_index = data_path, index
        self.group = types.SimpleNamespace(name=group) if group else None
        self.select = False
        self.keyframe_points = KPs()

    def update(self):
        pass


class FCurves(list):
    def new(self, data_path, index=0, group_name=""):
        fc = FCurve(data_path, index, group_name)
        self.append(fc)
        return fc


class Bag:
    def __init__(self, slot):
        self.slot = slot
        self.fcurves = FCurves()


class Strip:
    def __init__(self):
        self.bags = []

    def channelbag(self, slot, ensure=False):
        bag = next((b for b in self.bags if b.slot.handle == slot.handle), None)
        if bag is None and ensure:
            bag = Bag(slot)
            self.bags.append(bag)
        return bag


class Strips(list):
    def new(self, type='KEYFRAME'):
        s = Strip()
        self.append(s)
        return s


class Layer:
    def __init__(self, name):
        self.name = name
        self.strips = Strips()


class Layers(list):
    def new(self, name):
        layer = Layer(name)
        self.append(layer)
        return layer


class Slot:
    def __init__(self, handle, identifier):
        self.handle, self.identifier = handle, identifier


class Slots(list):
    def new(self, id_type, name):
        s = Slot(len(self) + 1, {"OBJECT": "OB"}[id_type] + name)
        self.append(s)
        return s


class Action:
    def __init__(self, name, legacy_proxy):
        self.name = name
        self.slots = Slots()
        self.layers = Layers()
        self.props = {}
        self.use_fake_user = False
        self._proxy = legacy_proxy

    def __getattr__(self, name):
        if name == "fcurves" and self.__dict__.get("_proxy"):
            # 4.4: a proxy for the first slot's channels only.
            s = self.slots[0] if self.slots else None
            bag = self.layers[0].strips[0].channelbag(s) if s and self.layers else None
            return bag.fcurves if bag else FCurves()
        raise AttributeError("Action has no attribute %r in this Blender" % name)

    def get(self, k, d=None):
        return self.props.get(k, d)

    def __getitem__(self, k):
        return self.props[k]

    def __setitem__(self, k, v):
        self.props[k] = v

    def __contains__(self, k):
        return k in self.props

    def __delitem__(self, k):
        del self.props[k]

    def copy(self):
        """Action.copy(): same slots (identifiers, handles) and channels."""
        import copy as _copy
        c = _copy.deepcopy(self)
        c.name = self.name + ".001"
        BPY.data.actions.append(c)
        return c


class Actions(Coll):
    def new(self, name):
        a = Action(name, BPY.app.version < (5, 0, 0))
        self.append(a)
        return a


class AnimData:
    def __init__(self):
        self._action = None
        self._slot = None

    @property
    def action(self):
        return self._action

    @action.setter
    def action(self, act):
        self._action = act
        # Blender picks a slot by the last identifier; be contrary on
        # purpose (the first slot) to check that assign() sets it.
        self._slot = act.slots[0] if act is not None and act.slots else None

    @property
    def action_slot(self):
        return self._slot

    @action_slot.setter
    def action_slot(self, slot):
        if self._action is None or not any(s is slot for s in self._action.slots):
            raise ValueError("slot not of the assigned action")
        self._slot = slot


class Obj:
    id_type = "OBJECT"

    def __init__(self, name):
        self.name = name
        self.animation_data = None

    def animation_data_create(self):
        self.animation_data = AnimData()
        return self.animation_data


def make_bpy(version, helpers):
    global BPY
    bpy = types.ModuleType("bpy")
    bpy.app = types.SimpleNamespace(version=version, background=True)
    bpy.types = types.SimpleNamespace(ActionSlot=Slot)
    bpy.data = types.SimpleNamespace(actions=Actions())
    bpy_extras = types.ModuleType("bpy_extras")
    au = types.ModuleType("bpy_extras.anim_utils")
    if helpers:
        def get(action, slot):
            for layer in action.layers:
                for st in layer.strips:
                    b = st.channelbag(slot)
                    if b is not None:
                        return b
            return None

        def ensure(action, slot):
            layer = action.layers[0] if action.layers else action.layers.new("Layer")
            st = layer.strips[0] if layer.strips else layer.strips.new()
            return st.channelbag(slot, ensure=True)
        au.action_get_channelbag_for_slot = get
        au.action_ensure_channelbag_for_slot = ensure
    bpy_extras.anim_utils = au
    sys.modules.update({"bpy": bpy, "bpy_extras": bpy_extras, "bpy_extras.anim_utils": au})
    BPY = bpy
    return bpy


def load(root):
    """animdata and fcurves as modules of a package 'rtb_pkg' (without the
    add-on's __init__, which needs all of bpy)."""
    for m in [m for m in sys.modules if m.startswith("rtb_pkg")]:
        del sys.modules[m]
    pkg = types.ModuleType("rtb_pkg")
    pkg.__path__ = [root]
    sys.modules["rtb_pkg"] = pkg
    return (importlib.import_module("rtb_pkg.animdata"),
            importlib.import_module("rtb_pkg.fcurves"))


# ---------------------------------------------------------------- checks

def key(t, v):
    return {"t": t, "v": v, "hl": [t - 1, v], "hr": [t + 1, v], "hl_type": "free",
            "hr_type": "free", "interp": "bezier", "easing": "auto", "type": "keyframe"}


def run(label, version, helpers, root):
    print("%s (bpy.app.version %s, anim_utils helpers: %s)" % (label, version, helpers))
    make_bpy(version, helpers)
    ad, fc_mod = load(root)
    ok(ad.SLOTTED, "%s: the slotted branch is taken" % label)
    ball, box = Obj("Ball"), Obj("Box")
    act = ad.new_action(ball, "Shared")
    ok(ad.slot_key(ball) == "OBBall", "%s: new_action gives Ball its slot (%s)" % (label, ad.slot_key(ball)))
    # a second object animated by another slot of the same action
    box.animation_data_create()
    box.animation_data.action = act
    s2 = act.slots.new(id_type="OBJECT", name="Box")
    box.animation_data.action_slot = s2
    z = ad.new_fcurve(act, "location", 2, "Object Transforms", "OBBall")
    x = ad.new_fcurve(act, "location", 0, "", "OBBox")
    fc_mod.apply_curve(z, {"keys": [key(1, 0), key(10, 2)]}, keep_auto=True)
    fc_mod.apply_curve(x, {"keys": [key(1, 5), key(20, 6)]}, keep_auto=True)
    ok([f.data_path for f in ad.channels(act, "OBBall")] == ["location"]
       and ad.channels(act, "OBBox") == [x], "%s: each slot sees its own channels" % label)
    ok(fc_mod.find_fcurve(act, "location", 0, "OBBox") is x,
       "%s: a channel of the second slot is found (4.4's Action.fcurves would say gone)" % label)
    ok(ad.group_name(z) == "Object Transforms" and ad.group_name(x) == "",
       "%s: groups through group_name=" % label)
    x.select = True
    ok(ad.selected_fcurves(box) == [x] and ad.selected_fcurves(ball) == [],
       "%s: selected channels come from the object's own slot" % label)
    # backup, retime-like edit, revert, compare
    orig = fc_mod.ensure_backup(act)
    ok(orig is not act and fc_mod.backup_of(act) is orig and
       fc_mod.source_fcurve(act, "location", 0, "OBBox") is not x,
       "%s: the .orig copy resolves the same slot's channel" % label)
    fc_mod.apply_curve(x, {"keys": [key(2, 5), key(30, 6)]}, keep_auto=True)
    n = fc_mod.revert_action(act, ["OBBox"])
    ok(n == 1 and [kp.co[0] for kp in x.keyframe_points] == [1, 20],
       "%s: revert of slot OBBox puts its keys back (%d channel)" % (label, n))
    ad.assign(box, orig, "OBBox")
    ok(box.animation_data.action is orig and box.animation_data.action_slot.identifier == "OBBox",
       "%s: Compare keeps the slot (%s)" % (label, box.animation_data.action_slot.identifier))
    ad.assign(box, act, "OBBox")
    ok(box.animation_data.action_slot is s2, "%s: and back" % label)
    if version >= (5, 0, 0):
        try:
            act.fcurves
            ok(False, "%s: the stand-in has no Action.fcurves" % label)
        except AttributeError:
            ok(True, "%s: no Action.fcurves was needed" % label)


def main(root):
    root = os.path.abspath(root)
    run("4.4", (4, 4, 0), False, root)
    run("5.0", (5, 0, 0), True, root)
    print("%d failed" % len(FAILED))
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "client/blender/retimed_blender"))
