"""examples/python run on tiny data, as CI runs them."""
import os
import re
import subprocess
import sys

from conftest import FMP_CLI, ROOT


def test_check_million_on_a_few_thousand_configurations(shard):
    for extra in ([], ["--db", str(shard), "--scene", "1", "--tier", "bullet"]):
        done = subprocess.run([sys.executable, str(ROOT / "examples/python/check_million.py"), "--n", "3000",
                               "--batch", "1,16,1024", "--threads", "2", *extra],
                              capture_output=True, text=True, check=True)
        rates = re.findall(r"batch +(\d+): +([\d,]+) checks/s", done.stdout)
        assert [b for b, _ in rates] == ["1", "16", "1024"], done.stdout
        assert all(int(r.replace(",", "")) > 0 for _, r in rates)


def test_evaluate_policy_beside_rrtc_and_the_shipped_model(tmp_path):
    done = subprocess.run([sys.executable, str(ROOT / "examples/python/evaluate_policy.py"),
                           "--suite", str(tmp_path / "suite.db"), "--results", str(tmp_path / "results.db"),
                           "--per-family", "1", "--n", "4"], capture_output=True, text=True, check=True,
                          env={**os.environ, "FMP_CLI": str(FMP_CLI)})
    rows = dict(re.findall(r"^ *(\S+): SR +[\d.]+ % \((\d+/\d+)\)", done.stdout, re.M))
    assert set(rows) == {"via-4", "rrtc", "fmp-4"}, done.stdout
    assert all(v.endswith("/6") for v in rows.values())
    report = (tmp_path / "report" / "report.md").read_text()
    assert "`via-4` = eval run" in report and "`fmp-4` = eval run" in report


def test_train_a_torch_policy_then_evaluate_it_beside_rrtc_and_the_shipped_model(tmp_path):
    env = {**os.environ, "FMP_CLI": str(FMP_CLI)}
    model = tmp_path / "bc.pt"
    done = subprocess.run([sys.executable, str(ROOT / "examples/python/train_policy.py"),
                           "--db", str(tmp_path / "dataset.db"), "--scenes", "3", "--steps", "40",
                           "--batch", "16", "--out", str(model)], capture_output=True, text=True,
                          check=True, env=env)
    first, last = map(float, re.search(r"first loss ([\d.]+), last ([\d.]+)", done.stdout).groups())
    assert last < first, done.stdout  # it learns
    assert model.exists()
    done = subprocess.run([sys.executable, str(ROOT / "examples/python/evaluate_policy.py"),
                           "--suite", str(tmp_path / "suite.db"), "--results", str(tmp_path / "results.db"),
                           "--per-family", "1", "--n", "4", "--torch-model", str(model)],
                          capture_output=True, text=True, check=True, env=env)
    rows = dict(re.findall(r"^ *(\S+): SR +[\d.]+ % \((\d+/\d+)\)", done.stdout, re.M))
    assert set(rows) == {"via-4", "bc-4", "rrtc", "fmp-4"}, done.stdout
    assert all(v.endswith("/6") for v in rows.values())
