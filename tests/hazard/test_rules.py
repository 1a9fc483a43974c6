"""Rule-base inference vs scikit-fuzzy's control API and brute-force integration."""

from __future__ import annotations

import numpy as np
import pytest
from skfuzzy import control as ctrl

from landsight.core.errors import InputError
from landsight.hazard.fuzzy import (
    FuzzyVariable,
    LeftShoulder,
    RightShoulder,
    Rule,
    RuleBase,
    Trapezoid,
    Triangle,
    peak_area_average,
)
from landsight.hazard.lander import LanderSpec
from landsight.hazard.rulebases import available_rule_bases, load_rule_base
from landsight.hazard.scale import HAZARD_SETS, hazard_output_variable

# scikit-fuzzy 0.5 calls np.maximum with 3 positional arguments
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _skfuzzy_system(rb: RuleBase, steps: dict[str, float]):
    """The same sets and rules in scikit-fuzzy (min AND, max aggregation, clip, centroid)."""
    ants = {}
    for v in rb.inputs:
        lo, hi = v.range
        u = np.round(np.arange(lo, hi + 0.5 * steps[v.name], steps[v.name]), 6)
        ants[v.name] = ctrl.Antecedent(u, v.name)
        for k, m in v.sets.items():
            ants[v.name][k] = m(u)
    lo, hi = rb.output.range
    u = np.round(np.arange(lo, hi + 0.5 * steps["output"], steps["output"]), 6)
    out = ctrl.Consequent(u, "out", defuzzify_method="centroid")
    for k, m in rb.output.sets.items():
        out[k] = m(u)
    rules = []
    for r in rb.rules:
        ante = None
        for var, s in r.antecedents.items():
            ante = ants[var][s] if ante is None else ante & ants[var][s]
        rules.append(ctrl.Rule(ante, out[r.consequent]))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def _skfuzzy_run(sim, inputs):
    for k, v in inputs.items():
        sim.input[k] = v
    sim.compute()
    return np.asarray(sim.output["out"])


@pytest.fixture(scope="module")
def table1():
    # roughness range narrowed so that scikit-fuzzy's sampled universe stays small
    d = load_rule_base("table1").to_dict()
    d["inputs"]["roughness_m"]["range"] = [0.0, 1.0]
    return RuleBase.from_dict(d)


def test_table1_matches_skfuzzy_random_cells(table1):
    rng = np.random.default_rng(42)
    n = 3000
    slope = np.round(rng.uniform(0.0, 20.0, n), 2)
    rough = np.round(rng.uniform(0.0, 0.7, n), 3)
    sim = _skfuzzy_system(table1, {"slope_deg": 0.01, "roughness_m": 0.001, "output": 0.1})
    ref = _skfuzzy_run(sim, {"slope_deg": slope, "roughness_m": rough})
    res = table1.infer({"slope_deg": slope, "roughness_m": rough})
    assert not res.unknown.any() and res.n_no_rule_fired == 0
    assert np.max(np.abs(res.output - ref)) < 1e-3


def test_table1_matches_skfuzzy_at_set_boundaries(table1):
    # every pair of breakpoints (and the range ends) of slope and roughness
    s_pts = [0.0, 5.0, 10.0, 15.0, 20.0, 4.99, 5.01, 9.99, 10.01, 14.99, 15.01, 90.0]
    r_pts = [0.0, 0.167, 0.333, 0.5, 0.166, 0.334, 0.499, 0.501, 1.0]
    slope, rough = (a.ravel() for a in np.meshgrid(s_pts, r_pts))
    sim = _skfuzzy_system(table1, {"slope_deg": 0.01, "roughness_m": 0.001, "output": 0.01})
    ref = _skfuzzy_run(sim, {"slope_deg": slope, "roughness_m": rough})
    res = table1.infer({"slope_deg": slope, "roughness_m": rough})
    assert np.max(np.abs(res.output - ref)) < 1e-3


def test_crisp_cells_fast_path_matches_skfuzzy(table1):
    # a map is mostly cells deep inside set cores (strengths exactly 0 or 1), which the
    # engine integrates once per pattern: repeat the boundary grid 40 times (> 256 crisp
    # cells) and compare with scikit-fuzzy on the distinct inputs
    s_pts = [0.0, 2.0, 12.0, 20.0, 45.0, 7.5, 4.99, 10.01]
    r_pts = [0.0, 0.1, 0.4, 0.6, 2.0, 0.25, 0.334]
    slope, rough = (a.ravel() for a in np.meshgrid(s_pts, r_pts))
    sim = _skfuzzy_system(table1, {"slope_deg": 0.01, "roughness_m": 0.001, "output": 0.01})
    ref = _skfuzzy_run(sim, {"slope_deg": slope, "roughness_m": rough})
    res = table1.infer({"slope_deg": np.tile(slope, 40), "roughness_m": np.tile(rough, 40)})
    assert np.max(np.abs(res.output - np.tile(ref, 40))) < 1e-3


