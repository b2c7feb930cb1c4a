"""Which fingers close on a grasp: none resting on an upward-facing surface (the 45 deg rule against the
face's tilt), none whose human partner did not touch the object (each joint held exactly when every tip it
moves holds, the tips a joint moves found by finite differences of the forward kinematics); a finger off the
object closes towards it (its tip's motion under its own joints, by finite differences, against the exact
normal of a sphere beside it); a finger whose closing goes steeply down closes the part of its own joints that
goes most into the object (every part's tip motion by finite differences, against the exact normal)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics
from electrograsp.transfer import (
    Demonstration,
    Encoding,
    closing_direction,
    demonstrated_closing,
    grasp_closing,
    point_pairs,
    resting_tips,
)
from electrograsp.transfer.closing import (
    AIM_GAP,
    AIM_MARGIN,
    AIM_RANGE,
    AIM_REACH,
    AIM_STEPS,
    CONTACT_POTENTIAL,
    MAX_OWN_JOINTS,
    NORMAL_FROM_OFFSET,
    RESTING_ANGLE_DEG,
)

#: The human hand's length [m] in the tests (the Metamorphic's pairs are the same at any length).
HAND_LENGTH = 0.185
#: Tilts this close to the rule's angle are left out: the face's normal is exact, the rule's edge is not the test.
ANGLE_MARGIN_DEG = 2.0
#: The test box's edge [m]: the tip sits over its face's centre, far from the edges.
BOX_EDGE = 0.1
#: Finite-difference step of the joints [rad] and the motion below which a tip did not move [m].
FD_STEP, FD_MOVED = 1e-4, 1e-9
#: Potentials of a touching and of a curled-away human fingertip [V].
TOUCHING_V, AWAY_V = 0.98, 0.6
#: Radius [m] and subdivisions of the test sphere beside a fingertip: its faces' normals are within ~4 deg of
#: the exact radial one ...
SPHERE_R, SPHERE_SUBDIV = 0.01, 4
#: ... and its mesh is within this of the exact sphere [m] (plus the closing's own margin, AIM_MARGIN).
MESH_TOLERANCE = 0.0015
#: A sphere within acos(this) of the tip's motion, or of its opposite, is clearly ahead or behind.
CLEARLY = 0.9
#: Cosines this close to a decision's edge (the down rule's 45 deg, which part goes most into the sphere) are left
#: out: the mesh's normals are within a few degrees of the exact ones, the edge is not the test.
COS_MARGIN = 0.05


@pytest.fixture(scope="module")
def sdh():
    model = robots.load("schunk_sdh")
    return model, Kinematics(model)


@pytest.fixture(scope="module")
def metamorphic():
    model = robots.load("kcl_metamorphic")
    return model, Kinematics(model), robots.load("human_hand", hand_length=HAND_LENGTH)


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
    # The plan's and the baselines' rule: the same, with the pairs from the demonstration's own hand.
    demo = Demonstration(np.array([0.0, 1.0]), np.zeros((2, human_model.dof)), HAND_LENGTH, np.eye(4))
    assert np.array_equal(demonstrated_closing(demo, model, q, far, np.eye(4), human, kinematics=kin), expect)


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


def test_a_human_point_touches_from_the_contact_potential_on_at_the_last_slice():
    """The last slice decides (an earlier touch does not count); CONTACT_POTENTIAL itself touches."""
    from electrograsp.transfer import PointPair
    from electrograsp.transfer.closing import human_touches

    names = ("thumb_tip",)
    pair = PointPair("thumb_tip", "thumb_tip", "thumb", "tip")
    for last, first, touches in ((CONTACT_POTENTIAL, 0.0, True), (np.nextafter(CONTACT_POTENTIAL, 0.0), 1.0, False),
                                 (1.0, 0.2, True)):
        uvp = np.zeros((2, 1, 3))
        uvp[:, 0, 2] = first, last
        human = Encoding(np.array([0.0, 1.0]), names, uvp, np.zeros((2, 1, 3)), np.zeros(2), np.zeros((2, 3)),
                         np.zeros((2, 1), bool))
        assert human_touches(human, pair) is touches


def _own_joints(model, kin, q, name):
    """The joints that move the tip ``name`` and no other tip (by finite differences)."""
    k = _tips(model).index(name)
    own = []
    for j in range(model.dof):
        moved = _moved_tips(model, kin, q, j)
        if moved[k] and moved.sum() == 1:
            own.append(j)
    return own


def _tip_motion(model, kin, q, name, joints, direction):
    """The tip's displacement per radian along ``direction`` restricted to ``joints`` (central differences)."""
    d = np.zeros(model.dof)
    d[joints] = direction[joints]
    i = model.point_index(name)
    return (kin.points(q + FD_STEP * d)[0][i] - kin.points(q - FD_STEP * d)[0][i]) / (2 * FD_STEP)


