"""Every public class, function and method of the library has a docstring."""

import importlib
import inspect

import pytest

MODULES = ["wbc.collision.geometry", "wbc.collision.kernels", "wbc.collision.pairs", "wbc.collision.repulsion",
           "wbc.collision.externals", "wbc.collision.environment", "wbc.sim.human", "wbc.kinematic.state",
           "wbc.kinematic.tasks", "wbc.kinematic.avoidance", "wbc.kinematic.limits", "wbc.kinematic.controller",
           "wbc.kinematic.scenarios", "wbc.kinematic.kernels",
           "wbc.model.skeleton", "wbc.model.robot", "wbc.model.spec", "wbc.model.urdf",
           "wbc.state.state", "wbc.state.kernels", "wbc.state.views",
           "wbc.qp.problem", "wbc.qp.constraints.base", "wbc.qp.constraints.pairs", "wbc.qp.constraints.joints",
           "wbc.qp.constraints.torque", "wbc.qp.solvers", "wbc.qp.solvers.base", "wbc.qp.solvers.proxqp",
           "wbc.qp.solvers.qpsolvers_backend", "wbc.control.priority", "wbc.control.controller",
           "wbc.sim.simulator", "wbc.sim.scenarios", "wbc.sim.report", "wbc.viz.meshes", "wbc.viz.scene",
           "wbc.viz.html", "wbc.viz.server", "wbc.viz.live", "wbc.model.fit.capsule", "wbc.model.fit.link_points",
           "wbc.model.fit.split", "wbc.cli", "wbc.checks",
           "wbc.robots", "wbc.tasks.base", "wbc.tasks.gravity", "wbc.tasks.cartesian_impedance",
           "wbc.tasks.joint_posture", "wbc.tasks.skeleton_avoidance"]


def public_members(module):
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isclass(obj):
            yield f"{module.__name__}.{name}", obj
            for mname, member in vars(obj).items():
                if not mname.startswith("_") and (inspect.isfunction(member) or isinstance(member, property)):
                    yield f"{module.__name__}.{name}.{mname}", member
        elif inspect.isfunction(obj) or hasattr(obj, "py_func"):
            yield f"{module.__name__}.{name}", obj


@pytest.mark.parametrize("module_name", MODULES)
def test_public_api_is_documented(module_name):
    module = importlib.import_module(module_name)
    assert module.__doc__ and module.__doc__.strip()
    missing = [name for name, obj in public_members(module)
               if not ((getattr(obj, "py_func", None) or obj).__doc__ or "").strip()]
    assert not missing, f"no docstring: {missing}"
