"""The Python package on real views: the agent, descriptors, errors, the scikit-learn
classifier. ``LENSE_PY_FAIL_CHECK=1`` makes ``test_the_agent_recognises_held_out_views``
expect a wrong label, so ``run-tests.sh`` can prove the suite fails when answers are wrong."""

import math
import os

import numpy as np
import pytest

import lense

from conftest import CATEGORIES, UNSEEN

FAIL_CHECK = os.environ.get("LENSE_PY_FAIL_CHECK") == "1"


def taught_agent(views, per_category=6, **options):
    agent = lense.Agent(**options)
    for category in CATEGORIES[:3]:
        agent.teach(category, views(category, per_category))
    return agent


def test_read_cloud_gives_finite_xyz_rgb_rows(views):
    cloud = views("cocacola", 1)[0]
    assert cloud.dtype == np.float32
    assert cloud.ndim == 2 and cloud.shape[1] == 6 and cloud.shape[0] > 100
    assert np.isfinite(cloud).all()
    assert (cloud[:, 3:] >= 0).all() and (cloud[:, 3:] <= 255).all()
    # A real view of a table-top object: centimetres to a metre or two from the sensor.
    extent = cloud[:, :3].max(axis=0) - cloud[:, :3].min(axis=0)
    assert 0.01 < extent.max() < 2.0


def test_read_cloud_of_a_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(OSError, match="nothing.pcd"):
        lense.read_cloud(tmp_path / "nothing.pcd")


@pytest.mark.parametrize(
    "representation, length",
    [("esf", 640), ("good", 243), ("good(bins=5)", 75), ("vfh", 308), ("grsd", 21)],
)
def test_descriptors_have_their_lengths(views, representation, length):
    cloud = views("bowl", 1)[0]
    vector = lense.describe(cloud, representation)
    assert vector.dtype == np.float32 and vector.shape == (length,)
    assert np.isfinite(vector).all() and vector.any()
    # Geometry only: the colour columns change nothing, and it is deterministic.
    np.testing.assert_array_equal(lense.describe(cloud[:, :3], representation), vector)


def test_descriptors_tell_objects_apart(views):
    bowl, bowl2 = views("bowl", 2)
    fork = views("fork", 1)[0]
    esf = [lense.describe(c, "esf") for c in (bowl, bowl2, fork)]
    assert np.abs(esf[0] - esf[1]).sum() < np.abs(esf[0] - esf[2]).sum()


def test_the_agent_recognises_held_out_views(views):
    agent = lense.Agent("good+esf+vfh+grsd", k=3, unknown="off")
    right = total = 0
    for category in CATEGORIES:
        seen = views(category, 12)
        agent.teach(category, seen[0::2])
    assert agent.categories() == CATEGORIES
    assert [m.split("(")[0] for m in agent.members()] == ["good", "esf", "vfh", "grsd"]
    for category in CATEGORIES:
        for view in views(category, 12)[1::2]:
            answer = agent.recognize(view)
            expected = "not-" + category if FAIL_CHECK else category
            right += answer["label"] == expected
            total += 1
            assert len(answer["members"]) == 4
            assert {"member", "label", "votes", "distance", "nearest", "novelty"} <= set(
                answer["members"][0]
            )
            assert 1 <= answer["votes"] <= 4 and answer["distance"] >= 0
    # Chance is 1/4; neighbouring views of the same object are close.
    assert right / total >= 0.75, f"{right}/{total} held-out views recognised"


def test_a_u8_agent_is_smaller_and_answers_alike(views):
    agents = {q: lense.Agent("esf+good", unknown="off", quantize=q) for q in ("off", "u8")}
    for category in CATEGORIES:
        for agent in agents.values():
            agent.teach(category, views(category, 12)[0::2])
    full, small = (len(agents[q].to_bytes()) for q in ("off", "u8"))
    assert small < full / 3, f"u8 memory {small} bytes, f32 {full}"
    same = total = 0
    for category in CATEGORIES:
        for view in views(category, 12)[1::2]:
            labels = [agents[q].recognize(view)["label"] for q in ("off", "u8")]
            same += labels[0] == labels[1]
            total += 1
    assert same >= total - 1, f"{same}/{total} answers agree"


