"""The engine's shape (issue 10): no function in sim/ takes more than 8 parameters,
and the engine asks robots and controllers for what they offer instead of testing
their classes."""

import ast
from pathlib import Path

import twodof.sim

SIM = Path(twodof.sim.__file__).parent
ROBOT_AND_CONTROLLER_CLASSES = {
    "RigidRobot", "FlexibleRobot", "Planar2", "Scara4", "TimeVarying2", "CascadeController",
    "Controller2DOF", "PolynomialController", "PD", "PID", "DigitalController", "JointSS"}


def _functions():
    for path in sorted(SIM.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path.name, node


def test_no_function_in_sim_takes_more_than_8_parameters():
    too_many = []
    for name, fn in _functions():
        a = fn.args
        params = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs
                  if p.arg not in ("self", "cls")]
        params += [p.arg for p in (a.vararg, a.kwarg) if p is not None]
        if len(params) > 8:
            too_many.append(f"{name}:{fn.lineno} {fn.name} ({len(params)})")
    assert not too_many, too_many


def test_the_engine_tests_no_robot_or_controller_class():
    found = []
    for path in sorted(SIM.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "isinstance":
                names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
                names |= {n.attr for n in ast.walk(node.args[1]) if isinstance(n, ast.Attribute)}
                if names & ROBOT_AND_CONTROLLER_CLASSES:
                    found.append(f"{path.name}:{node.lineno}")
    assert not found, found
