"""Where an ID's F-curves live, for every Blender the add-on supports: the
only module that touches ``Action.fcurves``, action groups, slots and
channelbags (tests/cli/test_blender_animdata.sh checks that no other
add-on file does).

Why one module: Blender moved F-curves twice under us.
* < 4.4 (legacy): ``Action.fcurves`` holds every channel;
  ``fcurves.new(data_path, index=, action_group=)``.
* 4.4 / 4.5 (slotted actions): an action has slots; an ID animates
  through ``animation_data.action`` *and* ``animation_data.action_slot``;
  the slot's channels sit in a channelbag of a layer's keyframe strip,
  found with ``bpy_extras.anim_utils.action_get_channelbag_for_slot``.
  ``Action.fcurves`` still exists but is a proxy for the first slot only,
  so a channel of another slot would read as "gone".
* 5.x: ``Action.fcurves``, ``Action.groups`` and ``Action.id_root`` are
  removed (api/5.0/change_log.html); a missing channelbag is made with
  ``anim_utils.action_ensure_channelbag_for_slot``; new curves with
  ``channelbag.fcurves.new(data_path, index=, group_name=)``.

A slot is named by its ``identifier`` ("OBBall"): that string is what a
binding records (empty on < 4.4), and ``Action.copy()`` keeps slot
identifiers, so the ``.orig`` backup resolves the same slot.

What was run here: only the legacy branch (Debian's Blender 3.4.1, the
tests in tests/blender/). The slotted branch (every line under
``if SLOTTED``) is written from docs.blender.org/api/4.4, 4.5 and 5.0 and
has not run on a real 4.4+ Blender yet.

Main thread only (bpy data).
"""

import bpy

# Feature test as well as version: 4.3 had slots behind an experimental
# flag, with other names; 4.4 is the first release where every action is
# slotted.
SLOTTED = bpy.app.version >= (4, 4, 0) and hasattr(bpy.types, "ActionSlot")


def _anim_utils():
    from bpy_extras import anim_utils   # docs-verified (4.4, 4.5, 5.0)
    return anim_utils


# ---------------------------------------------------------------- slots

def slot_key(idb):
    """The identifier of the slot ``idb`` is animated by ("" on < 4.4,
    or when no slot is assigned)."""
    ad = getattr(idb, "animation_data", None)
    if not SLOTTED or ad is None:
        return ""
    slot = ad.action_slot                  # docs-verified (4.4+)
    return slot.identifier if slot is not None else ""


def find_slot(action, key):
    """The action's slot with identifier ``key``; with ``key`` empty, its
    only slot (a backup or a one-object action). None on < 4.4."""
    if not SLOTTED or action is None:
        return None
    slots = list(action.slots)             # docs-verified (4.4+)
    for s in slots:
        if s.identifier == key:
            return s
    return slots[0] if not key and len(slots) == 1 else None


def _bag(action, key, ensure=False):
    """The channelbag of slot ``key`` in ``action`` (None if it has none
    and ``ensure`` is false). The anim_utils helpers where this Blender
    has them (``action_get_channelbag_for_slot``: api/4.5 and 5.0 pages;
    ``action_ensure_channelbag_for_slot``: 5.0), else the strips'
    ``channelbag(slot, ensure=)`` (api/4.4 ActionKeyframeStrip)."""
    slot = find_slot(action, key)
    if slot is None:
        return None
    au = _anim_utils()
    get = getattr(au, "action_get_channelbag_for_slot", None)
    bag = get(action, slot) if get is not None else _strip_bag(action, slot)
    if bag is None and ensure:
        make = getattr(au, "action_ensure_channelbag_for_slot", None)
        bag = make(action, slot) if make is not None else _strip_bag(action, slot, True)
    return bag


def _strip_bag(action, slot, ensure=False):
    """The first keyframe strip's channelbag for ``slot`` (4.4 docs): with
    ``ensure``, a layer and a strip are made when the action has none."""
    for layer in action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(slot, ensure=False)
            if bag is not None:
                return bag
    if not ensure:
        return None
    layer = action.layers[0] if len(action.layers) else action.layers.new("Layer")
    strip = layer.strips[0] if len(layer.strips) else layer.strips.new(type='KEYFRAME')
    return strip.channelbag(slot, ensure=True)


# ---------------------------------------------------------------- F-curves

def channels(action, key=""):
    """The F-curves of ``action`` for slot ``key`` (every F-curve on
    < 4.4), as a list."""
    if action is None:
        return []
    if not SLOTTED:
        return list(action.fcurves)        # run here (3.4)
    bag = _bag(action, key)
    return list(bag.fcurves) if bag is not None else []


def find_fcurve(action, data_path, array_index, key=""):
    for fc in channels(action, key):
        if fc.data_path == data_path and fc.array_index == array_index:
            return fc
    return None


def new_fcurve(action, data_path, array_index, group="", key=""):
    """A new, empty F-curve in slot ``key``'s channels, in action group
    ``group`` (none when empty)."""
    if not SLOTTED:
        return action.fcurves.new(data_path, index=array_index,   # run here (3.4)
                                  action_group=group)
    bag = _bag(action, key, ensure=True)
    if bag is None:
        raise ValueError("action '%s' has no slot '%s'" % (action.name, key))
    return bag.fcurves.new(data_path, index=array_index,          # 4.4+ docs
                           group_name=group)


def group_name(fc):
    """The name of the F-curve's group, "" when it has none."""
    return fc.group.name if fc.group is not None else ""


def selected_fcurves(idb):
    """The F-curves of the action and slot ``idb`` is animated by that
    are selected in the Graph Editor or Dope Sheet."""
    ad = idb.animation_data
    if ad is None or ad.action is None:
        return []
    return [fc for fc in channels(ad.action, slot_key(idb)) if fc.select]


# ---------------------------------------------------------------- IDs

def action_of(idb):
    ad = getattr(idb, "animation_data", None)
    return ad.action if ad is not None else None


def assign(idb, action, key=""):
    """Makes ``idb`` play ``action`` through slot ``key`` (Compare and
    Revert switch between an action and its ``.orig`` copy). Blender 4.4+
    picks a slot by itself on assignment; setting it keeps the one the
    binding recorded even when the copy has several."""
    ad = idb.animation_data or idb.animation_data_create()
    ad.action = action
    if SLOTTED and key:
        slot = find_slot(action, key)
        if slot is not None and ad.action_slot != slot:
            ad.action_slot = slot              # docs-verified (4.4+)


def new_action(idb, name):
    """A new, empty action animating ``idb`` (tests and scripts build
    scenes with it). On 4.4+ it gets a slot for ``idb``."""
    act = bpy.data.actions.new(name)
    ad = idb.animation_data or idb.animation_data_create()
    ad.action = act
    if SLOTTED and ad.action_slot is None:
        slot = act.slots.new(id_type=idb.id_type, name=idb.name)  # 4.4+ docs
        ad.action_slot = slot
    return act
