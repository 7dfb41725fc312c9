import pytest
import wbc.robots

from wbc.model.urdf import example_robot_data, load_urdf


@pytest.fixture(scope="session")
def justin():
    return wbc.robots.load("justin")


def build_baxter() -> wbc.Robot:
    """Baxter from example-robot-data (the ``robots`` extra, which make test installs): its own
    URDF limits (wrists 15 N m), its mimic fingers read into the coupling, a skeleton of seven
    capsules, both arms bent in front of the torso."""
    robots = example_robot_data()
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    model, coupling, offset = load_urdf(robots / "baxter_description" / "urdf" / "baxter.urdf")
    segments = [wbc.Segment("torso", "torso", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.17)]
    for side in ("left", "right"):
        segments += [wbc.Segment(f"{side}_upper", f"{side}_upper_elbow", (0.0, 0.0, -0.1), (0.0, 0.0, 0.25), 0.07),
                     wbc.Segment(f"{side}_fore", f"{side}_upper_forearm", (0.0, 0.0, -0.1), (0.0, 0.0, 0.25), 0.06),
                     wbc.Segment(f"{side}_hand", f"{side}_hand_link", (0.0, 0.0, -0.05), (0.0, 0.0, 0.12), 0.05)]
    arms = {s: {"joints": [f"{s}_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")], "tcp": f"{s}_gripper"}
            for s in ("left", "right")}
    sign = {"left": 1.0, "right": -1.0}
    neutral = {f"{s}_{j}": v * (sign[s] if j in ("s0", "e0") else 1.0) for s in ("left", "right")
               for j, v in (("s0", 0.3), ("s1", -0.6), ("e0", -0.3), ("e1", 1.6), ("w1", 0.6))}
    return wbc.Robot(model, segments, coupling=coupling, coupling_offset=offset, arms=arms, neutral=neutral,
                     name="baxter")


@pytest.fixture(scope="session")
def baxter():
    return build_baxter()
