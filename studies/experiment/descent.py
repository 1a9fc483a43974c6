"""A descent: the spacecraft images the terrain at every step on its way down, steering
toward the site it selected last (continuous retargeting; see
:class:`landsight.studies.config.study.DescentConfig`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from landsight.core.rng import derived_seed
from landsight.studies.config.study import StudyConfig

if TYPE_CHECKING:  # the renderers and the hazard stack load on first use, not on import
    pass
from landsight.studies.experiment.step import run_step
from landsight.studies.experiment.world import World


def _step_config(config: StudyConfig, altitude_m: float, x_m: float, y_m: float,
                 target: tuple[float, float]) -> StudyConfig:
    sc = config.spacecraft.model_copy(update={"altitude_m": altitude_m, "x_m": x_m, "y_m": y_m})
    site = config.site.model_copy(update={"target_x_m": target[0], "target_y_m": target[1]})
    return config.model_copy(update={"spacecraft": sc, "site": site})


def _step_summary(step: int, t_s: float, config: StudyConfig, metrics: dict) -> dict:
    sc = config.spacecraft
    row = {"step": step, "t_s": t_s, "altitude_m": sc.altitude_m, "x_m": sc.x_m,
           "y_m": sc.y_m, "target_x_m": config.site.target_x_m,
           "target_y_m": config.site.target_y_m}
    for name in (*config.suite, "fused"):
        m = metrics[name]
        row.update({f"{name}.{k}": m[k] for k in (
            "certainty", "coverage", "missed_hazard_rate", "false_alarm_rate",
            "landable_precision", "landable_recall", "landable_false_alarm_rate")})
    row.update({f"site.{k}": v for k, v in metrics["site"].items() if k != "reason"})
    return row


def steer(position: tuple[float, float], target: tuple[float, float],
          max_step_m: float) -> tuple[float, float]:
    """Move from ``position`` straight toward ``target`` by at most ``max_step_m`` (m)."""
    dx, dy = target[0] - position[0], target[1] - position[1]
    dist = math.hypot(dx, dy)
    if dist <= max_step_m:
        return (float(target[0]), float(target[1]))
    k = max_step_m / dist
    return (position[0] + k * dx, position[1] + k * dy)


def run_descent(config: StudyConfig, world: World, seed: int, sdir: Path) -> dict:
    """A descent (:class:`landsight.studies.config.study.DescentConfig`): one frame per step, the
    site
    retargeted as the spacecraft comes down. The final step's products are the sample's;
    with ``save_steps`` every step's go to ``steps/NN/``. Writes ``descent.csv``."""
    import shutil

    import pandas as pd

    from landsight.studies.products.store import atomic_write_bytes

    d = config.descent
    alts = d.altitudes_m()
    target = (config.site.target_x_m, config.site.target_y_m)
    x, y = config.spacecraft.x_m, config.spacecraft.y_m
    rows = []
    scratch = sdir / ".steps-scratch"
    metrics = {}
    t = 0.0
    for step, alt in enumerate(alts):
        if step:
            dt = (alts[step - 1] - alt) / d.descent_rate_m_s
            t += dt
            x, y = steer((x, y), target, d.max_lateral_speed_m_s * dt)
            x += d.drift_x_m_s * dt
            y += d.drift_y_m_s * dt
        last = step == len(alts) - 1
        cfg = _step_config(config, alt, x, y, target)
        if last:
            out = sdir
        elif d.save_steps:
            out = sdir / "steps" / f"{step:02d}"
        else:
            out = scratch
        out.mkdir(parents=True, exist_ok=True)
        metrics = run_step(cfg, world, derived_seed(seed, "descent.step", step), out)
        rows.append(_step_summary(step, t, cfg, metrics))
        if d.retarget and metrics["site"]["found"]:
            target = (metrics["site"]["x_m"], metrics["site"]["y_m"])
    shutil.rmtree(scratch, ignore_errors=True)
    csv = pd.DataFrame(rows).to_csv(index=False)
    atomic_write_bytes(sdir / "descent.csv", csv.encode())
    site = metrics["site"]
    initial = (None if not site["found"] else float(np.hypot(
        site["x_m"] - config.site.target_x_m, site["y_m"] - config.site.target_y_m)))
    # the sample's divert is from the original target; the last step's own (from the
    # site it was retargeted to) keeps its value under another name
    site["divert_from_retarget_m"] = site["divert_m"]
    site["divert_m"] = initial
    site["mean_divert_m"] = float("nan") if initial is None else initial
    site["target_x_m"], site["target_y_m"] = config.site.target_x_m, config.site.target_y_m
    from landsight.studies.experiment.metrics import site_truly_safe

    site["target_truly_safe"] = site_truly_safe(world.truth, config.site.target_x_m,
                                                config.site.target_y_m)
    site["sensorless_safe_rate"] = float(site["target_truly_safe"])
    metrics["descent"] = {"n_steps": len(rows), "final_truly_safe": rows[-1]["site.truly_safe"],
                          "final_divert_m_from_initial_target": initial}
    return {"metrics": metrics, "descent": rows}
