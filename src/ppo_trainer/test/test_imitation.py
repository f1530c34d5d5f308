"""Imitation from the privileged oracle (docs/imitation.md): the demonstration files the rollout
worker writes with `--expert=oracle` read back as whole episodes with the expert's labels; a
mixture share of 0 flies the student's mean and 1 the oracle's; cloning fits a small data set;
one DAgger iteration writes its student and its log row; the step budget cuts the flights and
ends the run; the recipe's YAML sets the options; bad input is refused by name."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path
from typing import List, Tuple

import numpy as np
import pytest
import torch

from ppo_trainer import dagger, demos, imitation
from ppo_trainer import evaluate as ev
from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.weights import load_policy, read_weight_file


@pytest.fixture(scope="module")
def student(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("w") / "lstm_fresh.uavw"
    subprocess.run([sys.executable, "-m", "ppo_trainer.export", "--variant", "lstm", "--init", "fresh",
                    "--seed", "3", "--out", str(path)], check=True, capture_output=True)
    return str(path)


def fly(student: str, out: Path, share: float, episodes: int = 2, layouts: str = "0,7",
        extra: List[str] = ()) -> subprocess.CompletedProcess:
    return subprocess.run([ev.find_worker(), f"--weights={student}", "--deterministic", f"--episodes={episodes}",
                           f"--layouts={layouts}", "--seed=41", "--num_envs=2", "--expert=oracle",
                           f"--expert_share={share}", f"--demo_out={out}", "--status_period_s=0", *extra],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def oracle_demos(student, tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("d") / "oracle.bin"
    res = fly(student, out, 1.0, extra=[f"--episodes_csv={out.with_suffix('.csv')}"])
    assert res.returncode == 0, res.stderr
    return str(out)


def test_oracle_demonstrations_are_whole_labelled_episodes(oracle_demos):
    d = demos.read_demos(oracle_demos)
    assert d.header["expert"] == "oracle" and d.header["expert_share"] == 1.0
    assert d.header["obs_dim"] == d.records["obs"].shape[1] and d.header["act_dim"] == 4
    eps = demos.episodes([d], d.header["obs_version"])
    rows = ev.read_episodes_csv(str(Path(oracle_demos).with_suffix(".csv")))
    assert len(eps) == 2 == len(rows)
    # Every step is there: one record per step the episode took, the oracle flew each.
    assert sorted(len(e.obs) for e in eps) == sorted(int(r["steps"]) for r in rows)
    r = d.records
    assert np.all(r["flags"] & demos.FLAG_EXPERT)
    np.testing.assert_array_equal(r["taken_u"], r["expert_u"])
    assert np.all(np.abs(r["expert_u"]) <= 1.0)
    # The oracle flies forward: its mean forward command is well above hover.
    assert r["expert_u"][:, 0].mean() > 0.3
    assert sorted((e.layout, e.movers > 0) for e in eps) == [(0, False), (7, True)]
    assert [e.goal for e in sorted(eps, key=lambda e: e.layout)] == [r["outcome"] == "success" for r in
                                                                      sorted(rows, key=lambda r: r["layout"])]


def test_share_zero_flies_the_students_mean_and_still_labels(student, tmp_path):
    out = tmp_path / "student.bin"
    res = fly(student, out, 0.0, episodes=1, layouts="0", extra=[f"--episodes_csv={out.with_suffix('.csv')}"])
    assert res.returncode == 0, res.stderr
    d = demos.read_demos(str(out))
    r = d.records
    assert not np.any(r["flags"] & demos.FLAG_EXPERT)
    # Each episode carries its contact onsets, as many as the worker counted.
    (ep,) = demos.episodes([d], d.header["obs_version"])
    (row,) = ev.read_episodes_csv(str(out.with_suffix(".csv")))
    assert ep.collided.shape == (len(ep.obs),) and int(ep.collided.sum()) == int(row["collisions"])
    # The fresh student hardly moves while the oracle asks for speed: the labels are not the flown actions.
    assert np.abs(r["taken_u"] - r["expert_u"]).max() > 0.3
    model, _ = load_policy(student)
    with torch.no_grad():
        mean = model(torch.from_numpy(r["obs"][None].copy()), torch.tensor([[True] + [False] * (len(r) - 1)]),
                     torch.arange(len(r))[None]).mean[0].numpy()
    np.testing.assert_allclose(r["taken_u"], mean, atol=1e-4)


def test_noise_perturbs_the_flown_oracle_actions_but_not_the_labels(student, tmp_path):
    out = tmp_path / "noisy.bin"
    res = fly(student, out, 1.0, episodes=1, layouts="0", extra=["--expert_noise=0.3"])
    assert res.returncode == 0, res.stderr
    r = demos.read_demos(str(out)).records
    assert np.all(r["flags"] & demos.FLAG_EXPERT) and np.all(np.abs(r["expert_u"]) <= 1.0)
    d = (r["taken_u"] - r["expert_u"])[:, 2]  # vz: its labels stay far inside the clip
    assert abs(d.mean()) < 0.05 and 0.25 < d.std() < 0.35


def test_cloning_fits_the_oracles_actions(oracle_demos, tmp_path):
    d = demos.read_demos(oracle_demos)
    eps = demos.episodes([d], d.header["obs_version"])
    torch.manual_seed(0)
    model = PolicyNet(PolicyConfig(variant="lstm"))
    before = imitation.evaluate_loss(model, eps, 8)
    res = imitation.clone(model, eps, imitation.CloneConfig(epochs=200, lr=1e-3, holdout_every=0),
                          str(tmp_path / "log.csv"))
    assert res["train_loss"] < 0.3 * before
    rows = list(csv.DictReader(open(tmp_path / "log.csv")))
    assert len(rows) == 200 and float(rows[-1]["train_loss"]) == pytest.approx(res["train_loss"], rel=1e-4)
    assert float(model.actor_logstd[0]) == imitation.CloneConfig.log_std


def test_clone_steps_replace_epochs_and_may_end_mid_pass(tmp_path):
    rng = np.random.default_rng(2)
    eps = [demos.Episode(source="x", layout=0, movers=0, obs=rng.uniform(0, 1, (3, 371)).astype(np.float32),
                         expert_u=rng.uniform(-1, 1, (3, 4)).astype(np.float32), expert_share=1.0, goal=False,
                         ended=True) for _ in range(4)]
    torch.manual_seed(0)
    model = PolicyNet(PolicyConfig(variant="mlp"))
    before = [q.detach().clone() for q in model.parameters()]
    log = tmp_path / "log.csv"
    imitation.clone(model, eps, imitation.CloneConfig(epochs=50, steps=6, lr=1e-3, episodes_per_batch=1,
                                                      holdout_every=0), str(log))
    rows = list(csv.DictReader(open(log)))
    # 4 batches a pass: one whole pass, then 2 steps of the next; the rate is set per pass.
    assert [r["epoch"] for r in rows] == ["1", "1.5"]
    assert [float(r["lr"]) for r in rows] == pytest.approx([1e-3, 1e-3 * (1 - 4 / 6)], rel=1e-2)
    assert any(not torch.equal(a, b) for a, b in zip(before, model.parameters()))


def _mlp_and_episode_data(steps: int) -> Tuple[PolicyNet, np.ndarray, np.ndarray]:
    """A seeded mlp, and random observations and labels of one episode of `steps` steps."""
    torch.manual_seed(1)
    model = PolicyNet(PolicyConfig(variant="mlp"))
    rng = np.random.default_rng(0)
    obs = rng.uniform(0, 1, (steps, 371)).astype(np.float32)
    labels = rng.uniform(-1, 1, (steps, 4)).astype(np.float32)
    return model, obs, labels


def _mean_action(model: PolicyNet, obs: np.ndarray) -> np.ndarray:
    """The model's deterministic action at each step of one episode, from a reset memory."""
    first = torch.zeros(1, len(obs), dtype=torch.bool)
    first[0, 0] = True
    with torch.no_grad():
        return model(torch.from_numpy(obs)[None], first, torch.arange(len(obs))[None]).mean[0].numpy()


