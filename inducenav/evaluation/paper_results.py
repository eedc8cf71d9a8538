"""The paper's reported test results (1,000 inference episodes per model), from its text.

Keyed by (situation, variant); situations `s1`, `s2_1`, `s2_2`, `s3` (the packaged scenario
names), variants `ideal`, `non_inducement`, `inducement`. Units: seconds, percent, collisions
per 50 episodes (the paper's "episode summary"), voice reminders per episode of the target
(white) agent. `None` where the text gives no number; `notes` says what it says instead.
Sources are Section IV A-D and E.1 of the paper (the figures' plotted values are not in our
text; Fig. 9 gives only an ordering).
"""

from __future__ import annotations

from typing import Any

SITUATIONS = ("s1", "s2_1", "s2_2", "s3")
SITUATION_LABELS = {
    "s1": "S1 (open)",
    "s2_1": "S2-1 (small detours)",
    "s2_2": "S2-2 (large detours)",
    "s3": "S3 (convergence)",
}
VARIANTS = ("ideal", "non_inducement", "inducement")
VARIANT_LABELS = {"ideal": "ideal", "non_inducement": "non-inducement", "inducement": "inducement"}

#: The metrics compared, in table order: (key in metrics.json, label, unit, scale for display).
COMPARED = (
    ("convergence_time", "convergence time", "s", 1.0),
    ("success_rate", "success", "%", 100.0),
    ("collisions_per_50_episodes", "collisions / 50 ep.", "", 1.0),
    ("voice_reminders_target", "voice reminders / ep. (target)", "", 1.0),
)

PAPER_RESULTS: dict[tuple[str, str], dict[str, Any]] = {
    ("s1", "ideal"): {
        "convergence_time": 5.3,
        "success_rate": None,
        "collisions_per_50_episodes": None,
        "voice_reminders_target": None,
        "notes": "trained on the set spawn for the whole training; the lower bound of arrival times",
    },
    ("s1", "non_inducement"): {
        "convergence_time": 7.4,
        "success_rate": 98.4,
        "collisions_per_50_episodes": 0.1,
        "voice_reminders_target": 0.0,
        "notes": "collisions 'only occurred twice in the non-inducement and inducement throughout 1000 "
        "episodes': 2 per 1000 episodes = 0.1 per 50 (read as twice in each model)",
    },
    ("s1", "inducement"): {
        "convergence_time": 8.0,
        "success_rate": 97.9,
        "collisions_per_50_episodes": 0.1,
        "voice_reminders_target": None,
        "notes": "inducement 'slightly harmed the overall efficiency of the group by 7.9%'; collisions as "
        "non-inducement; Fig. 9: the least reminder usage of the four situations (no number)",
    },
    ("s2_1", "non_inducement"): {
        "convergence_time": None,
        "success_rate": 83.5,
        "collisions_per_50_episodes": 8.08,
        "voice_reminders_target": 0.0,
        "notes": "convergence time not given; the target took the upper path in >90% of episodes (Fig. 6a), "
        "waited for the blue agent in rare ones (Fig. 6b)",
    },
    ("s2_1", "inducement"): {
        "convergence_time": None,
        "success_rate": 92.2,
        "collisions_per_50_episodes": 3.16,
        "voice_reminders_target": None,
        "notes": "'inducement was 37% more efficient than non-inducement' (times not given); the target always "
        "took the centre route and induced the blue agent",
    },
    ("s2_2", "non_inducement"): {
        "convergence_time": 12.4,
        "success_rate": 92.2,
        "collisions_per_50_episodes": None,
        "voice_reminders_target": 0.0,
        "notes": "'arrival time for non-inducement increased by 126.2%'; collisions 'similar to S2-1' (no number)",
    },
    ("s2_2", "inducement"): {
        "convergence_time": 5.5,
        "success_rate": 92.7,
        "collisions_per_50_episodes": None,
        "voice_reminders_target": None,
        "notes": "collisions 'similar to S2-1' (no number); Fig. 9: more reminders than S2-1, fewer than S3",
    },
    ("s3", "non_inducement"): {
        "convergence_time": None,
        "success_rate": 2.45,
        "collisions_per_50_episodes": 10.2,
        "voice_reminders_target": 0.0,
        "notes": "convergence time not given: the agents 'were seldom able to reach all three goals' "
        "(30 s when the episode timed out)",
    },
    ("s3", "inducement"): {
        "convergence_time": 17.4,
        "success_rate": 66.2,
        "collisions_per_50_episodes": 13.2,
        "voice_reminders_target": None,
        "notes": "Fig. 9: the most reminder usage of the four situations (no number); failures mostly an induced "
        "agent backing into a wall",
    },
}

#: Non-inducement's convergence time relative to inducement's, (t_non - t_ind) / t_ind in percent, as the
#: text states it: S1 "harmed ... by 7.9%" (from 7.4 s and 8.0 s it would be -7.5%), S2-1 "37% more
#: efficient", S2-2 "increased by 126.2%" (from 12.4 s and 5.5 s: +125.5%). S3: not given.
RELATIVE_CONVERGENCE: dict[str, float] = {"s1": -7.9, "s2_1": 37.0, "s2_2": 126.2}

#: Fig. 9's ordering of the target's voice reminder usage, most first.
FIG9_ORDER = ("s3", "s2_2", "s2_1", "s1")
#: The text's relative statements, for the report.
RELATIVE_CLAIMS = (
    "S1: inducement slightly harmed group efficiency, by 7.9% (8.0 s vs 7.4 s).",
    "S2-1: inducement was 37% more efficient than non-inducement; collisions 3.16 vs 8.08 per 50 episodes.",
    "S2-2: non-inducement's arrival time was 126.2% above inducement's (12.4 s vs 5.5 s).",
    "S3: inducement made convergence possible (success 66.2% vs 2.45%, 17.4 s with inducement).",
    "Fig. 9: the target's voice reminder usage is larger in the order S3, S2-2, S2-1, S1 (at most 3 per episode).",
)


def paper_value(situation: str, variant: str, metric: str) -> float | None:
    return PAPER_RESULTS.get((situation, variant), {}).get(metric)
