"""When evaluations run and what their points say (issue #28, item 17): an evaluation's env steps and learner
updates are both those of its start (updates were read at its end before), and an evaluation that lasts past two
multiples of episodes.eval_every_steps is logged as the only point for them."""
import csv

from tf_node.core.rl_actor import Schedule

from test_rl_system import PointWorlds, point_config, systems  # noqa: F401 - the fixture


def test_a_multiple_passed_during_an_evaluation_is_counted_and_named():
    schedule = Schedule(100, 5, learner_updates=lambda: 7)
    for _ in range(100):
        schedule.count_step()
    assert schedule.evaluation_due() and schedule.last_skipped == [] and not schedule.evaluation_due()
    for _ in range(150):  # the evaluation ran while the other actors took 150 steps: past 200, not 300
        schedule.count_step()
    assert schedule.evaluation_due() and schedule.last_skipped == [] and schedule.skipped == 0  # 200's, late
    for _ in range(260):  # at 510: past 300, 400 and 500 since the last one
        schedule.count_step()
    assert schedule.evaluation_due()
    assert schedule.last_skipped == [300, 400] and schedule.skipped == 2
    assert schedule.learner_updates() == 7


def test_an_evaluation_reports_the_updates_of_its_start(tmp_path, systems):
    system = systems(point_config(tmp_path, namespaces=("p0", "p1"), replay={"min_size": 20},
                                  episodes={"eval_every_steps": 150, "eval_episodes": 3, "max_steps": 10}))
    at_start, at_end = [], []
    system.episode_start_sinks.append(lambda record: record.evaluation and record.eval_index == 0
                                      and at_start.append(system.learner_updates()))
    system.evaluation_sinks.append(lambda result: at_end.append(system.learner_updates()))
    PointWorlds(system, ["p0", "p1"]).run(400)
    evaluations = system.episode_stats.evaluations
    assert len(evaluations) >= 2
    assert [e.learner_updates for e in evaluations] == at_start[:len(evaluations)]
    assert any(end > start for start, end in zip(at_start, at_end))  # actor 1's updates went on meanwhile
    with open(tmp_path / "eval.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert [int(r["learner_updates"]) for r in rows] == [e.learner_updates for e in evaluations]
    assert [int(r["env_steps"]) for r in rows] == [e.env_steps for e in evaluations]