def test_decision_weight_counts_the_steps_whose_label_departs_from_the_motion_in_either_loss():
    model, obs, labels = _mlp_and_episode_data(5)
    obs[:4, 360:363] = labels[:4, :3]  # the motion shows the label: weight 1
    obs[4, 360:363] = labels[4, :3] - 0.5  # a decision: weight 1 + k * 0.75
    ep = demos.Episode(source="x", layout=0, movers=0, obs=obs, expert_u=labels, expert_share=1.0, goal=False, ended=True)
    mean = _mean_action(model, obs)
    err = ((mean - labels) ** 2).sum(-1)
    w = np.array([1, 1, 1, 1, 1 + 4 * 0.75])
    with torch.no_grad():
        assert float(imitation.clone_loss(model, [ep])) == pytest.approx(err.mean(), rel=1e-5)
        assert float(imitation.clone_loss(model, [ep], 4.0)) == pytest.approx((err * w).sum() / w.sum(), rel=1e-5)
        ae = np.abs(mean - labels).sum(-1)
        assert float(imitation.clone_loss(model, [ep], 4.0, "absolute")) == pytest.approx((ae * w).sum() / w.sum(),
                                                                                          rel=1e-5)
        with pytest.raises(ValueError, match="unknown cloning loss 'huber'"):
            imitation.clone_loss(model, [ep], 0.0, "huber")


