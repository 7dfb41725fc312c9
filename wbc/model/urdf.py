"""Loading a URDF into pinocchio, with its ``<mimic>`` joints read into a linear coupling.

pinocchio 3.8 can build mimic joints into the model (``mimic=True``), but then ``data.J`` has
nv + 1 columns and ABA and computeMinverse refuse the model. Here the mimic joint stays an
ordinary joint of the model and becomes a coupled coordinate of :class:`wbc.Robot`:
q_mimic = multiplier q_joint + offset (URDF semantics), so it is neither dropped nor actuated.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import pinocchio as pin


def mimic_coupling(urdf: str | Path) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """The URDF's mimic joints as ({mimic joint: {followed joint: multiplier}}, {mimic joint: offset})."""
    try:
        root = ET.parse(str(urdf)).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ValueError(f"urdf {str(urdf)!r}: not a readable URDF (XML) file: {exc}") from None
    coupling: dict[str, dict[str, float]] = {}
    offset: dict[str, float] = {}
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if mimic is None:
            continue
        name, followed = joint.get("name"), mimic.get("joint")
        if not followed:
            raise ValueError(f"{urdf}: joint {name!r} has a <mimic> without a joint attribute")
        values = {}
        for attr, default in (("multiplier", 1.0), ("offset", 0.0)):
            try:
                values[attr] = float(mimic.get(attr, default))
            except ValueError:
                values[attr] = float("nan")
            if not math.isfinite(values[attr]):
                raise ValueError(f"{urdf}: joint {name!r}: <mimic {attr}> must be a finite number, "
                                 f"got {mimic.get(attr)!r}")
        coupling[name] = {followed: values["multiplier"]}
        offset[name] = values["offset"]
    return coupling, offset


def load_urdf(urdf: str | Path, package_dirs: Sequence[str | Path] = ()) -> tuple[pin.Model, dict, dict]:
    """(pinocchio model, mimic coupling, mimic offsets) of a URDF file; ``package://`` URIs are
    resolved in package_dirs."""
    if not isinstance(urdf, str | os.PathLike):
        raise ValueError(f"urdf must be a path to a URDF file, got {urdf!r}")
    urdf = Path(urdf)
    if not urdf.is_file():
        raise ValueError(f"urdf: no such file {str(urdf)!r}")
    coupling, offset = mimic_coupling(urdf)  # parses the XML first, for a clear message
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ValueError(f"urdf {str(urdf)!r}: pinocchio cannot build a model from it: {exc}") from None
    return model, coupling, offset


def example_robot_data() -> Path | None:
    """The ``robots`` folder of an installed example-robot-data (its URDFs and meshes, under
    share/example-robot-data/robots; the package has no Python loader), or None."""
    import sys

    for root in (*sys.path, sys.prefix):
        for share in (Path(root) / "cmeel.prefix" / "share", Path(root) / "share"):
            candidate = share / "example-robot-data" / "robots"
            if candidate.is_dir():
                return candidate
    return None
