"""ppo_trainer.label_agreement on hand-built records: which steps count as near a contact, and
the shares of lateral disagreement in each group."""

import numpy as np

from ppo_trainer import label_agreement as la
from ppo_trainer.demos import FLAG_COLLIDED, FLAG_EXPERT, record_dtype


def _records(n: int, episode: int, movers: int = 2) -> np.ndarray:
    r = np.zeros(n, record_dtype(3, 4))
    r["episode_id"] = episode
    r["step"] = np.arange(n)
    r["movers"] = movers
    return r


def test_near_contact_stays_in_its_episode_and_window():
    a, b = _records(10, 1), _records(10, 2)
    b["flags"][2] = FLAG_COLLIDED  # 2 steps into episode 2: the window cannot reach episode 1
    a["flags"][9] = FLAG_COLLIDED
    r = np.concatenate([b, a])     # files need not be in step order
    near = la.near_contact(r, window=4)
    assert near[:10].tolist() == [True, True, True] + [False] * 7
    assert near[10:].tolist() == [False] * 6 + [True] * 4


def test_shares_count_only_student_steps_with_movers():
    ep = _records(40, 1)
    ep["expert_u"][:, 1] = 1.0
    ep["taken_u"][:, 1] = 0.8          # same side far from contacts
    ep["taken_u"][30:40, 1] = -0.6     # the other side in the 10 steps up to the onset
    ep["taken_u"][30:32, 1] = 0.05     # of which 2 about zero
    ep["flags"][39] = FLAG_COLLIDED
    oracle_flown = _records(5, 2)
    oracle_flown["flags"] = FLAG_EXPERT
    oracle_flown["taken_u"][:, 1] = -1.0
    oracle_flown["expert_u"][:, 1] = 1.0
    static = _records(5, 3, movers=0)
    static["expert_u"][:, 1] = 1.0
    other_file = _records(5, 1)  # the same episode id in another worker's file: not near
    other_file["expert_u"][:, 1] = 1.0
    other_file["taken_u"][:, 1] = 1.0
    rows = la.agreement([np.concatenate([ep, oracle_flown, static]), other_file], window=10)
    near, far = rows["near contact"], rows["far from contacts"]
    assert near["steps"] == 10 and far["steps"] == 35 and rows["all"]["steps"] == 45
    assert (near["opposite"], near["zero"], near["same"]) == (0.8, 0.2, 0.0)
    assert (far["opposite"], far["zero"], far["same"]) == (0.0, 0.0, 1.0)
    assert "| near contact | 10 | 1.00 | 0.80 / 0.20 / 0.00 |" in la.markdown(rows, 0.5)


def test_unreadable_file_is_one_message(tmp_path, capsys):
    bad = tmp_path / "junk.bin"
    bad.write_bytes(b"nope")
    assert la.main([str(bad)]) == 1
    assert "junk.bin" in capsys.readouterr().err