def test_contact_lead_marks_the_window_up_to_each_contact_onset():
    collided = np.zeros(12, bool)
    collided[[1, 8]] = True
    assert imitation.contact_lead(collided, 3).nonzero()[0].tolist() == [0, 1, 6, 7, 8]
    assert not imitation.contact_lead(np.zeros(5, bool), 3).any()


def test_contact_weight_counts_the_steps_that_led_into_a_contact():
    model, obs, labels = _mlp_and_episode_data(6)
    collided = np.array([False, False, False, True, False, False])
    ep = demos.Episode(source="x", layout=6, movers=2, obs=obs, expert_u=labels, expert_share=0.0, goal=False,
                       ended=True, collided=collided)
    unrecorded = demos.Episode(source="y", layout=6, movers=2, obs=obs, expert_u=labels, expert_share=0.0,
                               goal=False, ended=True)
    err = ((_mean_action(model, obs) - labels) ** 2).sum(-1)
    with torch.no_grad():
        w = np.array([1, 1, 4, 4, 1, 1])  # window 2: steps 2 and 3 weigh 1 + 3
        assert float(imitation.clone_loss(model, [ep], contact_weight=3.0, contact_window=2)) == \
            pytest.approx((err * w).sum() / w.sum(), rel=1e-5)
        # Off, or an episode without contact flags: the plain mean.
        assert float(imitation.clone_loss(model, [ep], contact_weight=0.0, contact_window=2)) == \
            pytest.approx(err.mean(), rel=1e-5)
        assert float(imitation.clone_loss(model, [unrecorded], contact_weight=3.0, contact_window=2)) == \
            pytest.approx(err.mean(), rel=1e-5)
    with pytest.raises(ValueError, match="contact weight and window >= 0"):
        imitation.clone(model, [ep], imitation.CloneConfig(contact_weight=-1.0, holdout_every=0))


def test_one_dagger_iteration_writes_its_student_and_log(student, tmp_path):
    run = tmp_path / "run"
    code = dagger.main(["--run", str(run), "--init", student, "--iterations", "1", "--episodes", "2",
                        "--layouts", "1", "--epochs", "2", "--workers", "2", "--envs", "1", "--threads", "1"])
    assert code == 0
    rows = list(csv.DictReader(open(run / "dagger.csv")))
    assert len(rows) == 1 and rows[0]["share"] == "1.0000" and int(rows[0]["episodes"]) == 2
    assert int(rows[0]["data_episodes"]) == 2 and rows[0]["success_movers"] == "nan"
    assert (run / "dagger.png").stat().st_size > 0
    assert read_weight_file(str(run / "policy_final.uavw")).header["policy_version"] == 1
    assert sorted(p.name for p in run.glob("demos_*")) == ["demos_0_0.bin", "demos_0_1.bin"]
    epochs = list(csv.DictReader(open(run / "imitation.csv")))
    assert [(e["iteration"], e["epoch"]) for e in epochs] == [("0", "1"), ("0", "2")]


