"""Compositional controllers: learn from numpy targets, save and load, step and respond."""
import numpy as np
import pytest

import compctl

T = 40
drive = np.sin(np.arange(T) * 2 * np.pi / 20)[:, None]
targets = [0.5 * np.sin(np.arange(T) * 2 * np.pi / 20 + 0.3), 0.3 * np.cos(np.arange(T) * 2 * np.pi / 10)]


@pytest.fixture(scope="module")
def learnt():
    controller = compctl.Controller(tau=4.0)
    results = controller.learn([drive, drive], targets, names=["a", "b"], sub_controller={"neurons": 3},
                               seed=5, threads=2, max_epochs=40, threshold=None)
    return controller, results


def test_learning_adds_one_task_per_target_and_reports_it(learnt):
    controller, results = learnt
    assert controller.task_names == ["a", "b"] and controller.task_count == 2
    assert [r["epochs"] for r in results] == [40, 40]
    for k, r in enumerate(results):
        outputs = controller.respond(k, drive)
        assert outputs.shape == (T, 1)
        # The same loss up to summation order (Eigen's squaredNorm vectorises, numpy sums pairwise).
        assert r["error"] == pytest.approx(np.sum((outputs[:, 0] - targets[k]) ** 2), rel=1e-12)
        assert np.array_equal(r["outputs"], outputs)
    assert np.allclose(controller.gating_table.sum(axis=1), 1.0)
    assert controller.gating_table[0, 1] == 0.0


def test_the_same_seed_learns_the_same_bits(learnt):
    controller, _ = learnt
    again = compctl.Controller(tau=4.0)
    again.learn([drive, drive], targets, names=["a", "b"], sub_controller={"neurons": 3}, seed=5, threads=1,
                max_epochs=40, threshold=None)
    assert again.to_json() == controller.to_json()


def test_saved_and_loaded_it_steps_the_bits_of_its_whole_response(learnt, tmp_path):
    controller, _ = learnt
    controller.save(tmp_path / "controller.json")
    loaded = compctl.Controller.load(tmp_path / "controller.json")
    assert loaded.to_json() == controller.to_json()
    for k in range(2):
        loaded.reset(k)
        stepped = np.array([loaded.step(x) for x in drive])
        assert np.array_equal(stepped, controller.respond(k, drive))


def test_bad_inputs_raise_value_error(learnt, tmp_path):
    controller, _ = learnt
    with pytest.raises(ValueError, match="columns"):
        controller.respond(0, np.zeros((5, 2)))
    with pytest.raises(ValueError):
        controller.reset(7)
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(ValueError, match="broken.json"):
        compctl.Controller.load(tmp_path / "broken.json")
    with pytest.raises(ValueError, match="tau"):
        compctl.Controller(tau=-1.0)
