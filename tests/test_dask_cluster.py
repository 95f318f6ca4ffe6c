"""`montecarlo --scheduler` on a real cluster set up the way the README says: a `dask scheduler`
process, then `dask worker tcp://HOST:PORT --nthreads 1` processes, each started outside the
repository with nothing but what the environment has installed (no PYTHONPATH, another working
directory).  The campaign on it gives the same instances.csv, byte for byte, as on the default
LocalCluster; and so it does with a scheduler that cannot import the project at all (the
scheduler unpickles the task graph too: the tasks must not need the harness there).
Everything listens on 127.0.0.1 only; every process is stopped at the end."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DASK = Path(sys.executable).with_name("dask")  # the environment's own `dask` command
# the same scheduler, in a process where `import harness` fails: an environment without the project
SCHEDULER_WITHOUT_PROJECT = [sys.executable, "-c", "import sys; sys.modules['harness'] = None; "
                             "from distributed.cli.dask_scheduler import main; main()"]
CAMPAIGN = ["--n", "6", "--seed", "11", "--duration", "0.3", "--rate", "100", "--no-progress", "--json"]
START_S = 60  # a scheduler or a worker that is not up by then is a failure, not a hang


def _clean_env() -> dict:
    """The environment of a process started the documented way: the project only where installed."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}


class Cluster:
    """A `dask scheduler` and `dask worker` processes, as a user starts them, on 127.0.0.1."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.procs: list[subprocess.Popen] = []
        self.logs: list[Path] = []
        self.address = ""

    def _start(self, name: str, command: list, *args: str) -> subprocess.Popen:
        log = self.tmp / f"{name}.log"
        self.logs.append(log)
        p = subprocess.Popen([*command, *args], cwd=self.tmp, env=_clean_env(), stdout=subprocess.DEVNULL,
                             stderr=open(log, "w"), start_new_session=True)
        self.procs.append(p)
        return p

    def start(self, workers: int, scheduler: list = (str(DASK), "scheduler")) -> str:
        info = self.tmp / "scheduler.json"
        self._start("scheduler", list(scheduler), "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--scheduler-file", str(info))
        deadline = time.monotonic() + START_S
        while not (info.exists() and info.stat().st_size):
            self._alive_or_fail(deadline)
        self.address = json.loads(info.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:"), self.address
        for i in range(workers):
            self._start(f"worker{i}", [str(DASK), "worker"], self.address, "--nthreads", "1", "--host", "127.0.0.1",
                        "--no-dashboard", "--memory-limit", "0", "--name", f"w{i}",
                        "--local-directory", str(self.tmp / f"worker{i}"))
        # wait until every worker has registered (the scheduler file lists none: ask the scheduler)
        if workers:
            from distributed import Client

            with Client(self.address, timeout="30s") as c:
                c.wait_for_workers(workers, timeout=START_S)
        return self.address

    def _alive_or_fail(self, deadline: float) -> None:
        for p, log in zip(self.procs, self.logs):
            if p.poll() is not None:
                raise AssertionError(f"{log.name} ended ({p.returncode}): {log.read_text()[-3000:]}")
        assert time.monotonic() < deadline, "the dask scheduler did not start"
        time.sleep(0.1)

    def stop(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)

    def errors(self) -> str:
        return "\n".join(f"--- {log.name}\n{log.read_text()[-3000:]}" for log in self.logs)


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path)
    try:
        yield c
    finally:
        c.stop()


def harness(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    """The command as a user runs it from any directory: the installed harness."""
    return subprocess.run([sys.executable, "-m", "harness", *args], cwd=cwd, env=_clean_env(), capture_output=True,
                          text=True, timeout=240)


@pytest.fixture(scope="module", autouse=True)
def installed(tmp_path_factory) -> Path:
    """The harness a process started outside the repository imports: the project installed into this
    environment (build.py installs it, editable).  Not importable: the failure this file is about.
    Importable from another checkout (several checkouts sharing one .venv): this one cannot be tested."""
    p = subprocess.run([sys.executable, "-c", "import harness; print(harness.__file__)"], cwd=tmp_path_factory.mktemp("any"),
                       env=_clean_env(), capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, f"the project is not installed in {sys.prefix} (python3 build.py build installs it): {p.stderr}"
    where = Path(p.stdout.strip()).resolve().parent.parent
    if where != ROOT.resolve():
        pytest.skip(f"the harness installed in {sys.prefix} is {where}'s, not this checkout's ({ROOT}); "
                    "run the suite from that checkout, or install this one")
    return where


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> tuple[str, dict]:
    """The campaign on the default LocalCluster: instances.csv and the JSON."""
    out = tmp_path_factory.mktemp("local")
    p = harness(out, "montecarlo", *CAMPAIGN, "--workers", "2", "--out", str(out))
    assert p.returncode == 0, p.stderr[-3000:]
    return (out / "instances.csv").read_text(), json.loads(p.stdout)


def _remote(cluster: Cluster, tmp_path: Path, address: str) -> tuple[str, dict]:
    p = harness(tmp_path, "montecarlo", *CAMPAIGN, "--scheduler", address, "--out", str(tmp_path / "remote"))
    assert p.returncode == 0, p.stderr[-3000:] + cluster.errors()
    d = json.loads(p.stdout)
    assert d["ok"] is True and d["scheduler"] == address and d["n"] == 6
    return (tmp_path / "remote" / "instances.csv").read_text(), d


def test_campaign_on_a_cluster_started_as_documented_equals_the_local_cluster(cluster, tmp_path, local):
    assert DASK.exists(), f"{DASK}: the `dask` command of this environment"
    csv, d = _remote(cluster, tmp_path, cluster.start(workers=2))
    assert csv == local[0] and len(csv.splitlines()) == 7
    assert d["percentiles"] == local[1]["percentiles"]


def test_the_scheduler_needs_nothing_of_the_project(cluster, tmp_path, local):
    csv, d = _remote(cluster, tmp_path, cluster.start(workers=1, scheduler=SCHEDULER_WITHOUT_PROJECT))
    assert csv == local[0]


def test_a_scheduler_without_workers_is_said_not_waited_for(cluster, tmp_path):
    """Tasks on a scheduler no worker has joined wait for ever: the command says so instead."""
    address = cluster.start(workers=0)
    p = harness(tmp_path, "montecarlo", *CAMPAIGN, "--scheduler", address, "--connect-timeout", "2",
                "--out", str(tmp_path / "none"))
    assert p.returncode == 3, (p.returncode, p.stderr[-3000:])
    assert "Traceback" not in p.stderr
    d = json.loads(p.stdout)
    assert d["ok"] is False and "no worker" in d["error"] and f"dask worker {address}" in d["error"], d
