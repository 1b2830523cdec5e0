"""The compiled kernels give the same bits whether a process compiled them itself or loaded
them from numba's disk cache: worker processes load what the first process cached, and a sweep
must give the same fronts serially and in parallel. One form of the grid pass once broke this
(the cached machine code differed in the last bits from what the compiling process ran), and
only a cold-cache run of the sweep tests showed it."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

SCRIPT = """
import json, sys
import numpy as np
from sbopt.io.problem_file import load_problem
from sbopt.problems.design_space import evaluate_designs, variables

out = {}
for name in ("thesis-test-span-placement", "thesis-366m-ebm"):
    p = load_problem(sys.argv[1] + "/problems/" + name + ".toml").problem
    rng = np.random.default_rng(5)
    designs = [{v.name: (float(rng.uniform(*v.bounds)) if v.kind == "real"
                         else int(rng.integers(v.bounds[0], v.bounds[1] + 1)))
                for v in variables(p)} for _ in range(4)]
    out[name] = [float(x).hex() for x in evaluate_designs(p, designs).objectives.ravel()]
print(json.dumps(out))
"""


def _run(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT)], env=env, cwd=ROOT,
                       capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_cached_kernels_give_the_bits_of_freshly_compiled_ones(tmp_path):
    """Point force (27 m) and coupled EBM (366 m), 4 random layouts each: the first process
    compiles into an empty cache, the second loads from it; every objective bit for bit."""
    cold = _run(tmp_path)
    assert any(tmp_path.rglob("*.nbi")), "the first process wrote no cache"
    warm = _run(tmp_path)
    assert warm == cold
