"""Shared fixtures of the electrostatics tests: charged objects, each solved once per session.

Every object is charged with ``cache=False`` (or a session temporary folder for the bake), so no test
reads or writes the user's cache, and no result of an earlier run can mask a regression.

Hypothesis runs derandomized (profile "ci", the default; ``--hypothesis-profile=explore`` draws new examples):
a fresh clone must give the same result every time, and a property test that a new random draw breaks is
a finding to examine, not a coin toss of the CI.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from electrograsp.electrostatics import ChargedObject, charge
from electrograsp.objects import cube, sphere, torus

settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("ci")

#: Radius [m] of the charged test sphere (an icosphere, every vertex on the sphere).
SPHERE_RADIUS = 0.05
#: Radius of the bigger concentric sphere of the correspondence tests, in units of SPHERE_RADIUS.
BIG_SPHERE_FACTOR = 2.5
#: Resolution of the baked field shared by the bake tests (the brief's "resolution 32").
BAKE_RESOLUTION = 32


@pytest.fixture(scope="session")
def sphere3() -> ChargedObject:
    """Icosphere of radius SPHERE_RADIUS, subdivisions 3 (1280 triangles)."""
    return charge(sphere(radius=SPHERE_RADIUS, subdivisions=3), cache=False)


@pytest.fixture(scope="session")
def sphere4() -> ChargedObject:
    """Icosphere of radius SPHERE_RADIUS, subdivisions 4 (5120 triangles)."""
    return charge(sphere(radius=SPHERE_RADIUS, subdivisions=4), cache=False)


@pytest.fixture(scope="session")
def big_sphere() -> ChargedObject:
    """Concentric icosphere of radius BIG_SPHERE_FACTOR * SPHERE_RADIUS, subdivisions 2 (320 triangles)."""
    return charge(sphere(radius=BIG_SPHERE_FACTOR * SPHERE_RADIUS, subdivisions=2), cache=False)


@pytest.fixture(scope="session")
def unit_cube() -> ChargedObject:
    """The graded unit cube of the literature comparison: side 1 m, 20 x 20 squares a face (4800 triangles)."""
    return charge(cube(side=1.0, n=20), cache=False)


@pytest.fixture(scope="session")
def charged_torus() -> ChargedObject:
    """The default torus (3072 triangles): a saddle of the field at its centre."""
    return charge(torus(), cache=False)


@pytest.fixture(scope="session")
def charged_bowl() -> ChargedObject:
    """The default bowl (3552 triangles): a deep cavity, the non-convex test object."""
    return charge("bowl", cache=False)


@pytest.fixture(scope="session")
def bake_dir(tmp_path_factory) -> Path:
    """A session cache folder for the shared baked field."""
    return tmp_path_factory.mktemp("bake-cache")


@pytest.fixture(scope="session")
def baked_sphere(sphere3, bake_dir):
    """``sphere3`` baked at BAKE_RESOLUTION into ``bake_dir`` (built once, read back by the cache test)."""
    return sphere3.bake(resolution=BAKE_RESOLUTION, cache=bake_dir)


@pytest.fixture(scope="session")
def sphere_radius() -> float:
    """SPHERE_RADIUS [m], for tests that need the exact radius of ``sphere3`` / ``sphere4``."""
    return SPHERE_RADIUS


@pytest.fixture(scope="session")
def big_sphere_radius() -> float:
    """The radius [m] of ``big_sphere``."""
    return BIG_SPHERE_FACTOR * SPHERE_RADIUS


@pytest.fixture()
def rng() -> np.random.Generator:
    """A seeded generator: every random test input is reproducible."""
    return np.random.default_rng(20240611)


#: The synthetic capture shared by the capture and transfer tests: short, markers only.
SYNTH_GRASP = "sphere_three_finger"


@pytest.fixture(scope="session")
def sphere_capture(tmp_path_factory):
    """(capture folder, ingested session) of a short synthetic three-finger grasp of the sphere."""
    from capture.ingest import ingest
    from capture.synth import SynthParams, synth_capture
    from electrograsp.objects import named

    params = SynthParams(grasp=SYNTH_GRASP, reach_s=0.5, hold_s=0.1, seed=3)
    folder = synth_capture(tmp_path_factory.mktemp("synth"), params, depth=False)
    truth = np.load(folder / "truth.npz")
    mesh = named("sphere")
    mesh.apply_transform(truth["world_from_object"])
    return folder, params, ingest(folder / "liberty.bin", None, object_mesh=mesh, object_name="sphere")


#: Threads of the hil mocks and python-can that a test must not leave running.
CAN_THREAD_PREFIXES = ("MockSdh", "MockDrives", "Notifier")


@pytest.fixture
def no_can_leaks():
    """Fail a test that leaves a virtual CAN bus open or one of the mocks' threads running."""
    import threading
    import time

    import can

    channels = set(can.interfaces.virtual.channels)
    yield
    deadline = time.monotonic() + 3.0
    while True:
        alive = [t.name for t in threading.enumerate() if t.name.startswith(CAN_THREAD_PREFIXES)]
        if not alive or time.monotonic() > deadline:
            break
        time.sleep(0.01)
    assert not alive, f"threads still running: {alive}"
    leaked = set(can.interfaces.virtual.channels) - channels
    assert not leaked, f"virtual buses left open on channels {leaked}"
