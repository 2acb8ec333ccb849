"""wl tune: the tuner on a toy objective, its budget, failures, resume, and the command's errors."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from wlcli.cli import app
from wlcli.errors import WlError
from wlcli.experiment import tune as core

runner = CliRunner()

TOY = {"x": core.Float(-2.0, 2.0), "k": core.Choice((1, 2, 3))}


def toy(k, params):
    """Maximum 0 at x = 0.7, k = 2."""
    return -((params["x"] - 0.7) ** 2) - (params["k"] != 2), []


def _run(objective, trials, seed=0, study=None, start=None):
    config = core.TuneConfig(trials=trials, repeats=1, held_out=1, startup=5)
    study = study or core.open_study(None, {"toy": 1})
    return core.run_trials(TOY, start or {"x": -1.5, "k": 1}, objective, config, seed=seed, study=study)


def test_tuner_finds_the_toy_optimum_and_beats_random_sampling():
    trials = _run(toy, 40)
    best = core.best_trial(trials)
    assert best.params["k"] == 2
    assert abs(best.params["x"] - 0.7) < 0.25
    # trial 0 is the starting settings, whatever the sampler would draw
    assert trials[0].params == {"x": -1.5, "k": 1}


def test_budget_is_respected_and_every_trial_is_recorded():
    calls = []

    def counted(k, params):
        calls.append(k)
        return toy(k, params)

    trials = _run(counted, 7)
    assert calls == list(range(7))
    assert [t.number for t in trials] == list(range(7))


def test_a_nan_trial_is_recorded_as_failed_and_the_tune_goes_on():
    def sometimes_nan(k, params):
        if k == 2:
            return math.nan, []
        if k == 3:
            raise WlError("a Q value became NaN")
        return toy(k, params)

    trials = _run(sometimes_nan, 6)
    assert [t.state for t in trials] == ["complete", "complete", "failed", "failed", "complete", "complete"]
    assert "NaN" in trials[3].error
    assert core.best_trial(trials).state == "complete"


def test_resume_after_an_interruption_keeps_finished_trials_and_gives_the_same_tune(tmp_path):
    whole = _run(toy, 12, seed=3)
    path = tmp_path / "study.journal"
    calls = []

    def interrupted(k, params):
        calls.append(k)
        if k == 6:
            raise KeyboardInterrupt
        return toy(k, params)

    with pytest.raises(KeyboardInterrupt):
        _run(interrupted, 12, seed=3, study=core.open_study(path, {"toy": 1}))
    resumed = _run(
        interrupted_ok := (lambda k, p: (calls.append(k), toy(k, p))[1]),
        12,
        seed=3,
        study=core.open_study(path, {"toy": 1}),
    )
    del interrupted_ok
    assert calls == list(range(7)) + list(range(6, 12))  # 0-5 kept, 6 run again
    assert [t.params for t in resumed] == [t.params for t in whole]
    assert [t.value for t in resumed] == [t.value for t in whole]


def test_a_study_of_another_tune_is_refused(tmp_path):
    path = tmp_path / "study.journal"
    core.open_study(path, {"method": "wq", "seed": 0})
    with pytest.raises(WlError, match="seed"):
        core.open_study(path, {"method": "wq", "seed": 1})


def test_every_learned_method_has_a_space_of_learnconfig_fields():
    from wlcli.experiment.collection import LearnConfig
    from wlcli.selection.registry import METHODS

    names = {f for f in LearnConfig.__dataclass_fields__}
    for m in METHODS.values():
        if not m.uses_q and not m.full_space:
            with pytest.raises(WlError, match="nothing to tune"):
                core.space_for(m)
            continue
        space = core.space_for(m)
        assert space and set(space) <= names, m.name
        assert "gamma" not in space  # the paper fixes it


def test_with_start_widens_the_space_to_hold_the_starting_settings():
    space = core.with_start({"a": core.Float(0.1, 0.5, log=True), "b": core.Choice((1, 2))}, {"a": 0.9, "b": 7})
    assert space["a"].high == 0.9 and space["a"].low == 0.1
    assert 7 in space["b"].values


@pytest.mark.parametrize(
    "args, says",
    [
        (["--budget", "0"], "--budget 0"),
        (["--budget", "-3"], "--budget -3"),
        (["--repeats", "0"], "--repeats 0"),
        (["--settings", "alpha,colour"], "'colour' is not tuned for wq"),
        (["--settings", "net_lr"], "'net_lr' is not tuned for wq"),
    ],
)
def test_bad_options_are_one_line_and_exit_2(tmp_path, args, says):
    result = runner.invoke(app, ["tune", "--method", "wq", "--scale", "quick", "--out", str(tmp_path / "t"), *args])
    assert result.exit_code == 2, result.output
    assert says in result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "t").exists()


def test_a_fixed_program_is_refused():
    result = runner.invoke(app, ["tune", "--method", "hand-coded", "--scale", "quick"])
    assert result.exit_code == 2
    assert "nothing to tune" in result.output


def test_wl_tune_end_to_end_saves_the_trial_table_and_is_reproducible(tmp_path):
    def once(out):
        args = [
            "tune",
            "--method",
            "wq",
            "--scale",
            "quick",
            "--budget",
            "4",
            "--held-out",
            "3",
            "--seed",
            "5",
            "--out",
            str(out),
            "--json",
        ]
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
        return json.loads(result.output)

    a = once(tmp_path / "a")
    b = once(tmp_path / "b")
    assert a["trials"] == [dict(t, wall_s=t["wall_s"]) for t in a["trials"]]
    assert [t["params"] for t in a["trials"]] == [t["params"] for t in b["trials"]]
    assert [t["value"] for t in a["trials"]] == [t["value"] for t in b["trials"]]
    assert a["before"]["score_per_100"] == b["before"]["score_per_100"]
    assert a["budget"] == {"trials": 4, "repeats": 3, "held_out": 3}
    # the amounts of experience are fixed by the scale, so quick tunes only the rates and inits
    assert "q_steps" not in a["space"] and "alpha" in a["space"]
    # trial 0 is the recipe's settings; the pick is the best search score
    assert a["trials"][0]["params"]["alpha"] == a["start"]["alpha"]
    values = [t["value"] for t in a["trials"] if t["state"] == "complete"]
    assert a["trials"][a["pick"]]["value"] == max(values)
    import pandas as pd

    frame = pd.read_csv(tmp_path / "a" / "trials.csv")
    assert list(frame["trial"]) == [0, 1, 2, 3] and frame["chosen"].sum() == 1
    assert "alpha" in frame.columns and "score_per_100" in frame.columns
    assert (tmp_path / "a" / "trials.md").read_text().startswith("# wl tune: wq")
    # the same folder resumes: nothing runs again, the same record comes out
    c = once(tmp_path / "a")
    assert [t["value"] for t in c["trials"]] == [t["value"] for t in a["trials"]]


def test_strengths_come_from_a_saved_search_of_the_same_method(tmp_path):
    from wlcli.agents.collection import AGENT_KEYS

    run = tmp_path / "evolve-wq"
    run.mkdir()
    weights = dict(zip(AGENT_KEYS, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]))
    (run / "result.json").write_text(json.dumps({"method": "wq", "summary": {"weights": weights}}))
    r, where = core.strengths_from(str(run), "wq")
    assert list(r) == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8] and where.endswith("result.json")
    with pytest.raises(WlError, match="a result of wq, not of negotiated"):
        core.strengths_from(str(run), "negotiated")
    result = runner.invoke(app, ["tune", "--method", "wq", "--scale", "quick", "--strengths-from", str(tmp_path)])
    assert result.exit_code == 2 and "no result.json" in result.output


def test_the_pick_is_written_into_the_recipes_learn_table_and_the_rest_is_kept(tmp_path):
    from wlcli.recipe import load_recipe

    text = (
        'method = "wq"\n\n[weights]\nd = 0.5\np = 0.5\nc = 0.5\nw = 0.5\nu = 0.5\ns = 0.5\nm = 0.5\nf = 0.5\n\n'
        "[learn]\n# old comment\nalpha = 0.05\nbeta = 0.1\n\n[search]\npopulation = 12 # kept\n"
    )
    new = core.recipe_with_learn(text, {"alpha": 0.0123456789, "beta": 0.1, "house_steps": 4000}, "tuned here")
    path = tmp_path / "r.toml"
    path.write_text(new)
    recipe = load_recipe(path)
    assert recipe.learn == {"alpha": 0.0123456789, "beta": 0.1, "house_steps": 4000}  # exactly as tried
    assert recipe.search == {"population": 12} and "population = 12 # kept" in new
    assert "old comment" not in new and "# tuned here" in new
    # a recipe with no [learn] gets one before its [search]
    bare = 'method = "wq"\n\n[search]\npopulation = 12\n'
    added = core.recipe_with_learn(bare, {"alpha": 0.2}, "c")
    assert added.index("[learn]") < added.index("[search]")
    path.write_text(added)
    assert load_recipe(path).learn == {"alpha": 0.2}


def test_apply_refuses_a_quick_tune(tmp_path):
    result = runner.invoke(
        app,
        [
            "tune",
            "--method",
            "wq",
            "--scale",
            "quick",
            "--budget",
            "2",
            "--held-out",
            "2",
            "--apply",
            "--out",
            str(tmp_path / "t"),
        ],
    )
    assert result.exit_code == 2 and "only a tune at --scale paper" in result.output


def test_a_trial_of_several_learnings_scores_their_mean_and_its_first_is_the_one_learning_trial():
    import numpy as np

    from wlcli.experiment.collection import child, evaluate, learn
    from wlcli.experiment.plan import resolve

    plan = resolve("wq", seed=3, scale="quick", sets=["evaluate.steps=500", "evaluate.houses=3"])
    records = {}
    for L in (1, 2):
        config = core.TuneConfig(trials=2, repeats=2, held_out=2, startup=2, learnings=L)
        records[L] = core.tune_method(plan, config, ["alpha"], core.open_study(None, {"L": L}))
    root = np.random.SeedSequence(3)
    protocol = plan.protocol.__class__(**{**plan.protocol.__dict__, "repeats": 2})
    alone = []
    for seed in (child(root, 2, 0), child(root, 2, 0, 1)):
        learnt = learn(plan.method, plan.weights, plan.world, plan.learn, [seed])
        alone.append(evaluate(plan.method, learnt, plan.world, protocol, child(root, 1)).scores[0])
    # trial 0 (the starting settings): one learning's score, and with 2 the mean of two learnings
    assert records[1]["trials"][0]["value"] == pytest.approx(alone[0].mean(), abs=1e-12)
    assert records[2]["trials"][0]["value"] == pytest.approx(np.mean(alone), abs=1e-12)
    assert alone[0].mean() != alone[1].mean()  # the second learning is another learning
    assert records[2]["budget"]["learnings"] == 2 and "learnings" not in records[1]["budget"]


def test_learnings_below_1_are_refused():
    with pytest.raises(WlError, match="tune.learnings"):
        core.TuneConfig(learnings=0)