def test_camera_rules_match_skfuzzy():
    rb = load_rule_base("camera", intensity_scale=255.0)
    v = np.round(np.concatenate([np.random.default_rng(1).uniform(0, 40, 1500),
                                 [0, 5.1, 10.2, 17.85, 25.5, 30, 255 * 0.5]]), 2)
    sim = _skfuzzy_system(rb, {"intensity_std": 0.01, "output": 0.1})
    ref = _skfuzzy_run(sim, {"intensity_std": v})
    assert np.max(np.abs(rb.infer({"intensity_std": v}).output - ref)) < 1e-3


def test_hand_values_of_table1():
    rb = load_rule_base("table1")
    res = rb.infer({"slope_deg": np.array([0.0, 40.0, 2.0]),
                    "roughness_m": np.array([0.0, 0.0, 5.0])})
    # FLAT&SMOOTH only: centroid of the full SAFE triangle (170, 255, 255) = 680/3
    # STEEP only / ROCKY only: centroid of UNSAFE (0, 0, 85) = 85/3
    np.testing.assert_allclose(res.output, [680 / 3, 85 / 3, 85 / 3], atol=1e-9)
    np.testing.assert_array_equal(res.strengths["flat_smooth"], [1, 0, 0])
    np.testing.assert_array_equal(res.strengths["rocky"], [0, 0, 1])


def _brute(rb: RuleBase, x: dict, method: str) -> np.ndarray:
    """Aggregated output sampled on a very fine grid, integrated numerically."""
    lo, hi = rb.output.range
    y = np.linspace(lo, hi, 255 * 400 + 1)
    out = []
    for i in range(len(next(iter(x.values())))):
        agg = np.zeros_like(y)
        for r in rb.rules:
            degs = [rb.input(v)[s](np.array([x[v][i]]))[0] for v, s in r.antecedents.items()]
            w = (min(degs) if rb.and_op == "min" else float(np.prod(degs))) * r.weight
            mu = rb.output[r.consequent](y)
            imp = np.minimum(w, mu) if rb.implication == "min" else w * mu
            agg = np.maximum(agg, imp) if rb.aggregation == "max" else agg + imp
        agg = np.minimum(agg, 1.0)
        if method == "centroid":
            out.append(np.trapezoid(y * agg, y) / np.trapezoid(agg, y))
        else:
            top = agg.max()
            out.append(y[agg >= top - 1e-9].mean())
    return np.array(out)


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("implication", ["min", "product"])
@pytest.mark.parametrize("aggregation", ["max", "sum"])
def test_all_operator_combinations_match_fine_sampling(and_op, implication, aggregation):
    d = load_rule_base("table1").to_dict()
    d.update(and_op=and_op, implication=implication, aggregation=aggregation)
    rb = RuleBase.from_dict(d)
    rng = np.random.default_rng(7)
    x = {"slope_deg": rng.uniform(0, 17, 40), "roughness_m": rng.uniform(0, 0.6, 40)}
    res = rb.infer(x)
    np.testing.assert_allclose(res.output, _brute(rb, x, "centroid"), atol=2e-3)


@pytest.mark.parametrize("implication", ["min", "product"])
def test_mean_of_maxima_matches_fine_sampling(implication):
    d = load_rule_base("table1").to_dict()
    d.update(defuzz="mom", implication=implication)
    rb = RuleBase.from_dict(d)
    rng = np.random.default_rng(3)
    x = {"slope_deg": rng.uniform(0, 17, 40), "roughness_m": rng.uniform(0, 0.6, 40)}
    np.testing.assert_allclose(rb.infer(x).output, _brute(rb, x, "mom"), atol=2e-2)


def test_peak_area_defuzz_is_paper_formula():
    d = load_rule_base("table1-paper").to_dict()
    d["defuzz"] = "peak_area"
    rb = RuleBase.from_dict(d)
    # slope 7.5: FLAT 0.5, SLOPED 0.5; roughness 0: SMOOTH 1 -> SAFE 0.5, RISKY 0.5
    res = rb.infer({"slope_deg": np.array([7.5]), "roughness_m": np.array([0.0])})
    # areas: SAFE 42.5, RISKY 85; peaks 255, 170
    expected = (0.5 * 42.5 * 255 + 0.5 * 85 * 170) / (0.5 * 42.5 + 0.5 * 85)
    assert res.output[0] == pytest.approx(expected, abs=1e-9)
    w = {"UNSAFE": np.array([1.0, 0.0, 0.0]), "SAFE": np.array([1.0, 0.2, 0.0])}
    got = peak_area_average(w, hazard_output_variable())
    assert got[0] == pytest.approx((42.5 * 0 + 42.5 * 255) / 85.0)
    assert got[1] == pytest.approx(255.0) and np.isnan(got[2])
    assert peak_area_average(w, HAZARD_SETS)[0] == pytest.approx(127.5)


