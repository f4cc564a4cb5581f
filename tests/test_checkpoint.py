"""Checkpoints: a run killed mid-way and restarted gives the uninterrupted result."""

from __future__ import annotations

import numpy as np
import pytest

import filsim.simulate as simulate_module
from filsim.scene import Scene


class Killed(Exception):
    """Stands for the job being killed between two sampling intervals."""


@pytest.fixture
def scene():
    return Scene().replace(
        {
            "filament.n_beads": 24,
            "filament.mubar": 3.35e5,
            "record.periods": 9,
            "initial.perturbation.noise": 1e-4,
        }
    )


def _killing_method(monkeypatch, after_calls):
    real = simulate_module.get_method
    calls = {"n": 0}

    def fake(name):
        method = real(name)

        def advance(*args):
            calls["n"] += 1
            if calls["n"] > after_calls:
                raise Killed
            return method.advance(*args)

        return type(method)(
            method.name, method.order, method.implicit, method.description, advance,
            method.new_history,
        )  # fmt: skip

    monkeypatch.setattr(simulate_module, "get_method", fake)


def test_resume_is_bitwise_identical(scene, tmp_path, monkeypatch):
    full = simulate_module.simulate(scene)
    ckpt = tmp_path / "run.checkpoint.nc"
    with monkeypatch.context() as m:
        _killing_method(m, after_calls=7)
        with pytest.raises(Killed):
            simulate_module.simulate(scene, checkpoint=ckpt, checkpoint_every=3)
    assert ckpt.is_file()  # written at periods 3 and 6
    resumed = simulate_module.simulate(scene, checkpoint=ckpt, checkpoint_every=3)
    np.testing.assert_array_equal(resumed.strobe_positions, full.strobe_positions)
    assert resumed.counters == full.counters
    assert not ckpt.exists()


@pytest.mark.parametrize("method", ["rodas4", "ndf", "auto"])
def test_sampled_resume_is_bitwise_identical(scene, tmp_path, monkeypatch, method):
    """Four samples per period: the NDF's history goes on from sample to sample and into
    the checkpoint, so the resumed run repeats the uninterrupted one to the bit."""
    scene = scene.replace({"record.samples_per_period": 4, "integrator.method": method})
    full = simulate_module.simulate(scene)
    ckpt = tmp_path / "run.checkpoint.nc"
    with monkeypatch.context() as m:
        _killing_method(m, after_calls=4 * 7 + 2)
        with pytest.raises(Killed):
            simulate_module.simulate(scene, checkpoint=ckpt, checkpoint_every=3)
    resumed = simulate_module.simulate(scene, checkpoint=ckpt, checkpoint_every=3)
    np.testing.assert_array_equal(resumed.sample_positions, full.sample_positions)
    assert resumed.counters == full.counters


def test_checkpoint_of_another_scene_is_ignored(scene, tmp_path, monkeypatch, capsys):
    ckpt = tmp_path / "run.checkpoint.nc"
    with monkeypatch.context() as m:
        _killing_method(m, after_calls=4)
        with pytest.raises(Killed):
            simulate_module.simulate(scene, checkpoint=ckpt, checkpoint_every=2)
    other = scene.replace({"flow.sigma": 0.75})
    fresh = simulate_module.simulate(other)
    result = simulate_module.simulate(other, checkpoint=ckpt, checkpoint_every=2)
    assert "ignoring checkpoint" in capsys.readouterr().err
    np.testing.assert_array_equal(result.strobe_positions, fresh.strobe_positions)
