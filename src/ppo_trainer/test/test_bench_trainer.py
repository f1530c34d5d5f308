"""bench_trainer's summary of a real run reads the trainer's own updates.csv, text columns and all
(`make bench` stopped on lost_by_producer "1:0 2:0" when that column was added)."""

import csv
import json

import bench_trainer
from ppo_trainer.train_log import UPDATE_COLUMNS


def test_real_run_summary_reads_an_updates_csv_with_text_columns(tmp_path, capsys):
    (tmp_path / "logs").mkdir()
    with open(tmp_path / "logs" / "updates.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=UPDATE_COLUMNS)
        w.writeheader()
        for k in range(4):
            w.writerow({"update": k + 1, "training_step": 2048 * (k + 1), "wall_s": 2.0 * (k + 1),
                        "max_log_prob_diff": 1e-6, "lost_by_producer": "1:0 2:0", "batch_s": 0.01,
                        "check_s": 0.1, "epochs_s": 1.5, "export_s": 0.05, "checkpoint_s": 0.03})
    bench_trainer.real_run(str(tmp_path))
    lines = [json.loads(x[len("BENCH "):]) for x in capsys.readouterr().out.splitlines() if x.startswith("BENCH ")]
    figures = {d["name"]: d["value"] for d in lines}
    assert figures["train.real_run.steps_per_s"] == 1024.0
    assert figures["train.real_run.wait_s"] == 1.66
