"""The PPO update: loss terms on a hand-made batch, and the log-prob check on chunks that a
streaming producer made (stored LSTM state + Transformer context reproduce its numbers)."""

import copy
import math
from typing import Tuple

import numpy as np
import pytest
import torch

from ppo_trainer.export import randomise_for_parity
from ppo_trainer.model import PolicyConfig, PolicyNet, all_configs
from ppo_trainer.ppo import PPOConfig, PPOUpdater, build_batch, context_length, ppo_loss
from ppo_trainer.segments import SegmentBuilder
from stream_producer import StreamProducer, ToyCorridorConfig

torch.set_num_threads(1)
# Long episodes (no walls within reach, far goal) so that chunks start well past 2W.
LONG = ToyCorridorConfig(half_width_m=1000.0, back_wall_m=-1000.0, goal_distance_m=1000.0, t_max=600)
# Steps per env of each policy version; only the last version is fresh. One swap at step 150,
# or three (at 140, 250 and 320: the last one's context spans two older versions).
ONE_SWAP = (150, 180)
THREE_SWAPS = (140, 110, 70, 100)


def hand_batch():
    old = torch.zeros(1, 5)
    new = torch.tensor([[math.log(1.5), math.log(0.5), 0.0, math.log(1.1), 30.0]], requires_grad=True)
    adv = torch.tensor([[1.0, -1.0, 1.0, -1.0, 100.0]])
    value = torch.tensor([[1.0, 2.0, 3.0, 4.0, 50.0]])
    returns = torch.ones(1, 5)
    log_std = torch.tensor([0.0, 0.0, math.log(2.0), -1.0])
    mask = torch.tensor([[True, True, True, True, False]])  # the last step is padding
    return new, old, adv, value, returns, log_std, mask


def test_clipped_surrogate_value_and_entropy_terms_on_a_hand_made_batch():
    new, old, adv, value, returns, log_std, mask = hand_batch()
    cfg = PPOConfig(norm_adv=False, clip_coef=0.2, vf_coef=0.5, ent_coef=0.01)
    t = ppo_loss(new, old, adv, value, value.detach(), returns, log_std, mask, cfg)
    # per step max(-A r, -A clip(r, .8, 1.2)): -1.2, 0.8, -1.0, 1.1
    assert float(t.policy_loss) == pytest.approx(-0.075, abs=1e-6)
    assert float(t.clipfrac) == pytest.approx(0.5)
    kl = np.mean([0.5 - math.log(1.5), -0.5 - math.log(0.5), 0.0, 0.1 - math.log(1.1)])
    assert float(t.approx_kl) == pytest.approx(kl, rel=1e-5)
    assert float(t.value_loss) == pytest.approx(0.5 * (0 + 1 + 4 + 9) / 4)
    ent = 4 * (0.5 + 0.5 * math.log(2 * math.pi)) + math.log(2.0) - 1.0
    assert float(t.entropy) == pytest.approx(ent, rel=1e-6)
    assert float(t.loss) == pytest.approx(-0.075 + 0.5 * 1.75 - 0.01 * ent, rel=1e-6)
    t.loss.backward()
    # clipped steps pass no gradient to the log-prob; the others get -A r / n; padding none
    np.testing.assert_allclose(new.grad[0].numpy(), [0.0, 0.0, -0.25, 0.275, 0.0], atol=1e-7)


def test_advantages_are_normalised_over_the_masked_steps_only():
    new, old, adv, value, returns, log_std, mask = hand_batch()
    new = torch.zeros(1, 5, requires_grad=True)
    t = ppo_loss(new, old, adv, value, value, returns, log_std, mask, PPOConfig(norm_adv=True))
    # ratio 1 everywhere: policy loss = -mean(normalised A) = 0 over the 4 real steps
    assert float(t.policy_loss) == pytest.approx(0.0, abs=1e-6)
    t.policy_loss.backward()
    a = np.array([1.0, -1.0, 1.0, -1.0])
    np.testing.assert_allclose(new.grad[0, :4].numpy(), -(a - a.mean()) / a.std() / 4, rtol=1e-5)


def parity_model(c: PolicyConfig, seed: int) -> PolicyNet:
    torch.manual_seed(seed)
    m = PolicyNet(c)
    randomise_for_parity(m, seed)  # every parameter and both log-std clamps matter
    return m


def produce_across_a_swap(c: PolicyConfig, reset_memory: bool, steps: Tuple[int, ...] = ONE_SWAP):
    """Two streams of one long episode each: version v flies steps[v] steps per stream, the
    next version takes over mid-episode; only the last version is fresh. Returns that version's
    model, its segments and every chunk."""
    chunks = []
    prod = StreamProducer(parity_model(c, 0), 0, 7, 3, chunks.append, n_envs=2, seed=4,
                          env_config=LONG, reset_memory_on_swap=reset_memory)
    prod.run(2 * steps[0])
    for v, n in enumerate(steps[1:], start=1):
        model = parity_model(c, v)
        prod.set_policy(copy.deepcopy(model), v)
        prod.run(2 * n)
    last = len(steps) - 1
    sb = SegmentBuilder(c.obs_dim, context_length(model))
    for ch in chunks:
        sb.add(ch, ch.policy_version == last)
    return model, sb.take(last), chunks


@pytest.mark.parametrize("c", all_configs(), ids=lambda c: f"{c.variant}-{c.fusion}")
@pytest.mark.parametrize("reset_memory,steps", [(False, ONE_SWAP), (True, ONE_SWAP), (False, THREE_SWAPS)],
                         ids=["context_rebuilt", "memory_reset", "context_rebuilt_swaps_to_320"])
