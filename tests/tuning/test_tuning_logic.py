"""Qt-free tuning logic: controller discovery, linked edits with undo, gain sets, metrics."""

from __future__ import annotations

import numpy as np
import pytest

from firmware_bridge.params import ParamInfo, ParamType
from workbench.tuning import controllers, gainsets
from workbench.tuning.editor import GainEditor
from workbench.tuning.metrics import response


def info(pid: int, name: str, value: float = 0.0, lo: float = -2.0, hi: float = 2.0,
         ptype: ParamType = ParamType.F32) -> ParamInfo:
    return ParamInfo(pid, ptype, False, True, value, lo, hi, value, name, "", "")


REGISTRY = [
    info(0, "balance.enable", 1, 0, 1, ParamType.BOOL),
    info(1, "balance.output_limit", 0.2, 0.0, 0.5),
    info(2, "balance.ankle_pitch.kp", 0.08), info(3, "balance.ankle_pitch.kd", 0.0),
    info(4, "balance.ankle_roll.kp", 0.05), info(5, "balance.ankle_roll.kd", 0.0),
    info(6, "arm.left_elbow.kp", 1.0, 0, 5), info(7, "arm.right_elbow.kp", 1.0, 0, 5),
    info(8, "arm.left_elbow.enable", 1, 0, 1, ParamType.BOOL),
    info(9, "robot.adc_lpf_p", 40, 0, 100, ParamType.U8),
]


def test_discovery_follows_the_naming_convention() -> None:
    found = {c.name: c for c in controllers.discover(REGISTRY)}
    assert set(found) == {"balance.ankle_pitch", "balance.ankle_roll", "arm.left_elbow",
                          "arm.right_elbow"}
    ankle = found["balance.ankle_pitch"]
    assert set(ankle.gains) == {"kp", "kd"}
    assert ankle.enable == "balance.enable"  # inherited from the group
    assert ankle.output_limit is not None and ankle.output_limit.maximum == 0.5
    assert found["arm.left_elbow"].enable == "arm.left_elbow.enable"  # its own first
    assert found["arm.right_elbow"].enable is None
    assert controllers.partners(list(found.values())) == [
        ("balance.ankle_pitch", "balance.ankle_roll"), ("arm.left_elbow", "arm.right_elbow")]
    with pytest.raises(KeyError, match="unknown controller 'knee'"):
        controllers.select(list(found.values()), ["knee"])


def make_editor() -> GainEditor:
    found = controllers.discover(REGISTRY)
    return GainEditor(found, {i.name: float(i.value) for i in REGISTRY})


def test_linked_gains_move_together_and_undo_as_one_step() -> None:
    editor = make_editor()
    editor.link("balance.ankle_pitch", "balance.ankle_roll")
    writes = editor.set("balance.ankle_pitch.kp", 0.3)
    assert writes == {"balance.ankle_pitch.kp": 0.3, "balance.ankle_roll.kp": 0.3}
    assert editor.undo() == {"balance.ankle_pitch.kp": 0.08, "balance.ankle_roll.kp": 0.05}
    assert editor.redo() == writes
    editor.link("balance.ankle_pitch", "balance.ankle_roll", on=False)
    assert editor.set("balance.ankle_roll.kd", 0.01) == {"balance.ankle_roll.kd": 0.01}
    assert not editor.can_redo  # a new action clears redo


def test_edits_clamp_to_the_registered_range_and_revert_to_defaults() -> None:
    editor = make_editor()
    assert editor.set("arm.left_elbow.kp", 99.0) == {"arm.left_elbow.kp": 5.0}
    with pytest.raises(ValueError, match="finite"):
        editor.set("arm.left_elbow.kp", float("nan"))
    with pytest.raises(KeyError):
        editor.set("robot.adc_lpf_p", 3)
    assert editor.revert_to_defaults() == {"arm.left_elbow.kp": 1.0}
    assert editor.undo() == {"arm.left_elbow.kp": 5.0}


def test_gain_sets_round_trip_compare_and_reject_bad_files(tmp_path) -> None:
    store = gainsets.GainSetStore(tmp_path)
    a = gainsets.GainSet("soft ankles", {"balance.ankle_pitch.kp": 0.05}, "by hand")
    b = gainsets.GainSet("stiff", {"balance.ankle_pitch.kp": 0.2, "balance.hip_pitch.kp": 0.1})
    store.save(a)
    store.save(b)
    assert sorted(store.names()) == ["soft ankles", "stiff"]
    assert store.load("soft ankles") == a
    rows = {d.name: d for d in gainsets.compare([a, b])}
    assert rows["balance.ankle_pitch.kp"].values == (0.05, 0.2)
    assert rows["balance.hip_pitch.kp"].values == (None, 0.1)
    (tmp_path / "broken.json").write_text("{not json", encoding="utf-8")
    with pytest.raises(gainsets.GainSetError, match=r"broken\.json"):
        gainsets.load(tmp_path / "broken.json")
    assert sorted(store.names()) == ["soft ankles", "stiff"]  # listed around the damage


