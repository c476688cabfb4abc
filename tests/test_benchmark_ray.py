"""The benchmark on a Ray cluster (vgn benchmark --ray): a local cluster started here, a head
and two worker processes, gives the local run's rounds, attempts and summary, attempt for
attempt, also when a worker is killed during the run (its round is run again from its seed)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from vgn.benchmark import BenchmarkConfig, run_benchmark

# one Ray cluster at a time, in one worker (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("ray")


def records(path) -> list[dict]:
    out = []
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        rec.pop("timings_ms", None)
        rec.pop("scene_ms", None)
        out.append(rec)
    return out


def kill_one_running_round(deadline: float, killed: list[int]) -> None:
    """SIGKILL the first Ray worker seen running a round (its process title is
    ``ray::_ray_round``), once it has worked a second."""
    import psutil

    while time.time() < deadline and not killed:
        for p in psutil.process_iter(["pid", "cmdline"]):
            cmd = " ".join(p.info["cmdline"] or [])
            if cmd.startswith("ray::_ray_round"):
                time.sleep(1.0)
                try:
                    os.kill(p.info["pid"], signal.SIGKILL)
                    killed.append(p.info["pid"])
                except ProcessLookupError:
                    continue
                return
        time.sleep(0.1)


def test_the_benchmark_on_a_local_ray_cluster_equals_the_local_run_with_a_worker_killed(tmp_path, good_ckpt):
    ray = pytest.importorskip("ray")
    pytest.importorskip("psutil")

    def config(out: str, **extra) -> BenchmarkConfig:
        return BenchmarkConfig(
            out=str(tmp_path / out), checkpoint=str(good_ckpt), scene="pile", objects="blocks", rounds=4,
            seed=5, objects_per_round=3, threshold=0.5, progress=False, **extra,
        )  # fmt: skip

    local = run_benchmark(config("local"), print_table=False)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)  # the head and 2 workers
    killed: list[int] = []
    try:
        killer = threading.Thread(target=kill_one_running_round, args=(time.time() + 120, killed))
        killer.start()
        on_ray = run_benchmark(config("ray", ray="auto", workers=2), print_table=False)
        killer.join()
    finally:
        ray.shutdown()
    assert killed, "no worker was seen running a round"
    for name in ("attempts.jsonl", "rounds.jsonl"):
        assert records(tmp_path / "ray" / name) == records(tmp_path / "local" / name)
    for k in ("success_rate", "percent_cleared", "attempts", "outcomes", "round_ends"):
        assert on_ray[k] == local[k]
    assert local["attempts"] > 0
    for f in sorted((tmp_path / "local" / "attempts").glob("*.npz")):
        a, b = np.load(f), np.load(tmp_path / "ray" / "attempts" / f.name)
        assert all(np.array_equal(a[k], b[k]) for k in a.files)


# slow (pytest -m slow): its toy-sized twins in the default run are the gate's local run and
# resume (test_benchmark.py::test_gate_toy_run_reports_and_resumes), the rounds on Ray attempt
# for attempt as the local run's (the test above) and --ray ADDRESS on a cluster (the one below)
@pytest.mark.slow
def test_the_gate_runs_on_ray_and_resumes_without_it(
    tmp_path, vgn_data, reference_ckpt, good_ckpt, capsys, monkeypatch
):
    pytest.importorskip("ray")
    from conftest import load_bench

    gate = load_bench("gate", monkeypatch)
    argv = ["--checkpoint", str(good_ckpt), "--reference", str(reference_ckpt), "--seeds", "3", "--rounds", "2",
            "--workers", "2", "--only", "blocks", "--columns", "ours_new", "reference_orig", "--out", str(tmp_path)]  # fmt: skip
    assert gate.main([*argv, "--ray", "auto"]) == 0
    first = capsys.readouterr().out
    assert "(reused)" not in first
    # resumed on this machine alone: every cell is read back, the table the same
    assert gate.main(argv) == 0
    second = capsys.readouterr().out
    assert second.count("(reused)") == 2 and second.split("\n\n", 1)[1] == first.split("\n\n", 1)[1]
    # and a cell run locally afresh gives what the cluster gave
    local = tmp_path / "local"
    assert gate.main([*argv[:-1], str(local), "--columns", "ours_new"]) == 0
    for name in ("attempts.jsonl", "rounds.jsonl"):
        a = records(tmp_path / "ours_new_s3_blocks" / name)
        assert a == records(local / "ours_new_s3_blocks" / name) and a


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_cluster(temp_dir: str) -> None:
    """Stop the processes of the cluster whose temp dir is ``temp_dir`` (``ray stop`` would
    stop every Ray cluster of this machine, other runs' included)."""
    import psutil

    mine = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if any(temp_dir in a for a in p.info["cmdline"] or []):
                mine.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    for p in mine:
        with contextlib.suppress(psutil.NoSuchProcess):
            p.terminate()
    _, alive = psutil.wait_procs(mine, timeout=10)
    for p in alive:
        with contextlib.suppress(psutil.NoSuchProcess):
            p.kill()


def test_the_docs_multi_machine_commands_start_a_head_and_run_the_benchmark_on_it(tmp_path, good_ckpt):
    """docs/cli.md's commands as written (Ray 2.61 refuses `ray start --head` without a token):
    the token made on the head with `ray get-auth-token --generate`, the head started with
    `ray start --head`, and `vgn benchmark --ray ADDRESS` run on it from a "machine" (a home)
    that has the token only in RAY_AUTH_TOKEN; without it the command says what to do in one
    line; and `--ray auto` with RAY_ADDRESS set connects to the same cluster."""
    pytest.importorskip("ray")
    pytest.importorskip("psutil")
    bin_dir = Path(sys.executable).parent
    ray_cli = str(bin_dir / "ray")
    short = Path(tempfile.mkdtemp(prefix="vgnray-", dir="/tmp"))  # Ray's socket paths must stay short
    head_home, other_home = short / "head", short / "other"
    head_home.mkdir()
    other_home.mkdir()
    base = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    head_env = {**base, "HOME": str(head_home)}
    port = _free_port()
    address = f"127.0.0.1:{port}"
    start = [ray_cli, "start", "--head", "--port", str(port), "--num-cpus", "2", "--node-ip-address", "127.0.0.1",
             "--temp-dir", str(short / "t"), "--disable-usage-stats"]  # fmt: skip
    try:
        # without a token the head is refused, with the fix in the message
        refused = subprocess.run(start, env=head_env, capture_output=True, text=True, timeout=120)
        assert refused.returncode != 0 and "ray get-auth-token --generate" in refused.stdout + refused.stderr
        token = subprocess.run(
            [ray_cli, "get-auth-token", "--generate"], env=head_env, capture_output=True, text=True, timeout=60,
            check=True,
        ).stdout.strip()  # fmt: skip
        assert token and (head_home / ".ray" / "auth_token").read_text().strip() == token
        subprocess.run(start, env=head_env, capture_output=True, text=True, timeout=180, check=True)
        vgn = [sys.executable, "-m", "vgn.cli", "benchmark", "--checkpoint", str(good_ckpt), "--scene", "pile",
               "--objects", "blocks", "--seed", "5", "--objects-per-round", "3", "--threshold", "0.5",
               "--no-progress"]  # fmt: skip
        other_env = {**base, "HOME": str(other_home), "RAY_AUTH_TOKEN": token}
        no_token = {**base, "HOME": str(other_home)}
        r = subprocess.run([*vgn, "--rounds", "1", "--out", str(tmp_path / "x"), "--ray", address], env=no_token,
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
        last = r.stderr.strip().splitlines()[-1]  # (after Ray's own "Connecting to ..." log line)
        assert last.startswith(
            f"vgn benchmark: error: --ray {address}: the cluster wants its authentication token"
        )
        r = subprocess.run([*vgn, "--rounds", "1", "--out", str(tmp_path / "addr"), "--ray", address],
                           env=other_env, capture_output=True, text=True, timeout=600)  # fmt: skip
        assert r.returncode == 0, r.stderr[-3000:]
        s = json.loads((tmp_path / "addr" / "summary.json").read_text())
        assert s["rounds"] == 1 and s["attempts"] > 0 and s["config"]["ray"] == address
        r = subprocess.run([*vgn, "--rounds", "1", "--out", str(tmp_path / "auto"), "--ray", "auto"],
                           env={**other_env, "RAY_ADDRESS": address}, capture_output=True, text=True,
                           timeout=600)  # fmt: skip
        assert r.returncode == 0, r.stderr[-3000:]
        # the same seed's round, attempt for attempt, on the cluster RAY_ADDRESS names
        for name in ("attempts.jsonl", "rounds.jsonl"):
            assert records(tmp_path / "auto" / name) == records(tmp_path / "addr" / name)
    finally:
        _stop_cluster(str(short))
        shutil.rmtree(short, ignore_errors=True)
