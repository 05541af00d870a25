"""A ``robodraw compare`` run as the small record the README quotes (``docs/figures/``): every
policy's summary figures with their CIs and what each statistic is, the run's provenance, and
optionally one policy's paired differences against the others on the same seeds.

The full ``compare.json`` (every episode, every execution, pictures beside it) is megabytes;
this record is what a reader needs to check a table, and the command to redo the rest.
"""

from __future__ import annotations

from typing import Any

from agents.evaluation.stats import PAIRED_FIGURES, paired_difference

SCHEMA = "robodraw.compare_record/1"
#: the summary figures a record keeps of every policy (with their CIs)
SUMMARY_KEYS = ("success_rate", "median_iterations", "mean_iterations", "mean_final_f1",
                "mean_final_f1_tolerant", "faithful_rate", "mean_ink_outside")
#: what each summary figure is (the README's column heads say the same)
STATISTICS = {
    "success_rate": "fraction of episodes accepted; Wilson 95 % CI",
    "median_iterations": "median executions over the accepted episodes; bootstrap 95 % CI",
    "mean_iterations": "mean executions over all episodes; bootstrap 95 % CI",
    "mean_final_f1": "mean over episodes of the last execution's F1; bootstrap 95 % CI",
    "mean_final_f1_tolerant": "the same, F1 within 0.3 mm; bootstrap 95 % CI",
    "faithful_rate": "fraction of episodes whose last execution meets the faithful criterion",
    "mean_ink_outside": "mean over episodes of the ink drawn outside the target (fraction)",
}


def compare_record(compare: dict[str, Any], policy: str | None = None,
                   what: str | None = None) -> dict[str, Any]:
    """The record of a compare document; with ``policy``, its paired differences against
    every other policy run under the same env kwargs."""
    rows = compare["policies"]
    out: dict[str, Any] = {
        "schema": SCHEMA, "what": what or "", "env_id": compare.get("env_id"),
        "env_kwargs": compare.get("env_kwargs"), "seed": compare.get("seed"),
        "episodes": compare.get("episodes"), "n_of": "episodes (seeds SEED..SEED+n-1, the same "
                                                     "for every policy)",
        "ci": compare.get("ci"), "statistics": STATISTICS,
        "run": dict(compare.get("run") or {}),
        "summaries": [{"name": p["name"], "env_kwargs": p.get("env_kwargs"),
                       **{k: p["summary"].get(k) for k in SUMMARY_KEYS}} for p in rows]}
    if policy is None:
        return out
    def base(name: str) -> str:  # "learned [z_start=calibrated]" -> "learned"
        return name.split(" [")[0]

    mine = [p for p in rows if policy in (p["name"], base(p["name"]))]
    if not mine:
        raise KeyError(f"no policy {policy!r} in the compare run; it has "
                       f"{sorted({p['name'] for p in rows})}")
    out["policy"] = policy
    out["against"] = []
    for m in mine:
        for other in rows:
            if other is m or other.get("env_kwargs") != m.get("env_kwargs"):
                continue
            diffs = {f: paired_difference(m["episodes"], other["episodes"], f)
                     for f in PAIRED_FIGURES}
            out["against"].append({"other": other["name"], "env_kwargs": m.get("env_kwargs"),
                                   "differences": diffs})
    return out