def test_an_unseen_category_is_novel_and_named_nearest(views):
    agent = taught_agent(views, unknown="auto")
    taught = CATEGORIES[:3]
    unseen = [agent.recognize(v) for v in views(UNSEEN, 6)]
    held_out = [agent.recognize(v) for c in taught for v in views(c, 12)[1::2]]
    for answer in unseen + held_out:
        # The evidence always names a category; an unknown answer is one above threshold.
        assert answer["nearest"] in taught
        assert answer["novelty"] is not None
        if answer["label"] is None:
            assert answer["novelty"] > 1
    novelty = lambda answers: float(np.median([a["novelty"] for a in answers]))
    print(f"median novelty: unseen {novelty(unseen):.3f}, held-out {novelty(held_out):.3f}")
    assert novelty(unseen) > novelty(held_out)
    assert any(a["label"] is None for a in unseen), "no view of the unseen category is unknown"
    assert sum(a["label"] is None for a in held_out) < len(held_out) / 4
    # A view it was taught is known, and close.
    same = agent.recognize(views(taught[0], 6)[0])
    assert same["label"] == taught[0] and same["novelty"] < 1


def test_a_correction_is_learnt_at_once(views):
    agent = taught_agent(views, per_category=3, k=1)
    juice = views(UNSEEN, 1)[0]
    agent.correct(UNSEEN, juice)
    assert UNSEEN in agent.categories()
    assert agent.recognize(juice)["label"] == UNSEEN


def test_save_and_load_give_the_same_answers(views, tmp_path):
    agent = taught_agent(views, per_category=4)
    queries = [views(c, 5)[-1] for c in CATEGORIES]
    before = [agent.recognize(q) for q in queries]
    path = tmp_path / "robot.lense"
    agent.save(path)
    again = lense.Agent.load(str(path))
    assert again.categories() == agent.categories()
    assert again.members() == agent.members()
    assert [again.recognize(q) for q in queries] == before


def test_loading_what_is_not_a_memory_fails_clearly(tmp_path):
    with pytest.raises(OSError, match="missing.lense"):
        lense.Agent.load(tmp_path / "missing.lense")
    junk = tmp_path / "junk.lense"
    junk.write_bytes(b"not a memory file at all")
    with pytest.raises(ValueError, match="junk.lense"):
        lense.Agent.load(junk)


def test_bad_input_is_a_value_error_with_a_reason(views):
    agent = taught_agent(views, per_category=2, representations="good")
    good = np.zeros((50, 3), dtype=np.float32) + np.linspace(0, 0.1, 50)[:, None]
    cases = [
        (np.zeros((50, 4)), r"\(N, 3\).*got shape \(50, 4\)"),
        (np.zeros(30), r"got shape \(30,\)"),
        (np.zeros((0, 3)), "empty"),
        (np.vstack([good, [[math.nan, 0, 0]]]), "point 50 has a non-finite coordinate"),
        (np.vstack([good, [[0, math.inf, 0]]]), "non-finite"),
        (np.hstack([good, np.full((50, 3), 300.0)]), "colour value 300"),
        ([[0, 0, "x"]], "array of numbers"),
    ]
    for cloud, message in cases:
        for call in (agent.recognize, lense.describe, lambda c: agent.teach("cup", [c])):
            with pytest.raises(ValueError, match=message):
                call(cloud)
    assert agent.categories() == CATEGORIES[:3], "a failed teach stored nothing"
    with pytest.raises(ValueError, match="unknown"):
        agent.teach("unknown", [good])
    with pytest.raises(ValueError, match="empty"):
        agent.correct("", good)
    with pytest.raises(ValueError, match="representation `nosuch`"):
        lense.describe(good, "nosuch")
    with pytest.raises(ValueError, match="unknown distance `nosuch`"):
        lense.Agent(distance="nosuch")
    with pytest.raises(ValueError, match="unknown fusion"):
        lense.Agent(fusion="nosuch")
    with pytest.raises(ValueError, match="k must be"):
        lense.Agent(k=0)
    with pytest.raises(ValueError, match="is a grid"):
        lense.Agent("good(bins=5|9)")
    with pytest.raises(ValueError, match="unknown threshold"):
        lense.Agent(unknown="sometimes")
    with pytest.raises(ValueError, match="got `u4`"):
        lense.Agent(quantize="u4")


def sample(views, categories, per_category):
    X, y = [], []
    for category in categories:
        for cloud in views(category, per_category):
            X.append(cloud)
            y.append(category)
    return X, y


