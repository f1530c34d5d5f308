"""Trainer YAMLs over a base file (config_file, TrainerConfig.from_yaml)."""
from __future__ import annotations

from pathlib import Path

import pytest

from ppo_trainer.config_file import load_config_file
from ppo_trainer.trainer import TrainerConfig


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_keys_replace_the_bases_and_nested_mappings_merge_key_by_key(tmp_path: Path) -> None:
    write(tmp_path / "common" / "root.yaml",
          "steps_per_update: 2048\nlog_std_init: [-1.0, -1.0, -1.0, -3.0]\n"
          "ppo: {epochs: 4, learning_rate: 0.0003}\ncurriculum: {goal_radius_m: [0.3]}\n")
    write(tmp_path / "common" / "mid.yaml", "base: root.yaml\nppo: {epochs: 8}\n")
    leaf = write(tmp_path / "leaf.yaml",
                 "base: common/mid.yaml\nlog_std_init: [-2.0, -2.0, -2.0, -2.0]\ncurriculum: {goal_radius_m: [3.0, 0.3]}\n")
    d = load_config_file(str(leaf))
    assert d == {"steps_per_update": 2048, "log_std_init": [-2.0, -2.0, -2.0, -2.0],
                 "ppo": {"epochs": 8, "learning_rate": 0.0003},  # the middle file's epochs, the root's rate
                 "curriculum": {"goal_radius_m": [3.0, 0.3]}}  # a list is replaced whole
    cfg = TrainerConfig.from_yaml(str(leaf))
    assert cfg.ppo.epochs == 8 and cfg.ppo.learning_rate == 0.0003 and cfg.steps_per_update == 2048


def test_a_file_without_base_reads_as_it_is(tmp_path: Path) -> None:
    f = write(tmp_path / "a.yaml", "seed: 3\n")
    assert load_config_file(str(f)) == {"seed": 3}
    assert load_config_file(str(write(tmp_path / "empty.yaml", ""))) == {}


def test_a_missing_base_names_the_file_that_named_it(tmp_path: Path) -> None:
    f = write(tmp_path / "a.yaml", "base: nowhere.yaml\n")
    with pytest.raises(FileNotFoundError, match=r"nowhere\.yaml \(the base named by .*a\.yaml\) does not exist"):
        load_config_file(str(f))


def test_a_base_cycle_is_refused(tmp_path: Path) -> None:
    write(tmp_path / "a.yaml", "base: b.yaml\n")
    b = write(tmp_path / "b.yaml", "base: a.yaml\n")
    with pytest.raises(ValueError, match="config base cycle: .*b.yaml -> .*a.yaml -> .*b.yaml"):
        load_config_file(str(b))


@pytest.mark.parametrize("text, why", [("- 1\n- 2\n", "expected a mapping of keys, got list"),
                                       ("base: [a.yaml]\n", "'base' must be a file path")])
def test_malformed_files_are_refused(tmp_path: Path, text: str, why: str) -> None:
    with pytest.raises(ValueError, match=why):
        load_config_file(str(write(tmp_path / "bad.yaml", text)))


def test_unknown_keys_in_a_file_over_a_base_are_still_refused(tmp_path: Path) -> None:
    write(tmp_path / "root.yaml", "seed: 1\n")
    f = write(tmp_path / "leaf.yaml", "base: root.yaml\nsteps_per_updat: 8192\n")
    with pytest.raises(ValueError, match="unknown trainer config keys: \\['steps_per_updat'\\]"):
        TrainerConfig.from_yaml(str(f))


def test_the_shipped_recipe_yamls_resolve_over_their_bases() -> None:
    # The shipped dual's PPO phase (dual_gate.md) is trainer_generated.yaml; trainer_movers_v4.yaml is the
    # fine-tune of the file shipped before it (results/dual_gate_av_s2.uavw).
    config = Path(__file__).resolve().parents[1] / "config"
    gen = TrainerConfig.from_yaml(str(config / "trainer_generated.yaml"))
    ft = TrainerConfig.from_yaml(str(config / "trainer_movers_v4.yaml"))
    assert (gen.obs_version, gen.steps_per_update, gen.ppo.seqs_per_minibatch) == (4, 8192, 16)
    assert (ft.obs_version, ft.steps_per_update, ft.ppo.seqs_per_minibatch) == (4, 8192, 16)
    assert (ft.total_steps, ft.ppo.learning_rate, ft.ppo.anneal_lr) == (1_000_000, 1e-4, True)
    for name in ("trainer.yaml", "trainer_movers.yaml"):
        assert TrainerConfig.from_yaml(str(config / name)).obs_version == 3
