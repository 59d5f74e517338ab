"""examples/python run on tiny data, as CI runs them."""
import re
import subprocess
import sys

from conftest import ROOT


def test_check_million_on_a_few_thousand_configurations(shard):
    for extra in ([], ["--db", str(shard), "--scene", "1", "--tier", "bullet"]):
        done = subprocess.run([sys.executable, str(ROOT / "examples/python/check_million.py"), "--n", "3000",
                               "--batch", "1,16,1024", "--threads", "2", *extra],
                              capture_output=True, text=True, check=True)
        rates = re.findall(r"batch +(\d+): +([\d,]+) checks/s", done.stdout)
        assert [b for b, _ in rates] == ["1", "16", "1024"], done.stdout
        assert all(int(r.replace(",", "")) > 0 for _, r in rates)
