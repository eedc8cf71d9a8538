"""Voice-reminder events: every rule of ENV_SPEC "Inducement", against scripted cases.

Events last 2 s = 20 steps at dt 0.1: a reminder pressed on step 1 is judged at the end of
step 20, on the positions after that step's motion.
"""

import numpy as np
import pytest

from tests.conftest import act, make_world

EVENT = 20
NO_GOAL_REWARD = {"rewards": {"on_goal_per_second": 0.0, "group_penalty_per_second": 0.0}}


def run(w, schedule, steps):
    """Step `steps` times; `schedule(i)` gives (linear, rotation, induce) lists for step i (1-based)."""
    rewards, status = [], []
    for i in range(1, steps + 1):
        lin, rot, ind = schedule(i)
        r = w.step(act(w, linear=lin, rotation=rot, induce=ind))
        rewards.append(r.reward[0].copy())
        status.append(r.observation["status"][0].copy())
    return np.array(rewards), np.array(status)


def test_inducee_that_steps_1_2_m_away_gets_plus_012_after_2_s():
    # Inducer 0 at the origin; inducee 1 at 1.5 m facing away (+x) walks 0.06 m/step:
    # 20 steps -> 1.2 m further away (separation gain 1.2 >= 0.5, displacement 1.2 >= 1).
    w = make_world(
        [((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (-6.0, 6.0))],
        agent={"forward_speed": 0.6},
        **NO_GOAL_REWARD,
    )
    rewards, status = run(w, lambda i: ([0, 1], 0, [1 if i == 1 else 0, 0]), EVENT + 1)
    np.testing.assert_allclose(w.pos[0, 1], [2.7 + 0.06, 0.0])
    assert (rewards[: EVENT - 1] == 0).all()
    assert rewards[EVENT - 1, 1] == pytest.approx(0.12)
    # The inducer did not come closer to its goal: it fails.
    assert rewards[EVENT - 1, 0] == pytest.approx(-0.12)
    # Status flags, observed after each step: set after steps 1-19, cleared by the judgement
    # at the end of step 20 (the event covered the motion of steps 1-20).
    assert (status[: EVENT - 1, 0, 1] == 1).all() and (status[: EVENT - 1, 1, 2] == 1).all()
    assert status[EVENT - 1, 0, 1] == 0 and status[EVENT - 1, 1, 2] == 0


def test_inducee_that_does_not_move_enough_is_punished():
    w = make_world([((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (-6.0, 6.0))], **NO_GOAL_REWARD)
    # 5 steps forward = 0.7 m: gain 0.7 >= 0.5 but displacement 0.7 < 1.0.
    rewards, _ = run(w, lambda i: ([0, 1 if i <= 5 else 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert rewards[-1, 1] == pytest.approx(-0.12)


def test_inducee_moving_1m_without_separating_is_punished():
    # Recipient walks 1.1 m across (+y, 0.055 m/step): displacement 1.1 >= 1, but its distance
    # to the inducer grows only from 1.5 to sqrt(1.5^2 + 1.1^2) = 1.860 (gain 0.36 < 0.5).
    w = make_world(
        [((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 90.0), (-6.0, 6.0))],
        agent={"forward_speed": 0.55},
        **NO_GOAL_REWARD,
    )
    rewards, _ = run(w, lambda i: ([0, 1], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert rewards[-1, 1] == pytest.approx(-0.12)


def _inducer_case(inducer_moves: bool, recipient_pos, recipient_goal):
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((*recipient_pos, 0.0), recipient_goal)], **NO_GOAL_REWARD)
    rewards, _ = run(w, lambda i: ([1 if inducer_moves else 0, 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    return rewards[-1, 0]


def test_inducer_success():
    # Inducer drives 2.8 m toward its goal 6 m away; recipient 2 m to its side, on its goal.
    assert _inducer_case(True, (0.0, 2.0), (0.0, 2.0)) == pytest.approx(0.12)


def test_inducer_fails_without_recipients():
    assert _inducer_case(True, (0.0, 2.6), (0.0, 2.6)) == pytest.approx(-0.12)  # 2.6 m > 2.5 m


def test_inducer_fails_without_progress():
    assert _inducer_case(False, (0.0, 2.0), (0.0, 2.0)) == pytest.approx(-0.12)


def test_inducer_fails_when_a_recipient_goal_is_farther():
    # Recipient's goal is 7.1 m away, the inducer's 6 m.
    assert _inducer_case(True, (0.0, 2.0), (-5.0, -3.0)) == pytest.approx(-0.12)


def test_inducer_progress_of_exactly_less_than_1m_fails():
    # 7 steps forward = 0.98 m < 1 m.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((0.0, 2.0, 0.0), (0.0, 2.0))], **NO_GOAL_REWARD)
    rewards, _ = run(w, lambda i: ([1 if i <= 7 else 0, 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert rewards[-1, 0] == pytest.approx(-0.12)
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((0.0, 2.0, 0.0), (0.0, 2.0))], **NO_GOAL_REWARD)
    rewards, _ = run(w, lambda i: ([1 if i <= 8 else 0, 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert rewards[-1, 0] == pytest.approx(0.12)  # 1.12 m


def test_cooldown_and_three_use_limit():
    # Pressing every step: reminders start on steps 1, 81 and 161 (8 s cooldown), and the
    # fourth (step 241) is refused by the 3-per-episode limit.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], **NO_GOAL_REWARD)
    _, status = run(w, lambda i: (0, 0, 1), 300)
    starts = np.flatnonzero(np.diff(np.concatenate([[0], status[:, 0, 1]])) > 0) + 1
    assert starts.tolist() == [1, 81, 161]
    assert w.reminders_used[0, 0] == 3
    # With a limit of 5, the cooldown alone spaces them.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], inducement={"max_uses": 5}, **NO_GOAL_REWARD)
    _, status = run(w, lambda i: (0, 0, 1), 300)
    starts = np.flatnonzero(np.diff(np.concatenate([[0], status[:, 0, 1]])) > 0) + 1
    assert starts.tolist() == [1, 81, 161, 241]


def test_no_reminder_while_induced():
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((1.5, 0.0, 0.0), (-6.0, 6.0))], **NO_GOAL_REWARD)
    # Agent 0 induces on step 1; agent 1 presses on every later step.
    _, status = run(w, lambda i: (0, 0, [1, 0] if i == 1 else [0, 1]), EVENT + 1)
    assert (status[:EVENT, 1, 1] == 0).all()  # never an inducer while an inducee
    assert status[EVENT, 1, 1] == 1  # free again on step 21
    assert w.reminders_used[0].tolist() == [1, 1]


def test_two_simultaneous_reminders_make_each_other_inducer_and_inducee():
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((1.5, 0.0, 180.0), (-6.0, 0.0))], **NO_GOAL_REWARD)
    rewards, status = run(w, lambda i: (0, 0, [1, 1] if i == 1 else [0, 0]), EVENT)
    np.testing.assert_array_equal(status[0], [[0, 1, 1], [0, 1, 1]])
    # Nobody moved: each fails as inducer and as inducee: -0.24.
    np.testing.assert_allclose(rewards[-1], [-0.24, -0.24])
    assert w.inducer_events[0].tolist() == [1, 1] and w.inducee_events[0].tolist() == [1, 1]


def test_an_agent_induced_by_two_events_is_judged_twice():
    w = make_world(
        [((-1.0, 0.0, 0.0), (6.0, 0.0)), ((1.0, 0.0, 180.0), (-6.0, 0.0)), ((0.0, 1.0, 90.0), (0.0, 1.0))],
        agent={"forward_speed": 0.6},
        **NO_GOAL_REWARD,
    )
    # Agents 0 and 1 induce at once; agent 2 walks 1.2 m up (+y) away from both:
    # distance to each grows from sqrt(2) = 1.414 to sqrt(1 + 2.2^2) = 2.417 (gain 1.0).
    rewards, status = run(w, lambda i: ([0, 0, 1], 0, [1, 1, 0] if i == 1 else 0), EVENT)
    assert status[0, 2, 2] == 1
    assert rewards[-1, 2] == pytest.approx(0.24)


def test_a_crashed_inducers_event_is_dropped():
    # Inducer 0 drives into a wall 1 m ahead during its event: it crashes (-1) and its event
    # gives no rewards; the recipient is no longer an inducee.
    w = make_world(
        [((0.0, 0.0, 0.0), (6.0, 0.0)), ((0.0, 2.0, 0.0), (0.0, 2.0))],
        walls=[(1.0, -1.0, 1.0, 1.0)],
        **NO_GOAL_REWARD,
    )
    rewards, status = run(w, lambda i: ([1, 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    crash = int(np.flatnonzero(rewards[:, 0] < 0)[0])
    assert rewards[crash, 0] == pytest.approx(-1.0)
    assert (rewards[:, 1] == 0).all()
    assert (rewards[crash + 1 :, 0] == 0).all()
    assert status[crash, 1, 2] == 0


def test_inducement_disabled_ignores_the_voice_action():
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((1.5, 0.0, 0.0), (-6.0, 6.0))], inducement={"enabled": False})
    _, status = run(w, lambda i: (0, 0, 1), 5)
    assert (status[:, :, 1:] == 0).all() and w.reminders_used.sum() == 0


def test_voice_available_says_exactly_when_a_press_would_start_a_reminder():
    # Agent 0 presses on every step, agent 1 (1.5 m away) never. Before step i the availability
    # must predict whether step i starts a reminder: steps 1, 81, 161 for agent 0; agent 1 is an
    # inducee during steps 2-20, 82-100 and 162-180 and free otherwise.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((1.5, 0.0, 0.0), (-6.0, 6.0))], **NO_GOAL_REWARD)
    available = []
    for _ in range(300):
        available.append(w.voice_available()[0].copy())
        w.step(act(w, induce=[1, 0]))
    available = np.array(available)
    assert (np.flatnonzero(available[:, 0]) + 1).tolist() == [1, 81, 161]
    busy = {i for start in (1, 81, 161) for i in range(start + 1, start + EVENT)}
    assert [i for i in range(1, 301) if not available[i - 1, 1]] == sorted(busy)
    # With inducement off nobody can ever press.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], inducement={"enabled": False})
    assert not w.voice_available().any()


# ------------------------------------------------------------------ step-aside shaping [A]
STEP_ASIDE = {
    "rewards": {
        "on_goal_per_second": 0.0,
        "group_penalty_per_second": 0.0,
        "inducer_success": 0.0,
        "inducer_failure": 0.0,
        "inducee_success": 0.0,
        "inducee_failure": 0.0,
        "inducee_separation_per_metre": 0.1,
    }
}


def test_step_aside_shaping_pays_k_per_metre_the_inducee_moves_away_during_the_event():
    # Inducer 0 at the origin, its goal 6 m away; recipient 1 at 1.5 m (its goal 1 m away) facing
    # away (+x) walks 0.14 m/step for 25 steps. Only the 20 steps of the event count: 0.1 x 2.8 m;
    # the inducer and a third agent out of reach (3 m) get nothing.
    w = make_world(
        [((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (1.5, 1.0)), ((0.0, 3.0, 90.0), (6.0, -6.0))],
        **STEP_ASIDE,
    )
    rewards, _ = run(w, lambda i: ([0, 1, 1], 0, [1 if i == 1 else 0, 0, 0]), EVENT + 5)
    np.testing.assert_allclose(rewards[:EVENT, 1], 0.1 * 0.14)
    assert rewards[:, 1].sum() == pytest.approx(0.1 * 2.8)
    assert (rewards[:, [0, 2]] == 0).all()


def test_step_aside_shaping_counts_the_inducees_own_motion_only():
    # The inducer walks straight at a recipient that stands still: the separation shrinks by
    # 0.7 m, but the recipient did not move, so its shaping is 0. Walking back toward the
    # inducer costs it: 5 steps of 0.07 m = -0.035.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((2.0, 0.0, 0.0), (2.0, 1.0))], **STEP_ASIDE)
    rewards, _ = run(w, lambda i: ([1 if i <= 5 else 0, 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert (rewards[:, 1] == 0).all()
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0)), ((2.0, 0.0, 0.0), (2.0, 1.0))], **STEP_ASIDE)
    rewards, _ = run(w, lambda i: ([0, 2 if i <= 5 else 0], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert rewards[:, 1].sum() == pytest.approx(-0.1 * 0.35)


def test_step_aside_shaping_needs_the_inducer_to_have_the_farther_goal():
    # The recipient's goal (6.2 m) is farther than the inducer's (6 m): the request is not a fair
    # one (ENV_SPEC's inducer condition), so stepping aside earns no shaping (two agents on
    # their goals cannot farm it by calling each other).
    w = make_world([((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (1.5, -6.2))], **STEP_ASIDE)
    rewards, _ = run(w, lambda i: ([0, 1], 0, [1 if i == 1 else 0, 0]), EVENT)
    assert (rewards == 0).all()


def test_step_aside_shaping_is_off_by_default_and_without_events():
    w = make_world([((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (6.0, 6.0))], **NO_GOAL_REWARD)
    assert w.config.rewards.inducee_separation_per_metre == 0.0
    shaped = make_world([((0.0, 0.0, 0.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (6.0, 6.0))], **STEP_ASIDE)
    rewards, _ = run(shaped, lambda i: ([0, 1], 0, 0), EVENT)  # nobody calls: no event, no shaping
    assert (rewards == 0).all()


def test_step_aside_shaping_stops_on_the_step_its_inducer_crashes():
    # The inducer (goal 6 m away) calls and drives into a wall 1 m behind it; the recipient (goal
    # 1 m away) walks straight away, 0.14 m per step: 0.1 x 0.14 per step while the event runs,
    # nothing from the step of the inducer's crash on (the event is dropped with it).
    w = make_world(
        [((0.0, 0.0, 180.0), (-6.0, 0.0)), ((1.5, 0.0, 0.0), (1.5, 1.0))],
        walls=[(-1.0, -2.0, -1.0, 2.0)],
        **STEP_ASIDE,
    )
    rewards, crash_step = [], None
    for i in range(1, EVENT + 1):
        r = w.step(act(w, linear=1, induce=[1 if i == 1 else 0, 0]))
        rewards.append(r.reward[0, 1])
        if crash_step is None and r.agent_terminated[0, 0]:
            crash_step = i
    # The front face (x - 0.325) meets the wall once x < -0.675: on the 5th step of 0.14 m.
    assert crash_step == 5 and w.alive[0, 1]
    np.testing.assert_allclose(rewards[: crash_step - 1], 0.1 * 0.14)
    assert rewards[crash_step - 1 :] == [0.0] * (EVENT - crash_step + 1)
