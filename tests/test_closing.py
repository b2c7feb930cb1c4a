"""Which fingers close on a grasp: none resting on an upward-facing surface (the 45 deg rule against the
face's tilt), none whose human partner did not touch the object (each joint held exactly when every tip it
moves holds, the tips a joint moves found by finite differences of the forward kinematics)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics
from electrograsp.transfer import Encoding, closing_direction, grasp_closing, point_pairs, resting_tips
from electrograsp.transfer.closing import CONTACT_POTENTIAL, RESTING_ANGLE_DEG

#: Tilts this close to the rule's angle are left out: the face's normal is exact, the rule's edge is not the test.
ANGLE_MARGIN_DEG = 2.0
#: The test box's edge [m]: the tip sits over its face's centre, far from the edges.
BOX_EDGE = 0.1
#: Finite-difference step of the joints [rad] and the motion below which a tip did not move [m].
FD_STEP, FD_MOVED = 1e-4, 1e-9
#: Potentials of a touching and of a curled-away human fingertip [V].
TOUCHING_V, AWAY_V = 0.98, 0.6


@pytest.fixture(scope="module")
def sdh():
    model = robots.load("schunk_sdh")
    return model, Kinematics(model)


@pytest.fixture(scope="module")
def metamorphic():
    model = robots.load("kcl_metamorphic")
    return model, Kinematics(model), robots.load("human_hand", hand_length=0.185)


def _tips(model):
    return [p.name for p in model.points if p.role.endswith("_tip")]


def _box_under(tip_pos, tilt_deg, offset):
    """A box whose top face, tilted ``tilt_deg`` about y, has ``tip_pos`` ``offset`` [m] along its normal over
    the face's centre (negative: inside); returns the box and the face's outward normal."""
    rot = trimesh.transformations.rotation_matrix(np.radians(tilt_deg), [0.0, 1.0, 0.0])[:3, :3]
    normal = rot @ np.array([0.0, 0.0, 1.0])
    centre = tip_pos - (offset + BOX_EDGE / 2) * normal
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, centre
    return trimesh.creation.box(extents=[BOX_EDGE] * 3, transform=pose), normal


@settings(max_examples=30, deadline=None)
@given(tilt=st.floats(0.0, 90.0).filter(lambda a: abs(a - RESTING_ANGLE_DEG) > ANGLE_MARGIN_DEG),
       offset=st.floats(-0.002, 0.02), which=st.integers(0, 2))
def test_a_tip_rests_on_a_face_exactly_when_the_face_is_within_45_deg_of_up(sdh, tilt, offset, which):
    model, kin = sdh
    q = model.home
    name = _tips(model)[which]
    tip = kin.points(q)[0][model.point_index(name)]
    box, _ = _box_under(tip, tilt, offset)
    rest = resting_tips(model, q, box, np.eye(4), kinematics=kin)
    assert rest[name] == (tilt < RESTING_ANGLE_DEG)


def test_up_is_the_tables_normal_not_the_object_frames_z(sdh):
    model, kin = sdh
    name = _tips(model)[0]
    tip = kin.points(model.home)[0][model.point_index(name)]
    box, normal = _box_under(tip, 0.0, 0.001)  # the face is up (+z)
    assert resting_tips(model, model.home, box, np.eye(4), kinematics=kin)[name]
    assert not resting_tips(model, model.home, box, np.eye(4), up=(1.0, 0.0, 0.0), kinematics=kin)[name]
    # the base moved into the object frame moves the tip with it: a box shifted along with it gives the same answer
    shift = np.eye(4)
    shift[:3, 3] = [0.3, -0.2, 0.1]
    moved = box.copy().apply_transform(shift)
    assert resting_tips(model, model.home, moved, shift, kinematics=kin)[name]


def _moved_tips(model, kin, q, j):
    """Which tips joint j moves, by central differences of the forward kinematics."""
    idx = [model.point_index(n) for n in _tips(model)]
    dq = np.zeros(model.dof)
    dq[j] = FD_STEP
    d = kin.points(q + dq)[0][idx] - kin.points(q - dq)[0][idx]
    return np.linalg.norm(d, axis=1) > FD_MOVED


@settings(max_examples=20, deadline=None)
@given(away=st.sets(st.sampled_from(("thumb", "index", "middle", "ring", "little"))))
def test_the_fingers_whose_human_partner_did_not_touch_hold_and_only_they(metamorphic, away):
    model, kin, human_model = metamorphic
    q = model.home
    pairs = point_pairs(human_model, model, ("tip",))
    names = tuple(p.human for p in pairs)
    uvp = np.zeros((2, len(names), 3))
    uvp[:, :, 2] = [AWAY_V if p.finger in away else TOUCHING_V for p in pairs]
    human = Encoding(np.array([0.0, 1.0]), names, uvp, np.zeros((2, len(names), 3)), np.zeros(2), np.zeros((2, 3)),
                     np.zeros((2, len(names)), bool))
    far = trimesh.creation.box(extents=[BOX_EDGE] * 3)
    far.apply_translation([2.0, 0.0, 0.0])  # beside the hand, far: no tip rests on it
    got = grasp_closing(model, q, far, np.eye(4), human=human, pairs=pairs, kinematics=kin)
    kinematic = closing_direction(model)
    tips = _tips(model)
    holding = np.array([any(p.robot == t and p.finger in away for p in pairs) for t in tips])
    expect = kinematic.copy()
    for j in range(model.dof):
        moved = _moved_tips(model, kin, q, j)
        if moved.any() and holding[moved].all():
            expect[j] = 0.0
    if not expect.any():  # every finger would hold: all close instead
        expect = kinematic
    assert np.array_equal(got, expect), sorted(away)
    assert AWAY_V < CONTACT_POTENTIAL <= TOUCHING_V


def test_a_grasp_with_every_finger_holding_closes_them_all(sdh):
    model, kin = sdh
    q = model.home
    tips = kin.points(q)[0][[model.point_index(n) for n in _tips(model)]]
    # a slab under the hand, its top face just under the lowest tip: every tip over an upward face
    low = tips[:, 2].min()
    slab = trimesh.creation.box(extents=[1.0, 1.0, BOX_EDGE])
    slab.apply_translation([*tips[:, :2].mean(axis=0), low - 0.001 - BOX_EDGE / 2])
    assert all(resting_tips(model, q, slab, np.eye(4), kinematics=kin).values())
    assert np.array_equal(grasp_closing(model, q, slab, np.eye(4), kinematics=kin), closing_direction(model))


def test_no_human_and_nothing_resting_is_the_kinematic_closing(metamorphic):
    model, kin, _ = metamorphic
    far = trimesh.creation.box(extents=[BOX_EDGE] * 3)
    far.apply_translation([2.0, 0.0, 0.0])
    assert np.array_equal(grasp_closing(model, model.home, far, np.eye(4), kinematics=kin), closing_direction(model))


def test_bad_input_is_refused_with_what_is_valid(metamorphic):
    model, kin, human_model = metamorphic
    box = trimesh.creation.box(extents=[BOX_EDGE] * 3)
    with pytest.raises(InvalidInputError, match="finite joint values"):
        resting_tips(model, np.full(model.dof, np.nan), box, np.eye(4))
    with pytest.raises(InvalidInputError, match="non-zero 3-vector"):
        resting_tips(model, model.home, box, np.eye(4), up=(0.0, 0.0, 0.0))
    pairs = point_pairs(human_model, model, ("tip",))
    empty = Encoding(np.array([0.0]), ("wrist",), np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.zeros(1),
                     np.zeros((1, 3)), np.zeros((1, 1), bool))
    with pytest.raises(InvalidInputError, match="the encoding has no point"):
        grasp_closing(model, model.home, box, np.eye(4), human=empty, pairs=pairs, kinematics=kin)