def test_cross_val_score_works_and_is_well_above_chance(views):
    from sklearn.model_selection import cross_val_score

    X, y = sample(views, CATEGORIES, 9)
    scores = cross_val_score(lense.Classifier("good+esf"), X, y, cv=3)
    print(f"cross_val_score over {len(CATEGORIES)} categories: {scores} mean {scores.mean():.3f}")
    assert scores.shape == (3,)
    # Chance is 0.25; a classifier that learnt nothing, or mixed up labels, stays far below.
    assert scores.mean() >= 0.8, scores


def test_partial_fit_teaches_new_categories_without_forgetting(views):
    X, y = sample(views, CATEGORIES[:2], 6)
    classifier = lense.Classifier("good+esf", k=1).fit(X[0::2], y[0::2])
    assert list(classifier.classes_) == CATEGORIES[:2]
    X2, y2 = sample(views, CATEGORIES[2:], 6)
    classifier.partial_fit(X2[0::2], y2[0::2])
    assert list(classifier.classes_) == CATEGORIES
    assert classifier.score(X[1::2] + X2[1::2], y[1::2] + y2[1::2]) >= 0.75
    predicted = classifier.predict(X2[1::2])
    # The categories taught last are recognised (nothing was retrained to learn them).
    assert (predicted == np.array(y2[1::2])).mean() >= 0.5, predicted


def test_the_classifier_clones_and_keeps_label_types(views):
    from sklearn.base import clone
    from sklearn.exceptions import NotFittedError

    classifier = lense.Classifier("esf", k=1, unknown="auto", unknown_label=-1)
    copy = clone(classifier)
    assert copy.get_params() == classifier.get_params()
    with pytest.raises(NotFittedError):
        copy.predict(views("bowl", 1))
    X, _ = sample(views, CATEGORIES[:2], 4)
    copy.fit(X, [0, 0, 0, 0, 1, 1, 1, 1])
    assert list(copy.classes_) == [0, 1]
    predicted = copy.predict(X)
    assert list(predicted) == [0, 0, 0, 0, 1, 1, 1, 1]


def test_agents_and_fitted_classifiers_pickle_with_their_memory(views):
    import pickle

    agent = taught_agent(views, per_category=2, representations="good+esf")
    query = views(CATEGORIES[1], 5)[-1]
    again = pickle.loads(pickle.dumps(agent))
    assert again.categories() == agent.categories()
    assert again.recognize(query) == agent.recognize(query)
    with pytest.raises(ValueError, match="not a valid lense memory"):
        lense.Agent.from_bytes(b"garbage")
    X, y = sample(views, CATEGORIES[:2], 4)
    classifier = pickle.loads(pickle.dumps(lense.Classifier("esf").fit(X, y)))
    assert list(classifier.predict(X)) == y


def test_cross_val_score_runs_in_parallel_workers(views):
    from sklearn.model_selection import cross_val_score

    X, y = sample(views, CATEGORIES[:3], 6)
    serial = cross_val_score(lense.Classifier("good"), X, y, cv=3)
    parallel = cross_val_score(lense.Classifier("good"), X, y, cv=3, n_jobs=2)
    np.testing.assert_array_equal(serial, parallel)


def test_the_command_line_reads_the_memory_and_gives_the_same_answer(views, tmp_path):
    """Python and `lense recognize --json` are one library: same memory file, same answer.
    Needs the `lense` binary in LENSE_BIN (run-tests.sh sets it when target/debug/lense
    exists, as after the workspace tests)."""
    import json
    import subprocess

    binary = os.environ.get("LENSE_BIN")
    if not binary:
        pytest.skip("LENSE_BIN is not set: no lense binary to compare with")
    agent = taught_agent(views, per_category=3)
    memory = tmp_path / "robot.lense"
    agent.save(memory)
    query = tmp_path / "query.pcd"
    # The query as a file the command reads: an ascii PCD of x y z.
    cloud = views(UNSEEN, 2)[1]
    header = (
        "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {len(cloud)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(cloud)}\nDATA ascii\n"
    )
    query.write_text(header + "\n".join(" ".join(repr(float(v)) for v in p[:3]) for p in cloud) + "\n")
    run = subprocess.run(
        [binary, "recognize", "--memory", str(memory), "--json", str(query)],
        capture_output=True, text=True, check=True,
    )
    command = json.loads(run.stdout)
    command.pop("view")
    ours = agent.recognize(cloud[:, :3])

    def rounded(answer):
        return json.loads(json.dumps(answer), parse_float=lambda s: round(float(s), 5))

    assert rounded(command) == rounded(ours)
