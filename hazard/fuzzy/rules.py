"""Fuzzy rule bases and their vectorised inference (Howard & Seraji 2004, II-B, II-C).

A :class:`RuleBase` is data: input variables, one output variable and rules of the
form ``IF x1 is A AND x2 is B THEN y is C`` (OR by several rules), loadable from
TOML so that users add sets and rules without code. :meth:`RuleBase.infer` runs
on whole arrays at once, in chunks of cells so that memory stays bounded
(about 1 KB per cell of a chunk, independent of the map size), and marks a cell
UNKNOWN - never 0 - where an input is UNKNOWN/NaN or no rule fires.

A rule base of **one** input (the camera's eq. 1 roughness) maps every cell through the
same function of one number. For centroid defuzzification over continuous piecewise-linear
sets :meth:`RuleBase.infer` therefore evaluates that function exactly on a table of input
values (every breakpoint of the sets plus :data:`TABLE_NODES_PER_PIECE` nodes between each
two) and interpolates linearly for the cells, where the map is large enough for this to pay
(:data:`TABLE_MIN_CELLS`): an order of magnitude faster on a camera map, within
:data:`TABLE_TOLERANCE` of the exact value (the output is smooth between breakpoints and
constant outside them; a test checks the bound against the exact path). Strengths,
UNKNOWN and no-rule cells stay exact per cell.

TOML form (``scale`` optional: the set points of that variable are then in units of
a named parameter such as ``slope_limit_deg``, and its ``range`` too when
``scale_range = true``)::

    name = "table1"
    and_op = "min"            # or "product"
    implication = "min"       # clip; or "product" (scale)
    aggregation = "max"       # or "sum" (bounded)
    defuzz = "centroid"       # or "mom", "peak_area"

    [inputs.slope_deg]
    scale = "slope_limit_deg"
    range = [0, 90]
    sets.FLAT = { type = "left_shoulder", points = [0.3333, 0.6667] }

    [output]
    name = "hazard"
    range = [0, 255]
    sets.SAFE = { type = "triangle", points = [170, 255, 255] }

    [[rules]]
    name = "flat_smooth"
    if = { slope_deg = "FLAT", roughness_m = "SMOOTH" }
    then = "SAFE"
    weight = 1.0
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.fuzzy.defuzz import (
    AGGREGATIONS,
    DEFUZZIFIERS,
    IMPLICATIONS,
    OutputGeometry,
    aggregated_centroid,
    aggregated_polyline,
    peak_area_average,
    polyline_mean_of_maxima,
)
from landsight.hazard.fuzzy.variables import FuzzyVariable

AND_OPS = ("min", "product")
#: Default number of cells inferred at once (memory ~ 1 KB per cell of a chunk; small
#: chunks keep the working set in cache, which is faster than whole-map passes).
DEFAULT_CHUNK_CELLS = 1 << 14
#: One-input table (see module docstring): nodes per piece between two breakpoints, the
#: smallest map that uses it, and the interpolation error bound it is tested to (in units
#: of the output range).
TABLE_NODES_PER_PIECE = 1024
TABLE_MIN_CELLS = 1 << 16
TABLE_TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class Rule:
    """``IF <var> is <set> AND ... THEN <output> is <consequent>`` with a weight.

    Parameters
    ----------
    antecedents : dict of str to str
        Input variable name -> set name; the terms are ANDed. A variable that is
        absent is "(any)".
    consequent : str
        Output set name.
    weight : float
        Multiplies the firing strength, in [0, 1].
    name : str, optional
        Identifier (layer ``rule:<name>`` of a hazard map); default built from the terms.
    """

    antecedents: dict
    consequent: str
    weight: float = 1.0
    name: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.antecedents, Mapping) or not self.antecedents:
            raise InputError("rule.if", f"needs at least one antecedent, got {self.antecedents!r}")
        ante = {str(k): str(v) for k, v in self.antecedents.items()}
        w = float(self.weight)
        if not (0.0 <= w <= 1.0):
            raise InputError("rule.weight", f"must be in [0, 1], got {self.weight!r}")
        name = self.name or ("&".join(f"{v}" for v in ante.values()) + f"->{self.consequent}")
        object.__setattr__(self, "antecedents", ante)
        object.__setattr__(self, "consequent", str(self.consequent))
        object.__setattr__(self, "weight", w)
        object.__setattr__(self, "name", str(name))

    def to_dict(self) -> dict:
        return {"name": self.name, "if": dict(self.antecedents), "then": self.consequent,
                "weight": self.weight}


@dataclass(frozen=True, eq=False)
class Inference:
    """Result of :meth:`RuleBase.infer`.

    Attributes
    ----------
    output : ndarray, float64, shape of the inputs
        Defuzzified output; 0 under ``unknown`` (meaningless there).
    unknown : ndarray of bool
        True where an input was UNKNOWN (mask or NaN) or no rule fired.
    strengths : dict of rule name to ndarray (float32)
        Firing strength of each rule (empty when not kept).
    n_no_rule_fired : int
        Cells with known inputs where no rule fired (and so are UNKNOWN).
    n_input_unknown : int
        Cells UNKNOWN because an input was.
    """

    output: np.ndarray
    unknown: np.ndarray
    strengths: dict = field(default_factory=dict)
    n_no_rule_fired: int = 0
    n_input_unknown: int = 0


@dataclass(frozen=True, eq=False)
class RuleBase:
    """A Mamdani fuzzy rule base.

    Parameters
    ----------
    inputs : list of FuzzyVariable
    output : FuzzyVariable
    rules : list of Rule
    and_op : {"min", "product"}
        AND of a rule's terms.
    implication : {"min", "product"}
        Clip or scale the consequent set by the firing strength.
    aggregation : {"max", "sum"}
        Combine implied sets by max or bounded sum ``min(1, sum)``.
    defuzz : {"centroid", "mom", "peak_area"}
        Exact centroid, mean of maxima, or the paper's ``sum w A p / sum w A``.
    name : str
    description : str
    check_coverage : bool
        Raise if an input's sets leave part of its range uncovered (default True).
    """

    inputs: list
    output: FuzzyVariable
    rules: list
    and_op: str = "min"
    implication: str = "min"
    aggregation: str = "max"
    defuzz: str = "centroid"
    name: str = "rule base"
    description: str = ""
    check_coverage: bool = True

    def __post_init__(self) -> None:
        for fld, val, allowed in (("and_op", self.and_op, AND_OPS),
                                  ("implication", self.implication, IMPLICATIONS),
                                  ("aggregation", self.aggregation, AGGREGATIONS),
                                  ("defuzz", self.defuzz, DEFUZZIFIERS)):
            if val not in allowed:
                raise InputError(fld, f"must be one of {allowed}, got {val!r}")
        inputs = list(self.inputs)
        if not inputs:
            raise InputError("inputs", "needs at least one input variable")
        names = [v.name for v in inputs]
        if len(set(names)) != len(names):
            raise InputError("inputs", f"variable names must be unique, got {names}")
        by_name = dict(zip(names, inputs, strict=True))
        rules = list(self.rules)
        if not rules:
            raise InputError("rules", "needs at least one rule")
        seen = set()
        for r in rules:
            if r.name in seen:
                raise InputError("rules", f"duplicate rule name {r.name!r}")
            seen.add(r.name)
            for var, s in r.antecedents.items():
                if var not in by_name:
                    raise InputError(f"rule {r.name!r}", f"unknown input {var!r} (inputs: {names})")
                if s not in by_name[var].sets:
                    raise InputError(f"rule {r.name!r}", f"input {var!r} has no set {s!r} "
                                                         f"(sets: {list(by_name[var].sets)})")
            if r.consequent not in self.output.sets:
                raise InputError(f"rule {r.name!r}", f"output has no set {r.consequent!r} "
                                                     f"(sets: {list(self.output.sets)})")
        if self.check_coverage:
            for v in inputs:
                v.check_covers_range()
        geometry = None if self.defuzz == "peak_area" else OutputGeometry.of(self.output)
        object.__setattr__(self, "inputs", inputs)
        object.__setattr__(self, "rules", rules)
        object.__setattr__(self, "_geometry", geometry)

    # --- access ------------------------------------------------------------------------
    @property
    def input_names(self) -> list[str]:
        return [v.name for v in self.inputs]

    def input(self, name: str) -> FuzzyVariable:
        for v in self.inputs:
            if v.name == name:
                return v
        raise InputError("input", f"no input variable {name!r} (inputs: {self.input_names})")

    @property
    def rule_names(self) -> list[str]:
        return [r.name for r in self.rules]

    # --- inference ---------------------------------------------------------------------
    def infer(self, inputs: Mapping[str, np.ndarray], unknown: np.ndarray | None = None,
              chunk_cells: int = DEFAULT_CHUNK_CELLS, keep_strengths: bool = True) -> Inference:
        """Evaluate the rule base on every cell.

        Parameters
        ----------
        inputs : dict of variable name to ndarray
            One array per input variable, all of one shape (any number of dims).
        unknown : ndarray of bool, optional
            True where the inputs are UNKNOWN; NaN inputs are UNKNOWN too.
        chunk_cells : int
            Cells processed at once (bounds memory; the result does not depend on it).
        keep_strengths : bool
            Return each rule's firing strength (float32, one array per rule).

        Returns
        -------
        Inference
        """
        missing = [n for n in self.input_names if n not in inputs]
        if missing:
            raise InputError("inputs", f"missing input arrays {missing} "
                                       f"(rule base needs {self.input_names})")
        arrays = {n: np.asarray(inputs[n]) for n in self.input_names}
        shape = arrays[self.input_names[0]].shape
        for n, a in arrays.items():
            if a.shape != shape:
                raise InputError(f"inputs.{n}", f"shape {a.shape} differs from {shape}")
        unk = (np.zeros(shape, bool) if unknown is None else np.asarray(unknown, dtype=bool))
        if unk.shape != shape:
            raise InputError("unknown", f"shape {unk.shape} differs from inputs {shape}")
        chunk_cells = int(chunk_cells)
        if chunk_cells < 1:
            raise InputError("chunk_cells", f"must be >= 1, got {chunk_cells}")

        size = int(np.prod(shape))
        table = self._one_input_table() if size >= TABLE_MIN_CELLS else None
        flat = {n: a.reshape(-1) for n, a in arrays.items()}
        unk_flat = unk.reshape(-1)
        out = np.zeros(size, np.float64)
        out_unknown = np.zeros(size, bool)
        strengths = ({r.name: np.zeros(size, np.float32) for r in self.rules}
                     if keep_strengths else {})
        n_in_unknown = 0
        n_no_rule = 0
        for start in range(0, size, chunk_cells):
            sl = slice(start, min(size, start + chunk_cells))
            x = {n: np.asarray(a[sl], dtype=np.float64) for n, a in flat.items()}
            bad = unk_flat[sl].copy()
            for a in x.values():
                bad |= ~np.isfinite(a)
            rs = self._rule_strengths(x, bad)
            if table is None:
                value = self._defuzzify(rs)
            else:
                value = self._interpolate_table(table, x[self.input_names[0]], rs)
            fired = np.isfinite(value)
            n_in_unknown += int(bad.sum())
            n_no_rule += int((~fired & ~bad).sum())
            out[sl] = np.where(fired, value, 0.0)
            out_unknown[sl] = ~fired | bad
            for r, s in zip(self.rules, rs, strict=True):
                if keep_strengths:
                    strengths[r.name][sl] = s
        return Inference(output=out.reshape(shape), unknown=out_unknown.reshape(shape),
                         strengths={k: v.reshape(shape) for k, v in strengths.items()},
                         n_no_rule_fired=n_no_rule, n_input_unknown=n_in_unknown)

    def _one_input_table(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(nodes, values)`` of the exact output over the input's breakpoints, or None
        where the table does not apply (several inputs, another defuzzification, a set that
        is not piecewise linear or has a vertical edge)."""
        if len(self.inputs) != 1 or self.defuzz != "centroid":
            return None
        sets = list(self.inputs[0].sets.values())
        if not all(m.is_piecewise_linear for m in sets):
            return None
        xs = [m.polyline()[0] for m in sets]
        if any(np.any(np.diff(v) <= 0) for v in xs):
            return None  # a vertical edge: the output jumps there
        bps = np.unique(np.concatenate(xs))
        if bps.size < 2:
            return None
        t = np.linspace(0.0, 1.0, TABLE_NODES_PER_PIECE + 1)[:-1]
        nodes = np.append((bps[:-1, None] + t[None, :] * np.diff(bps)[:, None]).ravel(),
                          bps[-1])
        name = self.input_names[0]
        values = self._defuzzify(self._rule_strengths({name: nodes},
                                                      np.zeros(nodes.size, bool)))
        return nodes, values

    def _interpolate_table(self, table, x: np.ndarray, rule_strengths) -> np.ndarray:
        """Output of each cell from the table; NaN where no rule fires (exactly: from the
        cell's own strengths); cells next to a node without output take the exact path."""
        nodes, values = table
        fired = np.zeros(x.shape, bool)
        for s in rule_strengths:
            fired |= s > 0
        # beyond the outer breakpoints every set, hence the output, is constant
        xc = np.clip(x, nodes[0], nodes[-1])
        out = np.interp(xc, nodes, values)
        out[~fired] = np.nan
        odd = fired & ~np.isfinite(out)
        if odd.any():
            out[odd] = self._defuzzify([s[odd] for s in rule_strengths])
        return out

    def _rule_strengths(self, x: dict[str, np.ndarray], bad: np.ndarray) -> list[np.ndarray]:
        degrees: dict[tuple[str, str], np.ndarray] = {}
        out = []
        for r in self.rules:
            s = None
            for var, set_name in r.antecedents.items():
                key = (var, set_name)
                if key not in degrees:
                    degrees[key] = self.input(var)[set_name](x[var])
                d = degrees[key]
                if s is None:
                    s = d.copy()
                elif self.and_op == "min":
                    np.minimum(s, d, out=s)
                else:
                    s *= d
            if r.weight != 1.0:
                s *= r.weight
            s[bad] = 0.0
            out.append(s)
        return out

    def set_strengths(self, rule_strengths: list[np.ndarray]) -> dict[str, np.ndarray]:
        """Strength of each output set: max (or bounded sum) of its rules' strengths."""
        per_set: dict[str, np.ndarray] = {}
        for r, s in zip(self.rules, rule_strengths, strict=True):
            if r.consequent not in per_set:
                per_set[r.consequent] = s.copy()
            elif self.aggregation == "max":
                np.maximum(per_set[r.consequent], s, out=per_set[r.consequent])
            else:
                per_set[r.consequent] += s
        if self.aggregation == "sum":
            for s in per_set.values():
                np.minimum(s, 1.0, out=s)
        return per_set

    def _defuzzify(self, rule_strengths: list[np.ndarray]) -> np.ndarray:
        if self.defuzz == "peak_area":
            return peak_area_average(self.set_strengths(rule_strengths), self.output)
        set_index = {k: i for i, k in enumerate(self.output.sets)}
        if self.aggregation == "max":
            # max aggregation of clipped/scaled copies of one set = one copy at the max
            per_set = self.set_strengths(rule_strengths)
            names = list(per_set)
            w = np.stack([per_set[k] for k in names], axis=1)
        else:
            names = [r.consequent for r in self.rules]
            w = np.stack(rule_strengths, axis=1)
        term_sets = np.array([set_index[k] for k in names], dtype=np.int64)
        if self.defuzz == "centroid":
            return aggregated_centroid(w, term_sets, self._geometry, self.implication,
                                       self.aggregation)[1]
        y, mu = aggregated_polyline(w, term_sets, self._geometry, self.implication,
                                    self.aggregation)
        return polyline_mean_of_maxima(y, mu)

    # --- data form ---------------------------------------------------------------------
    def to_dict(self) -> dict:
        """A dict that :meth:`from_dict` (and, written as TOML, :meth:`from_toml`) reads."""
        return {
            "name": self.name, "description": self.description, "and_op": self.and_op,
            "implication": self.implication, "aggregation": self.aggregation,
            "defuzz": self.defuzz,
            "inputs": {v.name: {k: val for k, val in v.to_dict().items() if k != "name"}
                       for v in self.inputs},
            "output": self.output.to_dict(),
            "rules": [r.to_dict() for r in self.rules],
        }

    @classmethod
    def from_dict(cls, d: Mapping, params: Mapping[str, float] | None = None,
                  check_coverage: bool = True) -> RuleBase:
        """Build from the dict/TOML form (see module docstring).

        Parameters
        ----------
        d : mapping
        params : mapping of str to float, optional
            Values of the parameters named by inputs' ``scale`` keys (e.g. a lander
            spec's ``slope_limit_deg``).
        """
        params = dict(params or {})
        if "inputs" not in d or "output" not in d or "rules" not in d:
            raise InputError("rule base", "needs [inputs.*], [output] and [[rules]] tables")
        inputs = [FuzzyVariable.from_dict(_scaled(vd, params, name), name=name)
                  for name, vd in d["inputs"].items()]
        od = d["output"]
        output = FuzzyVariable.from_dict(_scaled(od, params, od.get("name", "output")),
                                         name=od.get("name", "output"))
        rules = []
        for i, rd in enumerate(d["rules"]):
            if "if" not in rd or "then" not in rd:
                raise InputError(f"rules[{i}]", "needs 'if' and 'then'")
            rules.append(Rule(antecedents=rd["if"], consequent=rd["then"],
                              weight=rd.get("weight", 1.0), name=rd.get("name")))
        return cls(inputs=inputs, output=output, rules=rules,
                   and_op=d.get("and_op", "min"), implication=d.get("implication", "min"),
                   aggregation=d.get("aggregation", "max"), defuzz=d.get("defuzz", "centroid"),
                   name=str(d.get("name", "rule base")),
                   description=str(d.get("description", "")), check_coverage=check_coverage)

    @classmethod
    def from_toml(cls, text: str, params: Mapping[str, float] | None = None,
                  check_coverage: bool = True) -> RuleBase:
        """Build from a TOML document string (rule-base files are read by
        :func:`landsight.hazard.rulebases.load_rule_base`)."""
        try:
            d = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError("rule base", f"invalid TOML ({exc})") from None
        return cls.from_dict(d, params=params, check_coverage=check_coverage)


def _scaled(vd: Mapping, params: Mapping[str, float], name: str) -> dict:
    """Resolve a variable's ``scale``: multiply its set points (and its range when
    ``scale_range``) by the named parameter."""
    vd = dict(vd)
    key = vd.pop("scale", None)
    if key is None:
        return vd
    if key not in params:
        raise InputError(f"{name}.scale", f"parameter {key!r} not given (have {sorted(params)})")
    k = float(params[key])
    if not (math.isfinite(k) and k > 0):
        raise InputError(key, f"must be a finite number > 0, got {params[key]!r}")
    if vd.pop("scale_range", False):
        vd["range"] = [float(v) * k for v in vd["range"]]
    sets = {}
    for sname, sd in vd["sets"].items():
        sd = dict(sd)
        if "points" in sd:
            sd["points"] = [float(p) * k for p in sd["points"]]
        for g in ("mean", "sigma"):
            if g in sd:
                sd[g] = float(sd[g]) * k
        sets[sname] = sd
    vd["sets"] = sets
    return vd
