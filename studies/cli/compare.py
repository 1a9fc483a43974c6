"""``landsight compare DIR``: a paired comparison of two values of one swept key.

Samples that differ only in the compared key (and share the replicate) saw the same
frames (common random numbers), so they are compared pair by pair
(:mod:`landsight.studies.report.paired`). Pairs whose samples share a world and sensor draws
(e.g. samples differing only in the landing target) are one cluster, and the intervals
resample the clusters: the safe-landing endpoint with McNemar's exact test and
Newcombe's interval where each cluster is one pair with one target, a cluster bootstrap
otherwise; the fused map's landable precision and recall, the divert and the class rates
with a cluster bootstrap. Fewer than ten clusters give the range of the cluster means,
not a "95 %" interval. ``--by KEY`` compares within each value of another swept key
(e.g. ``--by sun.elevation_deg``). A key whose samples do not share random numbers (a
sun elevation, a seed) has no pairs and is refused.

Writes ``DIR/paired_<key>.json`` (``paired_<key>_by_<by>.json`` with ``--by``); prints a
short table and the warnings, then that JSON as the last line (no NaN in it: null).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
from pathlib import Path

from landsight.studies.cli.output import say

log = logging.getLogger("landsight.compare")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="paired comparison of two values of a swept key "
                                       "(McNemar, Newcombe, cluster bootstrap)",
                       description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", metavar="DIR", help="study output folder (landsight run --out DIR)")
    p.add_argument("--key", default="suite",
                   help="the swept key whose values are compared (default suite)")
    p.add_argument("--a", default=None, metavar="VALUE",
                   help="first value, e.g. camera+lidar+radar (default: the first swept)")
    p.add_argument("--b", default=None, metavar="VALUE",
                   help="second value (default: the second swept)")
    p.add_argument("--by", default=None, metavar="KEY",
                   help="compare within each value of this swept key (e.g. "
                        "sun.elevation_deg)")
    p.set_defaults(func=_run)


def _fmt(d, digits: int = 3) -> str:
    if d.n == 0 or math.isnan(d.mean):
        return "no pairs"
    if d.method == "range":
        what = f"range over {d.n_clusters} clusters"
    else:
        what = f"95 % CI, {d.method}"
    return (f"{d.mean:+.{digits}f} ({what} {d.ci_low:+.{digits}f} to {d.ci_high:+.{digits}f}; "
            f"{d.n} pairs, {d.n_clusters} clusters)")


def _print(c, args) -> None:
    where = "" if c.stratum is None else " | " + ", ".join(f"{k} = {v}" for k, v in
                                                           c.stratum.items())
    say(args, f"{c.key}: {c.a} (a) against {c.b} (b){where}: {c.n_pairs} pairs in "
              f"{c.n_clusters} clusters on {c.n_worlds} terrain(s)")
    if c.safe_difference.method == "newcombe":  # one target per sample: yes/no pairs
        say(args, f"  safe landing: both {c.both_safe}, a only {c.a_only_safe}, b only "
                  f"{c.b_only_safe}, neither {c.neither_safe}; McNemar exact p = "
                  f"{c.mcnemar_p:.3g}")
    for name, (ma, mb) in c.means.items():
        if not (math.isnan(ma) and math.isnan(mb)):
            say(args, f"  {name}: a {ma:.3f}, b {mb:.3f} (mean over the samples)")
    if not math.isnan(c.sensorless_safe_rate):
        say(args, f"  a lander without sensors: safe from {c.sensorless_safe_rate:.1%} of "
                  "the targets")
    for name, d in c.differences.items():
        say(args, f"  {name} a - b: {_fmt(d, 3 if name != 'divert_m' else 2)}")
    for w in c.warnings:
        log.warning("%s", w)


def _run(args: argparse.Namespace) -> int:
    from landsight.studies.products.store import atomic_write_bytes
    from landsight.studies.report.paired import paired_comparison, stratified
    from landsight.studies.report.results import load_results

    root = Path(args.dir)
    records = load_results(root).records  # refuses what is not this study's
    if args.by is None:
        comparisons = [paired_comparison(records, args.key, args.a, args.b)]
        doc = comparisons[0].to_dict()
        name = f"paired_{args.key.replace('.', '_')}.json"
    else:
        comparisons = stratified(records, args.key, args.by, args.a, args.b)
        doc = {"key": args.key, "by": args.by, "strata": [c.to_dict() for c in comparisons]}
        name = f"paired_{args.key.replace('.', '_')}_by_{args.by.replace('.', '_')}.json"
    text = json.dumps(doc, allow_nan=False, sort_keys=True)
    out = atomic_write_bytes(root / name, (json.dumps(doc, indent=2, allow_nan=False,
                                                      sort_keys=True) + "\n").encode())
    for c in comparisons:
        _print(c, args)
    say(args, f"wrote {out}")
    print(text)  # the result, one JSON document (also with --json)
    return 0