def test_no_rule_fired_is_unknown_and_counted_skfuzzy_raises():
    slope = FuzzyVariable("s", {"LOW": Triangle(0, 0, 5), "HIGH": Triangle(4, 10, 10)}, (0, 10))
    rb = RuleBase([slope], hazard_output_variable(), [Rule({"s": "LOW"}, "SAFE", name="low")])
    res = rb.infer({"s": np.array([1.0, 7.0, 5.0, np.nan, 2.0])},
                   unknown=np.array([False, False, False, False, True]))
    np.testing.assert_array_equal(res.unknown, [False, True, True, True, True])
    assert res.n_no_rule_fired == 2 and res.n_input_unknown == 2
    assert res.output[1] == 0.0
    sim = _skfuzzy_system(rb, {"s": 0.01, "output": 1.0})
    sim.input["s"] = 7.0
    sim.compute()  # scikit-fuzzy gives no crisp output where no rule fired
    with pytest.raises(KeyError):
        _ = sim.output["out"]


def test_chunking_does_not_change_result():
    rb = load_rule_base("table1")
    rng = np.random.default_rng(5)
    x = {"slope_deg": rng.uniform(0, 20, (37, 29)), "roughness_m": rng.uniform(0, 0.7, (37, 29))}
    a = rb.infer(x)
    b = rb.infer(x, chunk_cells=100)
    np.testing.assert_array_equal(a.output, b.output)
    assert a.output.shape == (37, 29)


def test_trapezoid_output_set_centroid_closed_form():
    v = FuzzyVariable("x", {"A": LeftShoulder(1, 2), "B": RightShoulder(1, 2)}, (0, 3))
    out = FuzzyVariable("y", {"P": Trapezoid(0, 10, 20, 30)}, (0, 100))
    rb = RuleBase([v], out, [Rule({"x": "A"}, "P")])
    # full trapezoid symmetric about 15
    assert rb.infer({"x": np.array([0.0])}).output[0] == pytest.approx(15.0, abs=1e-12)


def test_toml_round_trip_and_user_rule_base(tmp_path):
    rb = load_rule_base("table1")
    assert {"table1", "camera"} <= set(available_rule_bases())
    text = """
name = "user"
[inputs.t]
range = [0, 1]
sets.LO = { type = "left_shoulder", points = [0.2, 0.8] }
sets.HI = { type = "right_shoulder", points = [0.2, 0.8] }
[output]
name = "h"
range = [0, 255]
sets.BAD = { type = "triangle", points = [0, 0, 255] }
sets.GOOD = { type = "triangle", points = [0, 255, 255] }
[[rules]]
if = { t = "LO" }
then = "GOOD"
[[rules]]
if = { t = "HI" }
then = "BAD"
"""
    p = tmp_path / "user.toml"
    p.write_text(text)
    user = load_rule_base(p)
    assert user.rule_names == ["LO->GOOD", "HI->BAD"]
    # t = 0: only GOOD (0, 255, 255), centroid 170
    assert user.infer({"t": np.array([0.0])}).output[0] == pytest.approx(170.0)
    again = RuleBase.from_dict(rb.to_dict())
    x = {"slope_deg": np.array([3.0, 8.0, 12.0]), "roughness_m": np.array([0.1, 0.3, 0.4])}
    np.testing.assert_array_equal(again.infer(x).output, rb.infer(x).output)
    assert RuleBase.from_toml(text).name == "user"


def test_lander_spec_sets_breakpoints():
    rb = load_rule_base("table1", lander=LanderSpec(slope_limit_deg=10.0, obstacle_limit_m=0.3))
    steep = rb.input("slope_deg")["STEEP"]
    rocky = rb.input("roughness_m")["ROCKY"]
    assert steep(np.array([10.0]))[0] == pytest.approx(1.0)
    assert steep(np.array([9.9]))[0] < 1.0
    assert rocky(np.array([0.3]))[0] == pytest.approx(1.0) and rocky(np.array([0.29]))[0] < 1
    paper = load_rule_base("table1-paper")
    assert paper.input("slope_deg")["STEEP"](np.array([15.0]))[0] == pytest.approx(1.0)
    assert paper.input("roughness_m")["SMOOTH"](np.array([1 / 6]))[0] == pytest.approx(1.0)
    # the calibrated default keeps STEEP and ROCKY full at the limits
    default = load_rule_base("table1")
    assert default.input("slope_deg")["STEEP"](np.array([15.0]))[0] == pytest.approx(1.0)
    assert default.input("roughness_m")["ROCKY"](np.array([0.5]))[0] == pytest.approx(1.0)


