"""The paper's findings as checks on measured results: does a study reproduce them?

Each finding compares experiments' summaries (mean and 95% interval of a test metric, as the report
makes them) the way the paper's text states it. A comparison of two experiments has three outcomes:
it *holds* when the means go the paper's way and the two intervals do not overlap, it holds *in
direction only* when the means go the paper's way but the intervals overlap (more seeds or episodes
could settle it), and it *does not hold* otherwise. S1's "no gain" is a claim of no effect, so it is
read the other way round: it holds unless inducement is faster with the intervals apart (overlapping
intervals hold, whichever mean is lower; it has no "direction only"). A finding that needs an
experiment the study did not run (or did not test) *cannot be checked*, as does one whose mean is
missing or not a number. S3's finding is read against the project's goal for this study (mean success
at most 10% without inducement, at least 66% with it; the paper had 2.45% and 66.2%): it holds when
both means meet their thresholds and the two intervals do not overlap, in direction only when the means
meet them but the intervals overlap, and does not hold otherwise.

Why by interval overlap rather than a test statistic: the report's intervals are either Student's t
over seeds or a bootstrap over one seed's episodes, and both kinds meet in one comparison; disjoint
95% intervals are a conservative criterion that reads the same for both.

A finding in direction only also says how many seeds a side would part its intervals
(`inducenav.evaluation.intervals.seeds_to_part`): with the seeds' means and spread held as measured,
and how many a new set of seeds would need to part them four times in five. That is the compute
the result needs past the study's; it needs two or more seeds on each side.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from inducenav.evaluation.intervals import MOST_SEEDS, seeds_to_part
from inducenav.evaluation.paper_results import FIG9_ORDER, SITUATION_LABELS, VARIANT_LABELS

HOLDS = "holds"
DIRECTION_ONLY = "direction only (intervals overlap)"
FAILS = "does not hold"
MISSING = "cannot check"
#: Worst first: a finding made of several comparisons takes the worst of their verdicts.
SEVERITY = (MISSING, FAILS, DIRECTION_ONLY, HOLDS)

S3_NON_INDUCEMENT_MAX = 0.10  # success fraction the non-inducement S3 model may reach at most
S3_INDUCEMENT_MIN = 0.66  # success fraction the inducement S3 model must reach at least
S3_INDUCEMENT_AIM = 0.80  # past the paper's 66.2%

Summary = Mapping[str, Any]  # {"mean", "ci_low", "ci_high", ...} as `inducenav.report.summarise` gives
Summaries = Mapping[tuple[str, str], Mapping[str, Summary | None]]  # (situation, variant) -> metric -> summary
Pairs = list[tuple[Summary, Summary]]  # the comparisons a verdict was made of, each (the lower, the higher)
#: The chance, besides the point projection, at which `to_part` asks new seeds to part the intervals.
PART_CHANCE = 0.8

#: metric -> (label, display scale, digits, unit)
METRIC_TEXT = {
    "convergence_time": ("convergence time", 1.0, 2, " s"),
    "collisions_per_50_episodes": ("collisions / 50 ep.", 1.0, 2, ""),
    "success_rate": ("success", 100.0, 1, "%"),
    "voice_reminders_target": ("target's reminders / ep.", 1.0, 2, ""),
}


def worst(verdicts: Sequence[str]) -> str:
    return min(verdicts, key=SEVERITY.index)


def _get(summaries: Summaries, situation: str, variant: str, metric: str) -> Summary | None:
    """The summary, or None where there is none or its mean is missing or not finite (nothing to compare)."""
    summ = summaries.get((situation, variant), {}).get(metric)
    if summ is None or summ.get("mean") is None or not math.isfinite(summ["mean"]):
        return None
    return summ


def _text(summ: Summary, metric: str) -> str:
    _, scale, digits, unit = METRIC_TEXT[metric]
    mean, low, high = (f"{summ[k] * scale:.{digits}f}" for k in ("mean", "ci_low", "ci_high"))
    return f"{mean}{unit} [{low}, {high}]"


def lower(a: Summary, b: Summary) -> str:
    """The verdict on 'a is lower than b'."""
    if a["mean"] < b["mean"]:
        return HOLDS if a["ci_high"] < b["ci_low"] else DIRECTION_ONLY
    return FAILS


def _comparison(summaries: Summaries, situation: str, metric: str, low: str, high: str) -> tuple[str, str, Pairs]:
    """'`low` variant's metric is below `high` variant's': (verdict, what we measured, the pair compared)."""
    a, b = _get(summaries, situation, low, metric), _get(summaries, situation, high, metric)
    label = METRIC_TEXT[metric][0]
    if a is None or b is None:
        absent = " or ".join(VARIANT_LABELS[v] for v, s in ((low, a), (high, b)) if s is None)
        return MISSING, f"no tested {_short(situation)} {absent} experiment", []
    ours = f"{label} {_text(a, metric)} ({VARIANT_LABELS[low]}) vs {_text(b, metric)} ({VARIANT_LABELS[high]})"
    return lower(a, b), ours, [(a, b)]


def _joined(results: Sequence[tuple[str, str, Pairs]]) -> tuple[str, str, Pairs]:
    """Several comparisons as one finding: the worst verdict, every measurement once, all the pairs."""
    verdict = worst([v for v, _, _ in results])
    ours = "; ".join(dict.fromkeys(o for _, o, _ in results))
    return verdict, ours, [pair for _, _, pairs in results for pair in pairs]


def _s1_no_gain(summaries: Summaries) -> tuple[str, str, Pairs]:
    """Inducement brings no gain in the open: it is not faster than non-inducement beyond the intervals.

    A claim of no effect, so no pairs: more seeds are not what it waits for."""
    verdict, ours, _ = _comparison(summaries, "s1", "convergence_time", "inducement", "non_inducement")
    return {HOLDS: FAILS, DIRECTION_ONLY: HOLDS, FAILS: HOLDS, MISSING: MISSING}[verdict], ours, []


def _s1_ideal_fastest(summaries: Summaries) -> tuple[str, str, Pairs]:
    return _joined(
        [_comparison(summaries, "s1", "convergence_time", "ideal", other) for other in ("non_inducement", "inducement")]
    )


Check = Callable[[Summaries], tuple[str, str, Pairs]]


def _faster_and_fewer_collisions(situation: str) -> Check:
    def check(summaries: Summaries) -> tuple[str, str, Pairs]:
        return _joined(
            [
                _comparison(summaries, situation, metric, "inducement", "non_inducement")
                for metric in ("convergence_time", "collisions_per_50_episodes")
            ]
        )

    return check


def _faster(situation: str) -> Check:
    def check(summaries: Summaries) -> tuple[str, str, Pairs]:
        return _comparison(summaries, situation, "convergence_time", "inducement", "non_inducement")

    return check


def _s3_success(summaries: Summaries) -> tuple[str, str, Pairs]:
    non = _get(summaries, "s3", "non_inducement", "success_rate")
    ind = _get(summaries, "s3", "inducement", "success_rate")
    if non is None or ind is None:
        absent = " or ".join(n for n, s in (("non-inducement", non), ("inducement", ind)) if s is None)
        return MISSING, f"no tested S3 {absent} experiment", []
    met = non["mean"] <= S3_NON_INDUCEMENT_MAX and ind["mean"] >= S3_INDUCEMENT_MIN
    aim = "; past the 80% aim" if ind["mean"] >= S3_INDUCEMENT_AIM else ""
    ours = f"success {_text(non, 'success_rate')} (non-inducement) vs {_text(ind, 'success_rate')} (inducement){aim}"
    if not met:
        return FAILS, ours, []
    return (HOLDS if non["ci_high"] < ind["ci_low"] else DIRECTION_ONLY), ours, [(non, ind)]


def _short(situation: str) -> str:
    return SITUATION_LABELS.get(situation, situation).split(" ")[0]


def _fig9(summaries: Summaries) -> tuple[str, str, Pairs]:
    got = {s: _get(summaries, s, "inducement", "voice_reminders_target") for s in FIG9_ORDER}
    absent = [s for s, summ in got.items() if summ is None]
    shown = ", ".join(f"{_short(s)} {_text(summ, 'voice_reminders_target')}" for s, summ in got.items() if summ)
    if absent:
        missing = ", ".join(map(_short, absent))
        return MISSING, f"no tested inducement experiment of {missing}" + (f" ({shown})" if shown else ""), []
    # "more reminders in a than in the next situation b" for each neighbouring pair: b lower than a.
    pairs = [(got[b], got[a]) for a, b in zip(FIG9_ORDER, FIG9_ORDER[1:], strict=False)]
    return worst([lower(b, a) for b, a in pairs]), f"target's reminders / ep.: {shown}", pairs


def to_part(pairs: Pairs) -> str:
    """How many seeds a side would part every pair's intervals (a finding in direction only), as text.

    The finding parts when its last pair does, so it takes the most any pair needs; one seed on a side
    of any pair leaves no spread over seeds to project from."""
    if any(len(s.get("values") or []) < 2 for pair in pairs for s in pair):
        return "not projected: one seed on a side (no spread over seeds)"
    needs = []
    for chance in (0.5, PART_CHANCE):
        per_pair = [seeds_to_part(low, high, chance) for low, high in pairs]
        needs.append(None if None in per_pair else max(per_pair))
    if needs[0] is None:
        return f"more than {MOST_SEEDS:,} seeds a side"
    later = f"more than {MOST_SEEDS:,}" if needs[1] is None else f"{needs[1]}"
    return f"{needs[0]} seeds a side as measured; {later} to part {PART_CHANCE:.0%} of the time"


#: (the paper's finding, the criterion checked, the check).
FINDINGS = (
    (
        "S1: inducement brings no gain in the open (paper: 8.0 s vs 7.4 s)",
        "inducement's convergence time not below non-inducement's beyond the intervals",
        _s1_no_gain,
    ),
    (
        "S1: ideal training is the fastest (paper: 5.3 s)",
        "ideal's convergence time below non-inducement's and inducement's",
        _s1_ideal_fastest,
    ),
    (
        "S2-1: inducement is faster, with fewer collisions (paper: 37% faster; 3.16 vs 8.08 per 50 ep.)",
        "inducement's convergence time and collisions below non-inducement's",
        _faster_and_fewer_collisions("s2_1"),
    ),
    (
        "S2-2: inducement converges much faster (paper: 5.5 s vs 12.4 s)",
        "inducement's convergence time below non-inducement's",
        _faster("s2_2"),
    ),
    (
        "S3: inducement makes convergence possible (paper: 66.2% vs 2.45%)",
        f"mean success at most {S3_NON_INDUCEMENT_MAX:.0%} without inducement and at least "
        f"{S3_INDUCEMENT_MIN:.0%} with it, the intervals apart",
        _s3_success,
    ),
    (
        "Fig. 9: the target's reminders per episode order S3 > S2-2 > S2-1 > S1",
        "each situation's mean above the next one's (inducement experiments)",
        _fig9,
    ),
)


def check_findings(summaries: Summaries) -> list[dict[str, str]]:
    """Every finding's verdict on `summaries`: [{finding, criterion, verdict, ours, to_part}].

    `to_part` is empty unless the finding holds in direction only (see `to_part`)."""
    rows = []
    for finding, criterion, check in FINDINGS:
        verdict, ours, pairs = check(summaries)
        part = to_part(pairs) if verdict == DIRECTION_ONLY and pairs else ""
        rows.append({"finding": finding, "criterion": criterion, "verdict": verdict, "ours": ours, "to_part": part})
    return rows