def _nearest_to_ball(model, kin, q, name, joints, direction, centre):
    """The least distance [m] of the tip to the exact sphere (centre, SPHERE_R) along q + s direction on
    ``joints``, at the closing's AIM_STEPS steps s in (0, AIM_RANGE] [rad], within the joint limits."""
    d = np.zeros(model.dof)
    d[joints] = direction[joints]
    s = np.linspace(0.0, AIM_RANGE, AIM_STEPS + 1)[1:, None]
    pts = kin.points(np.clip(q + s * d, model.lower, model.upper))[:, model.point_index(name)]
    return float((np.linalg.norm(pts - centre, axis=1) - SPHERE_R).min())


@settings(max_examples=30, deadline=None)
@given(which=st.sampled_from(("thumb_tip", "index_tip", "little_tip")),
       direction=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda w: np.linalg.norm(w) > 0.1),
       gap=st.floats(AIM_GAP + 0.001, AIM_REACH - 0.001), mid=st.booleans())
def test_a_finger_off_the_object_closes_the_way_that_reaches_it(metamorphic, which, direction, gap, mid):
    """A sphere ``gap`` beside a tip, in any direction, the hand open or half closed: the finger's own joints
    close the other way exactly when that way brings the tip nearer the sphere (the exact sphere, not its mesh)
    than the start and than the closing's own way, by AIM_MARGIN; and where the sphere lies clearly behind the
    tip's motion, the finger turns."""
    model, kin, _ = metamorphic
    q = 0.5 * (model.lower + model.upper) if mid else model.home
    w = np.asarray(direction) / np.linalg.norm(direction)
    kinematic = closing_direction(model)
    own = _own_joints(model, kin, q, which)
    tip = kin.points(q)[0][model.point_index(which)]
    centre = tip + (gap + SPHERE_R) * w
    ahead = _nearest_to_ball(model, kin, q, which, own, kinematic, centre)
    back = _nearest_to_ball(model, kin, q, which, own, -kinematic, centre)
    margin = min(ahead, gap) - back - AIM_MARGIN  # > 0: the finger should turn
    assume(abs(margin) > MESH_TOLERANCE)
    ball = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIV, radius=SPHERE_R)
    ball.apply_translation(centre)
    v = _tip_motion(model, kin, q, which, own, kinematic)
    # "up" across both the sphere's direction and the tip's motion: the tip neither rests nor closes downwards
    got = grasp_closing(model, q, ball, np.eye(4), up=_across(w, v), kinematics=kin)
    assert np.array_equal(got[own], -kinematic[own] if margin > 0 else kinematic[own])
    if mid and v @ w < -CLEARLY * np.linalg.norm(v):  # clearly behind, and room to extend: it turns
        assert np.array_equal(got[own], -kinematic[own])


def test_a_tip_at_the_surface_keeps_its_closing(metamorphic):
    """A sphere behind the thumb's motion: within AIM_GAP of the surface the tip touches, beyond AIM_REACH the
    closing does not reach: there the finger closes as the kinematic closing; in between it turns (the hand half
    closed, so that the thumb has room to extend)."""
    model, kin, _ = metamorphic
    q = 0.5 * (model.lower + model.upper)
    kinematic = closing_direction(model)
    own = _own_joints(model, kin, q, "thumb_tip")
    v = _tip_motion(model, kin, q, "thumb_tip", own, kinematic)
    behind = -v / np.linalg.norm(v)  # the sphere on the side the closing leaves
    tip = kin.points(q)[0][model.point_index("thumb_tip")]
    for gap, turned in ((0.5 * AIM_GAP, False), (2 * AIM_GAP, True), (AIM_REACH + 0.005, False)):
        ball = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIV, radius=SPHERE_R)
        ball.apply_translation(tip + (gap + SPHERE_R) * behind)
        got = grasp_closing(model, q, ball, np.eye(4), up=_across(behind, behind), kinematics=kin)
        assert np.array_equal(got[own], -kinematic[own] if turned else kinematic[own]), gap