def test_trainer_log_probs_of_chunks_match_the_streaming_producer(c, reset_memory, steps):
    m1, segments, chunks = produce_across_a_swap(c, reset_memory, steps)
    last = len(steps) - 1
    swap_step = sum(steps[:-1])
    fresh = [ch for ch in chunks if ch.policy_version == last]
    assert min(ch.first_step for ch in fresh) == swap_step  # every fresh chunk starts mid-episode
    assert {ch.memory_start for ch in fresh} == {swap_step if reset_memory else 0}
    batch = build_batch(segments, m1, None, PPOConfig())
    assert int(batch.valid.sum()) == sum(ch.n for ch in fresh)
    if not reset_memory:  # pe rows of absolute episode steps, past 300 after three swaps
        assert int(batch.steps[batch.valid].min()) == swap_step
    max_lp, max_v, gate, _ = PPOUpdater(m1, PPOConfig()).check(batch, version=last)
    assert max_lp < 1e-4 and max_v < 1e-4
    assert math.isnan(gate) == (not m1.config.has_gate)


@pytest.mark.parametrize("variant", ["transformer", "dual"])
def test_check_catches_a_producer_that_reset_its_memory_without_saying_so(variant):
    """The check is sensitive to the attention memory: chunks of a producer that restarted its
    memory at the swaps, relabelled as continuing it (memory_start 0), fail it. (Their stored
    LSTM state is the reset one, so an LSTM alone replays them exactly either way.)"""
    m1, _, chunks = produce_across_a_swap(PolicyConfig(variant=variant), True, THREE_SWAPS)
    sb = SegmentBuilder(m1.config.obs_dim, context_length(m1))
    for ch in chunks:
        ch.memory_start = 0
        sb.add(ch, ch.policy_version == 3)
    batch = build_batch(sb.take(3), m1, None, PPOConfig())
    max_lp, _, _, _ = PPOUpdater(m1, PPOConfig()).check(batch, version=3)
    assert max_lp > 1e-2


def test_check_reports_a_producer_log_prob_that_disagrees():
    m1, segments, _ = produce_across_a_swap(PolicyConfig(variant="dual"), False)
    segments[0].chunks[1].log_prob[5] += 0.5
    batch = build_batch(segments, m1, None, PPOConfig())
    max_lp, _, _, _ = PPOUpdater(m1, PPOConfig()).check(batch, version=1)
    assert max_lp == pytest.approx(0.5, abs=1e-3)


def test_update_with_zero_learning_rate_keeps_ratio_one_and_normal_rate_moves_the_policy():
    m1, segments, _ = produce_across_a_swap(PolicyConfig(variant="dual"), False)
    batch = build_batch(segments, m1, None, PPOConfig())
    frozen = copy.deepcopy(m1)
    st = PPOUpdater(frozen, PPOConfig(learning_rate=0.0)).update(batch, version=1)
    assert st.clipfrac == 0.0 and st.approx_kl < 1e-8 and st.max_log_prob_diff < 1e-4
    assert st.minibatches == 4 * math.ceil(batch.n_sequences / 4)
    st = PPOUpdater(m1, PPOConfig()).update(batch, version=1)
    assert st.approx_kl > 1e-6
    after = PPOUpdater(m1, PPOConfig()).check(batch, version=1)[0]
    assert after > 1e-3  # the policy moved


def test_a_critic_only_update_moves_the_value_head_alone():
    m1, segments, _ = produce_across_a_swap(PolicyConfig(variant="dual"), False)
    batch = build_batch(segments, m1, None, PPOConfig())
    before = {n: p.detach().clone() for n, p in m1.named_parameters()}
    PPOUpdater(m1, PPOConfig()).update(batch, version=1, critic_only=True)
    moved = {n for n, p in m1.named_parameters() if not torch.equal(p, before[n])}
    assert moved == {"critic.weight", "critic.bias"}
    assert PPOUpdater(m1, PPOConfig()).check(batch, version=1)[0] < 1e-4  # the policy as it was
    with pytest.raises(ValueError, match="critic_warmup_updates must be >= 0"):
        PPOConfig(critic_warmup_updates=-1)


@pytest.mark.parametrize("variant", ["lstm", "transformer", "dual"])
def test_packed_rows_of_several_episodes_reproduce_the_producer(variant):
    c = PolicyConfig(variant=variant)
    chunks = []
    prod = StreamProducer(parity_model(c, 0), 0, 7, 3, chunks.append, n_envs=2, seed=5,
                          env_config=ToyCorridorConfig(t_max=60))
    prod.run(2 * 100)
    m1 = parity_model(c, 1)
    prod.set_policy(copy.deepcopy(m1), 1)
    prod.run(2 * 300)
    sb = SegmentBuilder(c.obs_dim, context_length(m1))
    for ch in chunks:
        sb.add(ch, ch.policy_version == 1)
    segments = sb.take(1)
    packed = build_batch(segments, m1, None, PPOConfig(pack_sequences=True))
    loose = build_batch(segments, m1, None, PPOConfig(pack_sequences=False))
    assert int(packed.valid.sum()) == int(loose.valid.sum()) == sum(ch.n for ch in chunks if ch.policy_version == 1)
    assert packed.n_sequences < loose.n_sequences
    assert bool(packed.starts[:, 1:].any())  # episodes begin inside rows
    assert sorted(packed.advantages[packed.train].tolist()) == pytest.approx(
        sorted(loose.advantages[loose.train].tolist()))
    max_lp, max_v, _, _ = PPOUpdater(m1, PPOConfig()).check(packed, version=1)
    assert max_lp < 1e-4 and max_v < 1e-4
