"""`--scheduler` at something that is not a Dask scheduler is one line at once saying what
answered (exit 2), and a scheduler that dies mid-sweep keeps every finished solve (exit 6).
With a real HTTP listener and real `dask scheduler` / `dask worker` processes on 127.0.0.1."""

import http.server
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pandas as pd
import pytest
from scheduler_file import scheduler_address

pytest.importorskip("distributed")

from stewart_opt.cli import main  # noqa: E402
from stewart_opt.study.errors import ConfigError  # noqa: E402
from stewart_opt.study.execution import scheduler_probe  # noqa: E402

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

SWEEP = "name: on_a_cluster\nbase: {costs: [condition_number], random_starts: {count: 60, seed: 1}}\n"
SWEEP += "grid: {variables.zp.upper: [2.0, 3.0]}\n"


def _cli(*arguments, timeout=120):
    command = [sys.executable, "-m", "stewart_opt.cli", *arguments]
    began = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    return done.returncode, done.stderr, time.monotonic() - began


@pytest.fixture
def http_listener():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


def test_an_http_server_as_scheduler_is_named_in_one_line_at_once(tmp_path, http_listener):
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    out = tmp_path / "out"
    # it hung for more than 330 s: 60 s is far more than the probe needs
    code, err, _ = _cli("sweep", str(tmp_path / "sweep.yaml"), "--out", str(out), "--scheduler", http_listener)
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "an HTTP server answered ('HTTP/1.0 200 OK')" in err and http_listener in err
    assert not out.exists()


class _Listener:
    """A TCP listener on 127.0.0.1 that sends `banner` (bytes, or None: nothing) to each client."""

    def __init__(self, banner):
        self.socket = socket.create_server(("127.0.0.1", 0))
        self.banner, self.clients = banner, []
        threading.Thread(target=self._serve, daemon=True).start()
        self.address = f"tcp://127.0.0.1:{self.socket.getsockname()[1]}"

    def _serve(self):
        while True:
            try:
                client, _ = self.socket.accept()
            except OSError:
                return
            self.clients.append(client)
            if self.banner:
                client.sendall(self.banner)

    def close(self):
        self.socket.close()
        for client in self.clients:
            client.close()


@pytest.mark.parametrize(
    "banner, said",
    [
        (b"SSH-2.0-OpenSSH_9.2\r\n", "another protocol; it sent 'SSH-2.0-OpenSSH_9.2'"),
        # eight bytes that read as a frame of exabytes (the MemoryError of 3.07 EiB)
        (b"\xff" * 7 + b"\x30garbage", "another protocol"),
        (None, "sent no Dask handshake within 0.5 s"),
    ],
    ids=["banner", "huge frame length", "silent"],
)
def test_other_listeners_are_named_without_a_hang(monkeypatch, tmp_path, capsys, banner, said):
    monkeypatch.setattr(scheduler_probe, "HANDSHAKE_S", 0.5)
    listener = _Listener(banner)
    try:
        began = time.monotonic()
        with pytest.raises(ConfigError, match="no Dask scheduler at") as error:
            scheduler_probe.probe_scheduler(listener.address)
        assert said in str(error.value) and time.monotonic() - began < 3
        (tmp_path / "sweep.yaml").write_text(SWEEP)
        assert (
            main(["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "o"), "--scheduler", listener.address])
            == 2
        )
        assert said in capsys.readouterr().err
    finally:
        listener.close()


def test_a_refused_port_is_said_at_once():
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
    began = time.monotonic()  # the port is free now: nothing listens on it
    with pytest.raises(ConfigError, match="connection refused"):
        scheduler_probe.probe_scheduler(f"tcp://127.0.0.1:{port}")
    assert time.monotonic() - began < 1  # it waited 20 s for Dask's retries


def _dask(*arguments):
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *arguments], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


def _lines(path):
    return len(path.read_text().splitlines()) if path.exists() else 0


@pytest.mark.slow
def test_a_scheduler_lost_mid_sweep_keeps_the_solves_and_exits_6(tmp_path):
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = _dask(
        "scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", str(scheduler_file), "--no-dashboard"
    )
    processes = [scheduler]
    try:
        address = scheduler_address(scheduler_file)
        processes.append(
            _dask(
                "worker",
                "--nthreads",
                "1",
                "--scheduler-file",
                str(scheduler_file),
                "--no-dashboard",
                "--host",
                "127.0.0.1",
            )
        )
        (tmp_path / "sweep.yaml").write_text(SWEEP)
        out = tmp_path / "out"
        command = [
            sys.executable,
            "-m",
            "stewart_opt.cli",
            "sweep",
            str(tmp_path / "sweep.yaml"),
            "--out",
            str(out),
            "--scheduler",
            address,
            "--quiet",
        ]
        sweep = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while _lines(out / "solves.jsonl") < 5 and time.monotonic() < deadline and sweep.poll() is None:
            time.sleep(0.02)
        os.kill(scheduler.pid, signal.SIGKILL)
        killed = time.monotonic()
        _, err = sweep.communicate(timeout=120)
        stopped = time.monotonic() - killed
    finally:
        for process in processes:
            process.kill()
            process.wait()
    finished = _lines(out / "solves.jsonl")
    assert 5 <= finished < 120, "the kill came too late to test anything"
    assert sweep.returncode == 6, err  # was 70 (or 4) with Dask's tracebacks
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "was lost after" in err and str(out / "solves.jsonl") in err
    assert stopped < 30
    # the tables hold exactly the finished solves, and a local --resume completes the rest
    assert len(pd.read_parquet(out / "solves.parquet")) == finished
    code, err, _ = _cli("sweep", str(tmp_path / "sweep.yaml"), "--out", str(out), "--resume", "--quiet")
    assert code in (0, 1), err
    assert len(pd.read_parquet(out / "solves.parquet")) == 120 and _lines(out / "solves.jsonl") == 120
