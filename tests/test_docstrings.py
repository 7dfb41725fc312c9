"""Every public class, function and method of the library has a docstring."""

import importlib
import inspect
import pkgutil

import pytest

import wbc

#: every module, found by walking the packages; wbc.tasks and wbc.robots too, whose folders (tasks/,
#: robots/) are not under wbc/ in the editable install
ROOTS = (wbc, wbc.tasks, wbc.robots)
MODULES = sorted({m.name for root in ROOTS for m in pkgutil.walk_packages(root.__path__, f"{root.__name__}.")}
                 | {root.__name__ for root in ROOTS})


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