def test_the_step_budget_cuts_the_flights_and_ends_the_run(student, tmp_path, capfd):
    run = tmp_path / "run"
    init_steps = int(read_weight_file(student).header["training_step"])
    code = dagger.main(["--run", str(run), "--init", student, "--iterations", "3", "--episodes", "2",
                        "--layouts", "1", "--epochs", "2,1", "--workers", "2", "--envs", "1", "--threads", "1",
                        "--step-budget", str(init_steps + 200)])
    assert code == 0
    rows = list(csv.DictReader(open(run / "dagger.csv")))
    # 100 steps per worker end both episodes early (the oracle needs ~200 for the corridor):
    # no flight completes, and nothing is left for a second iteration.
    assert len(rows) == 1 and int(rows[0]["data_steps"]) == 200 and int(rows[0]["episodes"]) == 0
    assert read_weight_file(str(run / "policy_final.uavw")).header["training_step"] == init_steps + 200
    assert "step budget spent" in capfd.readouterr().err


def test_the_recipe_config_sets_the_options_and_flags_win(tmp_path):
    recipe = Path(__file__).parent.parent / "config" / "dagger_recipe.yaml"
    p = dagger.build_parser()
    p.set_defaults(**dagger.read_config(str(recipe), p))
    args = p.parse_args(["--run", "r", "--epochs", "1"])
    assert args.shares == "1,0.5,0" and args.decision_weight == 10 and args.step_budget == 3_000_000
    assert args.epochs == "1" and args.episodes == 384 and args.loss == "absolute"
    # Each worker flies its episodes through the layout list once (episode j on layouts[j % n]):
    # 192 ids, none of the evaluation's unseen 100-199, two in three with movers (6-11, odd >= 200).
    ids = [i for part in args.layouts.split(",")
           for i in (range(int(part.split("-")[0]), int(part.split("-")[1]) + 1) if "-" in part else [int(part)])]
    assert len(ids) == len(set(ids)) == args.episodes // args.workers == 192
    assert not [i for i in ids if 100 <= i < 200]
    assert sum(6 <= i <= 11 or (i >= 200 and i % 2 == 1) for i in ids) == 126
    bad = tmp_path / "bad.yaml"
    bad.write_text("decision-wieght: 10\n")
    assert dagger.main(["--run", str(tmp_path / "r"), "--config", str(bad)]) == 2
    assert not (tmp_path / "r").exists()
    with pytest.raises(SystemExit) as exit_info:  # argparse's error: before anything is flown
        dagger.main(["--run", str(tmp_path / "r"), "--contact-weight", "-1"])
    assert exit_info.value.code == 2 and not (tmp_path / "r").exists()


def test_bad_input_is_refused_by_name(student, tmp_path):
    res = fly(student, tmp_path / "x.bin", 1.0, extra=["--deterministic=false"])
    assert res.returncode == 2 and "expert needs deterministic" in res.stderr
    res = subprocess.run([ev.find_worker(), f"--weights={student}", "--deterministic", "--demo_out=x.bin"],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "demo_out needs an expert" in res.stderr
    res = fly(student, tmp_path / "x.bin", 1.5)
    assert res.returncode == 2 and "expert_share" in res.stderr
    (tmp_path / "junk.bin").write_bytes(b"not a demo file")
    with pytest.raises(demos.DemoFileError, match="junk.bin"):
        demos.read_demos(str(tmp_path / "junk.bin"))
    code = imitation.main(["--demos", str(tmp_path / "junk.bin"), "--out", str(tmp_path / "o.uavw")])
    assert code == 2 and not (tmp_path / "o.uavw").exists()
