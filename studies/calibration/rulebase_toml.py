"""Rule bases as TOML text: the files ``landsight calibrate`` writes.

:func:`rule_base_toml` writes a rule-base document (the dict
:meth:`landsight.hazard.fuzzy.rules.RuleBase.from_dict` reads) in the layout of the
shipped files, with the method of its making as comment lines on top
(:func:`wrap_header`); the same document always gives the same text.
"""

from __future__ import annotations

from collections.abc import Sequence


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def rule_base_toml(doc: dict, header: Sequence[str]) -> str:
    """The rule base as TOML text, ``header`` as comment lines on top."""
    lines = [f"# {h}".rstrip() for h in header]
    for k in ("name", "description", "and_op", "implication", "aggregation", "defuzz"):
        if k in doc:
            lines.append(f"{k} = {_toml_value(doc[k])}")
    # the noise allowance (landsight.hazard.noise_roughness) and the landing decisions
    # (landsight.hazard.landing)
    for table in ("noise_allowance", "decision", "decision_dem"):
        if table in doc:
            lines.append("")
            lines.append(f"[{table}]")
            for k, v in doc[table].items():
                lines.append(f"{k} = {_toml_value(v)}")
    for var, vd in doc["inputs"].items():
        lines.append("")
        lines.append(f"[inputs.{var}]")
        for k, v in vd.items():
            if k != "sets":
                lines.append(f"{k} = {_toml_value(v)}")
        lines.append(f"[inputs.{var}.sets]")
        for name, sd in vd["sets"].items():
            lines.append(f"{name} = {_toml_value(sd)}")
    lines.append("")
    lines.append("[output]")
    for k, v in doc["output"].items():
        if k != "sets":
            lines.append(f"{k} = {_toml_value(v)}")
    lines.append("[output.sets]")
    for name, sd in doc["output"]["sets"].items():
        lines.append(f"{name} = {_toml_value(sd)}")
    for rule in doc["rules"]:
        lines.append("")
        lines.append("[[rules]]")
        for k, v in rule.items():
            lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def wrap_header(lines: Sequence[str], width: int = 98) -> list[str]:
    """Header lines cut at spaces to ``width`` characters, continuations indented."""
    out = []
    for h in lines:
        while len(h) > width:
            cut = h.rfind(" ", 0, width)
            cut = cut if cut > 20 else width
            out.append(h[:cut])
            h = "  " + h[cut:].lstrip()
        out.append(h)
    return out