def _across(a, b):
    """A unit vector perpendicular to both ``a`` and ``b`` (to ``a`` alone where they are parallel)."""
    c = np.cross(a, b)
    if np.linalg.norm(c) < 1e-6 * np.linalg.norm(a) * max(np.linalg.norm(b), 1e-12):
        c = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 * np.linalg.norm(a) else [0.0, 1.0, 0.0])
    return c / np.linalg.norm(c)


@settings(max_examples=40, deadline=None)
@given(which=st.sampled_from(("thumb_tip", "index_tip", "little_tip")),
       side=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda w: np.linalg.norm(w) > 0.1),
       gap=st.floats(NORMAL_FROM_OFFSET + 0.0005, AIM_GAP - 0.0005), bent=st.floats(0.2, 0.8),
       tilt=st.floats(0.0, RESTING_ANGLE_DEG - 5.0), hint=st.integers(0, 14))
def test_a_finger_closing_steeply_down_closes_the_part_of_its_joints_that_goes_into_the_object(
        metamorphic, which, side, gap, bent, tilt, hint):
    """The table's "up" within 40 deg of against the tip's closing motion (the closing goes steeply down; tilted
    towards one part of its joints' motion, so that some parts may not), and a sphere touching the tip (within
    AIM_GAP: the aim rule leaves it) from any side, mostly on the side that part turns to: the finger's own joints
    close exactly the part of them whose tip motion (with the joints it shares, the little's palm fold) goes most
    into the sphere, among the parts not within 45 deg of straight down; the rest of them hold, all of them where
    no such part approaches the sphere. (The fingers beside it, as near the sphere, follow the same rules.)"""
    model, kin, _ = metamorphic
    q = model.lower + bent * (model.upper - model.lower)  # the hand part closed: its joints' motions differ
    kinematic = closing_direction(model)
    own = _own_joints(model, kin, q, which)
    assert 1 <= len(own) <= MAX_OWN_JOINTS
    every = list(range(model.dof))

    def motion(part):  # the tip's motion when its own joints close only ``part``
        return _tip_motion(model, kin, q, which, [j for j in every if j not in own or j in part], kinematic)

    def part_of(mask):  # the own joints whose bits ``mask`` sets
        return [j for b, j in enumerate(own) if mask >> b & 1]

    v = motion(own)
    v = v / np.linalg.norm(v)
    mask = hint % (2 ** len(own) - 1) + 1
    hinted = motion(part_of(mask))
    away = hinted - (hinted @ v) * v
    away = away / np.linalg.norm(away) if np.linalg.norm(away) > FD_MOVED else _across(v, v)
    up = -np.cos(np.radians(tilt)) * v + np.sin(np.radians(tilt)) * away
    # the sphere on any side, mostly beside the closing, where the hinted part's motion turns from it
    w = np.asarray(side) / np.linalg.norm(side) + 1.5 * away
    assume(np.linalg.norm(w) > 0.1)
    w = w / np.linalg.norm(w)
    cos45 = np.cos(np.radians(RESTING_ANGLE_DEG))
    assume(w @ -up < cos45 - COS_MARGIN)  # the tip does not rest on the sphere (its outward normal -w is not up)
    parts, into, edge = [[]], [0.0], [False]  # no part (all hold) stands at 0
    for mask in range(1, 2 ** len(own)):
        part = part_of(mask)
        u = motion(part)
        if np.linalg.norm(u) < FD_MOVED:
            continue
        u = u / np.linalg.norm(u)
        if u @ up < -cos45 - COS_MARGIN:
            continue  # this part goes down too
        parts.append(part)
        into.append(float(u @ w))  # into the sphere: along w, from the tip towards its centre
        edge.append(bool(u @ up < -cos45 + COS_MARGIN))  # too near 45 deg to tell
    ranked = np.argsort(into)[::-1]
    clear = [k for k in ranked if not edge[k]]
    assume(ranked[0] == clear[0])  # the best part is clearly not going down (the ones near the edge lose)...
    assume(len(clear) == 1 or into[clear[0]] - into[clear[1]] > COS_MARGIN)  # ... and clearly the best
    best = parts[clear[0]]
    tip = kin.points(q)[0][model.point_index(which)]
    ball = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIV, radius=SPHERE_R)
    ball.apply_translation(tip + (gap + SPHERE_R) * w)
    got = grasp_closing(model, q, ball, np.eye(4), up=up, kinematics=kin)
    event(f"{which}: closes {len(best)} of its {len(own)} own joints")
    expect = np.where(np.isin(own, best), kinematic[own], 0.0)
    assert np.array_equal(got[own], expect), (which, [model.actuated[j] for j in best])
