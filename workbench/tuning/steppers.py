"""What a live experiment steps: a registered parameter or a variable by C path.

``make_stepper`` picks a parameter of the firmware when it has one of that name
(``Target.param_set``, within the registered range and type) and otherwise a variable of the
ELF (``Session.write_node``, range-checked by its C type and verified by reading it back).
Every check happens when the stepper is made, before anything is written, so a refused
experiment changes nothing; ``restore`` puts the base value back after the run, and only if a
write happened.
"""

from __future__ import annotations

from typing import Any

from firmware_bridge.api import LinkTarget
from firmware_bridge.errors import RemoteError
from firmware_bridge.params import ParamType
from firmware_bridge.protocol import Status
from workbench.acquire.session import Session, WriteRefused
from workbench.introspect.program import IntrospectError
from workbench.introspect.values import Codec, ValueInputError

from .experiments import StepSpec


class LiveError(ValueError):
    """An experiment that cannot run as asked; raised before anything was written."""



class Stepper:
    """One parameter or variable: checked up front, then set, then restored to its base."""

    kind = ""
    name = ""
    base = 0.0
    changed = False

    def set(self, value: float) -> float:
        raise NotImplementedError

    def restore(self) -> None:
        if self.changed:
            self.set(self.base)
            self.changed = False


class ParamStepper(Stepper):
    kind = "parameter"

    def __init__(self, target: Any, name: str, amplitude: float) -> None:
        self.target = target
        self.name = name
        info = target.params.info(name)
        if info.read_only:
            raise LiveError(f"parameter {name} is read-only")
        if info.type is ParamType.BOOL:
            raise LiveError(f"parameter {name} is a bool; a step needs a number")
        self.base = float(info.value)
        value = self.base + amplitude
        if info.type is not ParamType.F32 and value != round(value):
            raise LiveError(f"parameter {name} is an integer ({info.type.name}); "
                            f"{self.base:g} {amplitude:+g} is not")
        if not float(info.minimum) <= value <= float(info.maximum):
            raise LiveError(f"{name}: {self.base:g} {amplitude:+g} = {value:g} is outside its "
                            f"registered range {info.minimum:g}..{info.maximum:g}")
        self.is_int = info.type is not ParamType.F32

    def set(self, value: float) -> float:
        self.changed = True
        stored = float(self.target.params.set(self.name, round(value) if self.is_int else value))
        return stored


class VariableStepper(Stepper):
    kind = "variable"

    def __init__(self, session: Session, path: str, amplitude: float) -> None:
        self.session = session
        self.name = path
        node = session.resolve(path)
        var = node.variable
        if var.read_only or session.program.type_of(var).is_read_only or \
                node.type.is_read_only:
            raise LiveError(f"{path} is read-only ({var.section or 'const'})")
        kind = Codec.leaf_kind(node.type)
        if kind not in ("int", "float"):
            raise LiveError(f"{path} is a {node.type.spell()}; a step needs an integer or a "
                            "floating-point variable")
        self.node = node
        self.is_int = kind == "int"
        self.base = float(session.read_node(node))
        value = self.base + amplitude
        if self.is_int and value != round(value):
            raise LiveError(f"{path} is an integer ({node.type.spell()}); "
                            f"{self.base:g} {amplitude:+g} is not")
        try:  # exactly the checks a write makes; its one-off lookups happen now, not mid-run
            session.check(node, self._text(value))
        except (ValueInputError, WriteRefused) as exc:
            raise LiveError(f"{path}: {self.base:g} {amplitude:+g} does not fit: {exc}") from None

    def _text(self, value: float) -> str:
        return str(round(value)) if self.is_int else repr(float(value))

    def set(self, value: float) -> float:
        self.changed = True
        return float(self.session.write_node(self.node, self._text(value)))


def make_stepper(spec: StepSpec, target: LinkTarget, session: Session | None) -> Stepper:
    name = spec.variable.strip()
    has_params = target.params is not None
    if has_params:
        try:
            return ParamStepper(target, name, spec.amplitude)
        except RemoteError as exc:
            if exc.status != Status.UNKNOWN_PARAM:
                raise  # not a parameter: a C path, perhaps; any other refusal is real
    if session is None:
        raise LiveError(f"no parameter named {name!r}, and without an ELF no variable either")
    try:
        return VariableStepper(session, name, spec.amplitude)
    except IntrospectError as exc:
        what = "no parameter or variable" if has_params else "no variable"
        raise LiveError(f"{what} named {name!r}: {exc}") from None