def test_bad_rule_bases_raise_input_error():
    out = hazard_output_variable()
    v = FuzzyVariable("s", {"LOW": LeftShoulder(0, 6), "HIGH": RightShoulder(4, 10)}, (0, 10))
    with pytest.raises(InputError, match="no set"):
        RuleBase([v], out, [Rule({"s": "MID"}, "SAFE")])
    with pytest.raises(InputError, match="unknown input"):
        RuleBase([v], out, [Rule({"q": "LOW"}, "SAFE")])
    with pytest.raises(InputError, match="output has no set"):
        RuleBase([v], out, [Rule({"s": "LOW"}, "GREAT")])
    with pytest.raises(InputError, match="and_op"):
        RuleBase([v], out, [Rule({"s": "LOW"}, "SAFE")], and_op="xor")
    gap = FuzzyVariable("s", {"LOW": Triangle(0, 0, 4), "HIGH": Triangle(5, 10, 10)}, (0, 10))
    with pytest.raises(InputError, match="do not cover"):
        RuleBase([gap], out, [Rule({"s": "LOW"}, "SAFE")])
    with pytest.raises(InputError, match="missing input"):
        RuleBase([v], out, [Rule({"s": "LOW"}, "SAFE")]).infer({"x": np.zeros(3)})
    with pytest.raises(InputError, match="weight"):
        Rule({"s": "LOW"}, "SAFE", weight=2.0)


def test_one_input_table_matches_the_exact_centroid_and_skfuzzy():
    """Large one-input maps go through the interpolated table (hazard.fuzzy.rules): it
    stays within TABLE_TOLERANCE of the exact closed form, cell by cell, UNKNOWN and
    no-rule cells included, and agrees with scikit-fuzzy like the exact path."""
    from landsight.hazard.fuzzy import rules as rules_mod

    rb = load_rule_base("camera", intensity_scale=200.0)
    rng = np.random.default_rng(5)
    n = rules_mod.TABLE_MIN_CELLS + 1000
    v = rng.uniform(-5.0, 60.0, n)  # below, across and beyond every breakpoint
    bps = np.unique(np.concatenate([m.polyline()[0] for m in rb.inputs[0].sets.values()]))
    v[:bps.size] = bps  # exactly on the breakpoints too
    v[-50:] = np.nan
    unknown = np.zeros(n, bool)
    unknown[-200:-100] = True
    tabled = rb.infer({"intensity_std": v}, unknown=unknown)
    exact_rs = rb._rule_strengths({"intensity_std": v}, unknown | np.isnan(v))
    exact = rb._defuzzify(exact_rs)
    assert rb._one_input_table() is not None
    np.testing.assert_array_equal(tabled.unknown, ~np.isfinite(exact) | unknown | np.isnan(v))
    ok = ~tabled.unknown
    err = np.max(np.abs(tabled.output[ok] - exact[ok]))
    assert err <= rules_mod.TABLE_TOLERANCE * 255.0
    # and against scikit-fuzzy's sampled centroid on a subset (as the exact path is)
    sub = np.round(v[ok][:800], 2)
    sim = _skfuzzy_system(rb, {"intensity_std": 0.01, "output": 0.1})
    sub = np.clip(sub, 0.0, 200.0)
    ref = _skfuzzy_run(sim, {"intensity_std": sub})
    got = rb.infer({"intensity_std": np.concatenate([sub, np.full(n - sub.size, 10.0)])})
    assert np.max(np.abs(got.output[:sub.size] - ref)) < 1e-3


def test_one_input_table_is_not_used_where_it_would_be_wrong():
    """Several inputs, mean-of-maxima (jumps) and vertical set edges take the exact path."""
    assert load_rule_base("table1")._one_input_table() is None
    d = load_rule_base("camera", intensity_scale=200.0).to_dict()
    d["defuzz"] = "mom"
    assert RuleBase.from_dict(d)._one_input_table() is None
    x = FuzzyVariable("x", {"LOW": LeftShoulder(0.5, 0.5), "HIGH": RightShoulder(0.5, 0.5)},
                      range=(0.0, 1.0))
    rb = RuleBase([x], hazard_output_variable(),
                  [Rule({"x": "LOW"}, "SAFE"), Rule({"x": "HIGH"}, "UNSAFE")])
    assert rb._one_input_table() is None
