"""Trainer rules without sockets: when an update starts, quota grants and top-ups (answering a
producer's status, or after a stall), the reward scale frozen during an update, refusing to
overwrite a run, and a bad config refused by main with one line."""

import os

import numpy as np
import torch
import pytest

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.trainer import Trainer, TrainerConfig
from ppo_trainer.trainer import main as trainer_main
from ppo_trainer.weights import read_weight_file


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def make_trainer(tmp_path, clock, **kw):
    cfg = TrainerConfig(variant="mlp", out_dir=str(tmp_path), steps_per_update=256, progress_bar=False,
                        resume=False, expected_producers=2, **kw)
    return Trainer(cfg, use_lcm=False, clock=clock)


def chunks_of(producer, n_chunks, version=0, episode=0, start_seq=0, lost=()):
    """n_chunks consecutive 32-step chunks of one episode, without those whose index is in lost."""
    return [(make_chunk(first_step=32 * i, producer_id=producer, episode_id=episode, sequence=start_seq + i,
                        version=version, lstm_dim=0, bootstrap=0.5), True) for i in range(n_chunks) if i not in lost]


def status(producer, steps, quota, version=0):
    return codec.Status(producer_id=producer, run_id=1, policy_version=version, quota=quota, steps=steps,
                        last_sequence=steps // 32 - 1)


def to_version_1(tr, clock):
    """One update with both producers in: version 1, quotas {1: 160, 2: 160}."""
    tr.feed(chunks_of(1, 5) + chunks_of(2, 4))
    tr.poll()
    clock.t += 0.6
    assert tr.poll() is not None and tr.quotas == {1: 160, 2: 160}


def test_update_waits_for_every_listed_quota_or_the_grace_period(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    assert tr.default_quota == 256 // 2 + 32
    tr.feed(chunks_of(1, 5) + chunks_of(2, 4))  # 160 + 128 steps: enough, quotas not listed yet
    assert tr.poll() is None  # grace starts
    clock.t += 0.6
    r = tr.poll()
    assert r is not None and r.policy_version == 1 and r.stats.steps == 288
    assert tr.quotas == {1: 160, 2: 160} and tr.default_quota == 160
    tr.feed(chunks_of(1, 5, version=1, episode=1, start_seq=5) + chunks_of(2, 4, version=1, episode=1, start_seq=4))
    assert tr.poll() is None  # producer 2 has 32 of its 160 steps to go: wait
    tr.feed([(make_chunk(first_step=128, producer_id=2, episode_id=1, sequence=8, version=1, lstm_dim=0,
                         bootstrap=0.5), True)])
    assert tr.poll() is not None  # every listed quota delivered: no grace needed


def test_stalled_batch_tops_up_the_quota_of_waiting_producers(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed(chunks_of(1, 5))  # producer 1 used its 160; producer 2 never came
    clock.t += 4.0
    assert tr.poll() is None and tr.quotas == {}
    clock.t += 2.0
    assert tr.poll() is None
    assert tr.quotas[1] == 160 + (256 - 160) + 32
    assert tr.announce.quotas == tr.quotas


def test_no_top_up_without_a_known_producer(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    clock.t += 60.0
    assert tr.poll() is None
    assert tr.quotas == {} and tr.default_quota == 160


def test_stale_chunks_are_not_trained_on(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.version = 2
    tr.feed(chunks_of(1, 10, version=1))
    assert tr.segments.fresh_steps(tr.version) == 0 and tr.poll() is None


def test_reward_scale_is_frozen_during_an_update(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed([(make_chunk(first_step=32 * i, n=32, sequence=i, lstm_dim=0, reward=float(i),
                         end_reason=codec.END_TIME_LIMIT if i == 8 else 0), True) for i in range(9)])
    std_before = tr.scaler.std
    r = tr.update()
    assert tr.scaler.std == std_before
    assert r.row["reward_std"] == pytest.approx(std_before)
    assert np.isfinite(r.stats.value_loss)


def test_refuses_to_overwrite_a_run_when_resume_is_off(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed(chunks_of(1, 9))
    tr.update()
    tr.close()
    with pytest.raises(ValueError, match="resume"):
        make_trainer(tmp_path, clock)


def test_waiting_producers_whose_chunks_were_lost_are_topped_up_by_what_is_missing(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)  # quotas 160 each (default)
    tr.feed(chunks_of(1, 5, lost=(2, 4)) + chunks_of(2, 5, lost=(4,)))  # 96 + 128: the last ones lost
    tr.on_status(status(1, 160, 160))
    assert tr.top_ups == 0  # producer 2 may still deliver the 32 missing
    tr.on_status(status(2, 160, 160))
    assert tr.top_ups == 1
    # 256 - 224 = 32 missing, split over the two waiting producers, plus the margin each.
    assert tr.quotas == {1: 160 + 16 + 32, 2: 160 + 16 + 32}
    assert tr.announce.quotas == tr.quotas and tr._last_announce == clock.t
    tr.feed([(make_chunk(first_step=160, producer_id=1, sequence=5, lstm_dim=0, bootstrap=0.5), True)])
    assert tr.poll() is None  # 256 in, but producer 1 may still deliver up to 208
    clock.t += 0.6  # the grace ends the wait
    r = tr.poll()
    assert r is not None and r.stats.steps == 256 and r.row["top_ups"] == 1


def test_a_status_holding_less_than_granted_repeats_the_announce_only(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed(chunks_of(1, 5, lost=(4,)))
    tr.on_status(status(1, 160, 160))  # producer 2 unknown: nothing outstanding, top up 1
    assert tr.top_ups == 1 and tr.quotas == {1: 160 + (256 - 128) + 32}
    clock.t += 0.2
    tr.on_status(status(1, 160, 160))  # the top-up announce was lost: the same wait again
    assert tr.top_ups == 1 and tr.quotas == {1: 320}
    assert tr._last_announce == clock.t


def test_a_status_of_another_version_changes_nothing(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    to_version_1(tr, clock)
    tr.on_status(status(1, 160, 160, version=0))
    assert tr.top_ups == 0 and tr.quotas == {1: 160, 2: 160} and tr.waiting == {}


def test_update_starts_at_once_when_every_listed_producer_delivered_or_waits(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    to_version_1(tr, clock)
    tr.feed(chunks_of(1, 5, version=1, episode=1, start_seq=5)
            + chunks_of(2, 5, version=1, episode=1, start_seq=4, lost=(2,)))  # 160 + 128
    assert tr.poll() is None  # producer 2 has not delivered its 160: it may still be stepping
    tr.on_status(status(2, 160, 160, version=1))
    assert tr.top_ups == 0  # 288 >= 256: nothing is missing
    r = tr.poll()
    assert r is not None and r.stats.steps == 288  # no grace period needed


def test_stall_tops_up_every_known_producer_even_if_none_reached_its_quota(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    to_version_1(tr, clock)
    # Producer 1's last chunks and every one of producer 2's were lost, and so were the statuses.
    tr.feed(chunks_of(1, 5, version=1, episode=1, start_seq=5, lost=(3, 4)))
    clock.t += 5.1
    assert tr.poll() is None
    assert tr.stall_top_ups == 1 and tr.top_ups == 0
    inc = (256 - 96) // 2 + 32
    assert tr.quotas == {1: 160 + inc, 2: 160 + inc} and tr.announce.quotas == tr.quotas


def test_when_a_top_up_brings_nothing_the_trainer_trains_on_what_it_has(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    tr.feed(chunks_of(1, 5, lost=(3, 4)) + chunks_of(2, 5, lost=(3, 4)))  # 2 x 96 = 192
    tr.on_status(status(1, 160, 160))
    tr.on_status(status(2, 160, 160))
    assert tr.top_ups == 1 and tr.quotas == {1: 224, 2: 224}
    tr.on_status(status(1, 224, 224))  # every step of the top-up lost again
    tr.on_status(status(2, 224, 224))
    assert tr.top_ups == 1
    r = tr.poll()
    assert r is not None and r.stats.steps == 192 and r.row["short_batches"] == 1
    assert tr.quotas == {1: 160, 2: 160}  # the next version starts afresh


def test_a_stall_top_up_that_brings_nothing_in_its_timeout_ends_in_a_short_batch(tmp_path):
    clock = Clock()
    tr = make_trainer(tmp_path, clock)
    to_version_1(tr, clock)
    tr.feed(chunks_of(1, 5, version=1, episode=1, start_seq=5, lost=(3, 4)))  # 96; no statuses
    clock.t += 5.1
    assert tr.poll() is None and tr.stall_top_ups == 1
    clock.t += 2.0
    tr.on_status(status(1, 160, 272, version=1))  # producer 1 used its top-up: producer 2 has not
    assert tr.poll() is None and tr.short_batches == 0
    clock.t += 3.2  # the top-up is stall_timeout_s old and brought nothing
    r = tr.poll()
    assert r is not None and r.stats.steps == 96 and r.row["short_batches"] == 1
    assert tr.stall_top_ups == 1


def test_annealed_learning_rate_falls_linearly_to_zero_at_total_steps(tmp_path):
    from ppo_trainer.ppo import PPOConfig
    clock = Clock()
    tr = make_trainer(tmp_path, clock, total_steps=1024, ppo=PPOConfig(anneal_lr=True, learning_rate=1e-3))
    rates = []
    for k in range(3):
        tr.feed([(make_chunk(first_step=32 * i, n=32, producer_id=1, episode_id=k, sequence=9 * k + i,
                             version=tr.version, lstm_dim=0, bootstrap=0.5), True) for i in range(9)])
        rates.append((tr.training_step, tr.update().row["learning_rate"]))
    for step, lr in rates:  # set from the steps trained before each update
        assert lr == pytest.approx(1e-3 * (1.0 - step / 1024))
    assert rates[0][1] == pytest.approx(1e-3) and rates[2][1] < rates[1][1] < rates[0][1]


def test_state_input_gain_scales_the_first_layer_weights_of_the_non_lidar_inputs_only(tmp_path):
    base = make_trainer(tmp_path / "a", Clock())
    gained = make_trainer(tmp_path / "b", Clock(), state_input_gain=10.0)
    w0, w1 = base.model.encoder[0].weight.detach(), gained.model.encoder[0].weight.detach()
    np.testing.assert_allclose(w1[:, :360].numpy(), w0[:, :360].numpy())  # same seed, same draws
    np.testing.assert_allclose(w1[:, 360:].numpy(), 10.0 * w0[:, 360:].numpy(), rtol=1e-6)
    with pytest.raises(ValueError, match="state_input_gain"):
        make_trainer(tmp_path / "c", Clock(), state_input_gain=0.0)


def test_snapshots_every_n_versions_outlive_the_last_kept_files(tmp_path):
    tr = make_trainer(tmp_path, Clock(), keep_weight_files=2, snapshot_every=3)
    for _ in range(7):
        tr.version += 1
        tr._export()
    kept = sorted(p.name for p in (tmp_path / "weights").glob("policy_0*.uavw"))
    assert kept == ["policy_000000.uavw", "policy_000003.uavw", "policy_000006.uavw", "policy_000007.uavw"]
    with pytest.raises(ValueError, match="snapshot_every"):
        make_trainer(tmp_path / "b", Clock(), snapshot_every=-1)


def test_init_weights_start_a_fresh_run_from_a_weight_file_and_a_foreign_model_is_refused(tmp_path):
    src = make_trainer(tmp_path / "src", Clock())
    path = src.weight_path(0)
    # log_std_init is an init choice, not part of the file: another one does not refuse the file.
    tuned = make_trainer(tmp_path / "tuned", Clock(), init_weights=path, log_std_init=(-1.0, -1.0, -1.0, -3.0))
    for (name, a), b in zip(src.model.state_dict().items(), tuned.model.state_dict().values()):
        assert torch.equal(a, b), name
    assert tuned.version == 0 and tuned.training_step == 0  # a fresh run, not a resume
    with pytest.raises(ValueError, match="differs"):
        Trainer(TrainerConfig(variant="lstm", out_dir=str(tmp_path / "c"), progress_bar=False, resume=False,
                              init_weights=path), use_lcm=False, clock=Clock())
    # A file of the older lidar encoding is named, with the config key that fine-tunes it.
    with pytest.raises(ValueError, match="observation version 4, the trainer's obs_version is 3"):
        make_trainer(tmp_path / "d", Clock(), init_weights=path, obs_version=3)
    older = make_trainer(tmp_path / "older", Clock(), obs_version=3)
    assert read_weight_file(older.weight_path(0)).header["obs_version"] == 3


def test_shipped_configs_load_and_each_fine_tune_reads_its_phase_one_encoding():
    config_dir = os.path.join(os.path.dirname(__file__), "..", "config")
    configs = {name: TrainerConfig.from_yaml(os.path.join(config_dir, f"{name}.yaml"))
               for name in ("trainer", "trainer_movers", "trainer_generated")}
    # trainer_movers.yaml fine-tunes trainer.yaml's files: init_weights of another version is refused.
    assert configs["trainer_movers"].obs_version == configs["trainer"].obs_version == 3
    assert configs["trainer_generated"].obs_version == 4
    assert configs["trainer_generated"].steps_per_update == 8192


def test_main_refuses_a_bad_config_with_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("variant: mlp\nfusion: gate\n")  # fusion is the dual's only
    run = tmp_path / "run"
    assert trainer_main(["--config", str(bad), "--out", str(run), "--no-resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ppo_trainer: ") and "fusion" in err[0]
    assert not run.exists()
    with pytest.raises(SystemExit) as exit_info:  # argparse: the variant is one of four
        trainer_main(["--variant", "lstn", "--out", str(run)])
    assert exit_info.value.code == 2