def test_metrics_of_a_known_second_order_step() -> None:
    t = np.arange(0, 5, 0.001)
    t0, zeta, wn = 1.0, 0.3, 8.0
    tau = np.clip(t - t0, 0, None)
    wd = wn * np.sqrt(1 - zeta**2)
    phi = np.arccos(zeta)
    y = np.where(t >= t0, 1 - np.exp(-zeta * wn * tau) * np.sin(wd * tau + phi)
                 / np.sqrt(1 - zeta**2), 0.0)
    m = response(t, y, t0, step=1.0)
    expected_overshoot = 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    assert m.overshoot_pct == pytest.approx(expected_overshoot, rel=1e-3)
    assert m.peak_time_s == pytest.approx(np.pi / wd, abs=2e-3)
    # The 5 % envelope bound: settling no later than ln(0.05 sqrt(1-z^2)) / (-z wn).
    assert m.settling_time_s is not None
    assert m.settling_time_s <= np.log(0.05 * np.sqrt(1 - zeta**2)) / (-zeta * wn) + 1e-3
    with pytest.raises(ValueError, match="no samples"):
        response(t, y, 10.0)


def test_compare_sets_side_by_side_with_the_target() -> None:
    a = gainsets.GainSet("a", {"x.kp": 0.1, "x.kd": 0.01})
    b = gainsets.GainSet("b", {"x.kp": 0.1, "x.kd": 0.02, "y.kp": 1.0})
    # The target holds float32: 0.1 comes back as 0.10000000149..., which is not a difference.
    now = {"x.kp": float(np.float32(0.1)), "x.kd": 0.02, "y.kp": 1.5}
    table = gainsets.compare_sets([a, b], now)
    assert table.columns == ("a", "b", "target now")
    rows = {r.name: r for r in table.rows}
    assert set(rows) == {"x.kp", "x.kd", "y.kp"}
    assert not rows["x.kp"].differs
    assert rows["x.kd"].differs and rows["x.kd"].differs_at(1) and rows["x.kd"].differs_at(2)
    assert rows["y.kp"].values == (None, 1.0, 1.5) and rows["y.kp"].differs
    assert [r.name for r in table.differing] == ["x.kd", "y.kp"]
    text = table.as_text().splitlines()
    assert text[1].startswith("* x.kd") and text[2].startswith("  x.kp")
    exact = gainsets.compare_sets([a], now, tolerance=0.0)  # rows: what the saved set has
    assert {r.name for r in exact.differing} == {"x.kp", "x.kd"}


def test_cma_stays_in_the_ranges_and_repeats_for_a_seed() -> None:
    from workbench.tuning.autotune import Evaluator
    from workbench.tuning.controllers import Gain
    from workbench.tuning.population import cma_search

    gains = [Gain("a.kp", "kp", -2.0, 2.0, 0.03, "", ""),
             Gain("a.kd", "kd", -0.2, 0.2, 0.0, "", "")]

    class Analytic(Evaluator):
        """A cost whose optimum (kp 5, kd -1) lies outside both ranges."""

        def __init__(self, budget: int) -> None:
            super().__init__(["a.kp", "a.kd"], {}, budget, 0, (), None, None, None, None)
            self.seen: list[dict[str, float]] = []

        def _evaluate(self, todo, specs):
            self.seen += todo
            return [(c["a.kp"] - 5.0) ** 2 + 100 * (c["a.kd"] + 1.0) ** 2 for c in todo]

    def search(seed: int) -> Analytic:
        # From a first step of two search units (0.016 of kp, 0.0016 of kd) to the corner,
        # 250 units away, takes cma's step-size growth about 150 evaluations.
        ev = Analytic(budget=150)
        cma_search(gains, np.array([0.03, 0.0]), seed, ev)  # returns with the budget spent
        return ev

    first, again, other = search(4), search(4), search(5)
    assert len(first.history) == 150 and first.history[0] == pytest.approx(4.97**2 + 100)
    assert first.seen == again.seen and first.history == again.history
    assert other.seen != first.seen
    for c in first.seen + other.seen:
        assert -2.0 <= c["a.kp"] <= 2.0 and -0.2 <= c["a.kd"] <= 0.2
    # It heads for the corner nearest the optimum, not just anywhere in the box.
    assert first.best_gains["a.kp"] > 1.5 and first.best_gains["a.kd"] < -0.15


def test_validation_finalists_are_the_start_and_the_best_sets_no_worse_than_it() -> None:
    from workbench.tuning.validation import finalists

    sets = [{"k": 0.0}, {"k": 1.0}, {"k": 2.0}, {"k": 1.0}, {"k": 3.0}, {"k": 4.0}]
    costs = [5.0, 3.0, 6.0, 3.0, 1.0, 4.0]
    chosen = finalists(sets, costs, count=3)
    # The start first, then the best by training cost, a repeated set once, none worse than
    # the start (2.0 costs 6 > 5).
    assert chosen == [({"k": 0.0}, 5.0), ({"k": 3.0}, 1.0), ({"k": 1.0}, 3.0)]
    assert finalists(sets, costs, count=10) == [({"k": 0.0}, 5.0), ({"k": 3.0}, 1.0),
                                                ({"k": 1.0}, 3.0), ({"k": 4.0}, 4.0)]
    assert finalists([], []) == []
