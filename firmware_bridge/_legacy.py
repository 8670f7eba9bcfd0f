"""The old flat ``Target`` methods, kept while callers move to the parts; to be deleted.

``Target`` once offered ``param_set``, ``walk``, ``status()`` and the like itself. They now live
in its parts (``target.params``, ``target.log``, ``target.status``) and in the humanoid
extension (``humanoid.HumanoidMotion``). Until every caller uses those, this mixin forwards the
old names, and ``LegacyStatusClient`` keeps ``target.status()`` working (``target.status`` is
now the status part). Nothing new may use them: delete this module once no caller does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .api import ParamKey, ParamScalar
from .messages import StatusClient
from .protocol import LogLevel, StatusRecord

if TYPE_CHECKING:
    from .engine import RequestEngine
    from .humanoid import HeadPath, HumanoidMotion, MotionModule, MotionState, SpecialActionInfo
    from .params import ParamClient, ParamInfo


class LegacyStatusClient(StatusClient):
    """A status part that can still be called like the old ``Target.status()``."""

    def __call__(self) -> StatusRecord:
        return self.get()


class LegacyTargetMethods:
    """Old ``Target`` method names, forwarding to the parts; see the module docstring."""

    def _legacy_params(self) -> ParamClient:
        from .params import ParamClient

        client = getattr(self, "params", None)
        return client if client is not None else ParamClient(self._legacy_engine())

    def _legacy_engine(self) -> RequestEngine:
        return self  # type: ignore[return-value]

    def _legacy_motion(self) -> HumanoidMotion:
        from .humanoid import HumanoidMotion

        return HumanoidMotion(self._legacy_engine())

    def _legacy_status(self) -> StatusClient:
        return StatusClient(self._legacy_engine())

    # --- parameters: target.params.* -----------------------------------------------------

    def param_count(self) -> int:
        return self._legacy_params().count()

    def param_info(self, key: ParamKey) -> ParamInfo:
        return self._legacy_params().info(key)

    def param_list(self) -> list[ParamInfo]:
        return self._legacy_params().list()

    def param_get(self, key: ParamKey) -> ParamScalar:
        return self._legacy_params().get(key)

    def param_set(self, key: ParamKey, value: ParamScalar) -> ParamScalar:
        return self._legacy_params().set(key, value)

    def param_save(self) -> None:
        self._legacy_params().save()

    def param_load(self) -> None:
        self._legacy_params().load()

    def param_defaults(self) -> None:
        self._legacy_params().defaults()

    # --- log and status: target.log.set_level, target.status.set_period --------------------

    def set_log_level(self, level: LogLevel | int | str) -> None:
        from .messages import LogClient

        LogClient(self._legacy_engine()).set_level(level)

    def set_status_period(self, period_ms: int) -> int:
        return self._legacy_status().set_period(period_ms)

    # --- motion: humanoid.HumanoidMotion(target).* ---------------------------------------

    def select_module(self, module: MotionModule | int) -> tuple[int, int]:
        return self._legacy_motion().select(module)

    def walk(self, vx: float, vy: float = 0.0, vyaw: float = 0.0) -> tuple[float, float, float]:
        return self._legacy_motion().walk(vx, vy, vyaw)

    def stop_motion(self) -> tuple[int, int]:
        return self._legacy_motion().stop()

    def special_action(self, action: int | str) -> int:
        return self._legacy_motion().special_action(action)

    def special_action_info(self, action_id: int) -> SpecialActionInfo:
        return self._legacy_motion().special_action_info(action_id)

    def head_path(self, path: HeadPath | int, pan_deg: float = 0.0, tilt_deg: float = 0.0,
                  time_ms: int = 500) -> int:
        return self._legacy_motion().head_path(path, pan_deg, tilt_deg, time_ms)

    def set_torque(self, on: bool) -> bool:
        return self._legacy_motion().set_torque(on)

    def calibrate_gyro(self, cycles: int = 100) -> None:
        self._legacy_motion().calibrate_gyro(cycles)

    def emergency_stop(self) -> None:
        self._legacy_motion().emergency_stop()

    def motion_state(self) -> MotionState:
        return self._legacy_motion().state()
