"""Enabling and disabling the extension: what it adds, and that it all goes again."""

import bpy
import pytest

import tendon_hand
from tendon_hand import blender as layer
from tendon_hand import handlers, menus, operators, panels, properties
from tendon_hand.core.anatomy import DIGITS, tendons
from tendon_hand.core.tendons import tendon_def

HANDLER_LISTS = ("frame_change_pre", "frame_change_post", "depsgraph_update_post", "load_post",
                 "undo_post", "redo_post")


def ours(list_name):
    return [h for h in getattr(bpy.app.handlers, list_name)
            if getattr(h, "__module__", "").startswith("tendon_hand")]


def menu_entries():
    return [f for f in bpy.types.VIEW3D_MT_armature_add._dyn_ui_initialize()
            if f is menus.draw_add_hand]


def leftovers():
    """Everything of the extension still registered, as readable strings."""
    found = [f"handler {n}" for n in HANDLER_LISTS for _ in ours(n)]
    if "tendon_hand" in bpy.types.Armature.bl_rna.properties:
        found.append("Armature.tendon_hand")
    if "tendon_hand" in bpy.types.Scene.bl_rna.properties:
        found.append("Scene.tendon_hand")
    for cls in (*properties.classes, *operators.classes, *panels.classes):
        if cls.is_registered:
            found.append(cls.__name__)
    if hasattr(bpy.types, "VIEW3D_PT_tendon_hand"):
        found.append("bpy.types.VIEW3D_PT_tendon_hand")
    found += [f"operator {name}" for name in dir(bpy.ops.tendon_hand)]
    found += ["menu entry"] * len(menu_entries())
    return found


def test_register_adds_everything(unregistered):
    tendon_hand.register()
    for name in HANDLER_LISTS:
        assert len(ours(name)) == 1, name
    assert "tendon_hand" in bpy.types.Armature.bl_rna.properties
    assert hasattr(bpy.types, "VIEW3D_PT_tendon_hand")
    assert {"add_hand", "add_metarig", "generate_rig", "load_spec", "reset_finger",
            "reset_hand", "key_hand", "clear_log"} <= set(dir(bpy.ops.tendon_hand))
    assert len(menu_entries()) == 1
    tendon_hand.unregister()
    assert leftovers() == []


def test_fifty_cycles_leave_nothing_behind(unregistered):
    counts = {n: len(getattr(bpy.app.handlers, n)) for n in HANDLER_LISTS}
    for _ in range(50):
        tendon_hand.register()
        tendon_hand.unregister()
    assert leftovers() == []
    assert {n: len(getattr(bpy.app.handlers, n)) for n in HANDLER_LISTS} == counts


def test_register_twice_and_unregister_twice_are_harmless(unregistered):
    tendon_hand.register()
    tendon_hand.register()
    assert all(len(ours(n)) == 1 for n in HANDLER_LISTS)
    assert len(menu_entries()) == 1
    tendon_hand.unregister()
    tendon_hand.unregister()
    assert leftovers() == []


def test_stale_handlers_of_a_reloaded_module_are_replaced(unregistered):
    def on_frame_change_post(*_args):  # what a previous copy of the module left behind
        pass

    on_frame_change_post.__module__ = handlers.__name__
    bpy.app.handlers.frame_change_post.append(on_frame_change_post)
    tendon_hand.register()
    assert ours("frame_change_post") == [handlers.on_frame_change_post]
    tendon_hand.unregister()
    assert ours("frame_change_post") == []


def test_registered_rig_data_survives_disable_enable(blender, add_hand):
    obj = add_hand()
    obj.data.tendon_hand.index.FDP = 0.3
    tendon_hand.unregister()
    tendon_hand.register()
    assert pytest.approx(0.3) == obj.data.tendon_hand.index.FDP
    assert layer.is_registered()


def test_tendon_properties(blender):
    data_type = bpy.types.Armature.bl_rna.properties["tendon_hand"].fixed_type
    for digit in DIGITS:
        group = data_type.properties[digit].fixed_type
        names = [p.identifier for p in group.properties if p.identifier not in ("rna_type", "name")]
        assert names == list(tendons(digit))
        for t in tendons(digit):
            prop = group.properties[t]
            assert (prop.hard_min, prop.hard_max, prop.default) == (0.0, 1.0, 1.0)
            assert prop.subtype == "FACTOR"
            assert prop.is_animatable
            assert prop.description == tendon_def(digit, t).tooltip
    assert data_type.properties["active_digit"].enum_items.keys() == list(DIGITS)


def test_operator_conventions(blender):
    for cls in operators.classes:
        name = cls.bl_idname.split(".")[1]
        assert cls.__name__ == f"TENDONHAND_OT_{name}"
        assert cls.bl_idname == f"tendon_hand.{name}"
        assert cls.__doc__ and cls.__doc__.strip(), cls
        # Every one of them changes data, so every one is an undo step.
        assert {"REGISTER", "UNDO"} <= cls.bl_options, cls


RIG_OPERATORS = ("reset_finger", "reset_hand", "key_hand", "clear_log")


@pytest.mark.parametrize("name", RIG_OPERATORS)
def test_poll_without_a_rig_explains_itself(blender, name):
    op = getattr(bpy.ops.tendon_hand, name)
    assert not op.poll()
    with pytest.raises(RuntimeError, match="Select a Tendon Hand rig"):
        op()


@pytest.mark.parametrize("name", RIG_OPERATORS)
def test_poll_with_a_plain_armature_active(blender, name):
    arm = bpy.data.armatures.new("Plain")
    obj = bpy.data.objects.new("Plain", arm)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    assert not getattr(bpy.ops.tendon_hand, name).poll()


def test_poll_with_the_rig_or_its_mesh_active(blender, add_hand):
    obj = add_hand()
    assert bpy.ops.tendon_hand.reset_hand.poll()
    mesh = bpy.data.objects.new("Skin", bpy.data.meshes.new("Skin"))
    bpy.context.scene.collection.objects.link(mesh)
    mesh.parent = obj
    bpy.context.view_layer.objects.active = mesh
    assert bpy.ops.tendon_hand.reset_hand.poll()
    mesh.parent = None
    mesh.modifiers.new("Armature", "ARMATURE").object = obj
    assert bpy.ops.tendon_hand.reset_hand.poll()


def test_generate_rig_poll_needs_a_metarig(blender, add_hand):
    add_hand()
    assert not bpy.ops.tendon_hand.generate_rig.poll()
