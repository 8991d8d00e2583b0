"""`--scheduler tls://HOST:PORT` with the client security from Dask's configuration: a sweep on a
real `dask scheduler` and `dask worker` started with self-signed certificates on 127.0.0.1, and
one line (exit 2) for a tcp:// client at that scheduler, for a tls:// client without
certificates, with certificates of another CA, or at a listener that does not speak TLS."""

import contextlib
import datetime
import ipaddress
import json
import os
import subprocess
import sys
import time

import pytest
from scheduler_file import scheduler_address

distributed = pytest.importorskip("distributed")
x509 = pytest.importorskip("cryptography.x509")

import dask  # noqa: E402
from cryptography.hazmat.primitives import hashes, serialization  # noqa: E402
from cryptography.hazmat.primitives.asymmetric import ec  # noqa: E402
from cryptography.x509.oid import NameOID  # noqa: E402
from test_scheduler_errors import _dask, _lines, _Listener  # noqa: E402

from stewart_opt.cli import main  # noqa: E402
from stewart_opt.study.execution import scheduler_probe  # noqa: E402

#: processes and a cluster: left out of the quick loop
pytestmark = pytest.mark.slow

SWEEP = "name: over_tls\nbase: {costs: [determinant], random_starts: {count: 3, seed: 4}}\n"
SWEEP += "grid: {variables.a2.lower: [0.0, 0.5]}\n"
TLS = "distributed.comm.tls"


def _name(common_name):
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _issue(subject, key, issuer, issuer_key, ca):
    now = datetime.datetime.now(datetime.timezone.utc)
    builder = (
        x509.CertificateBuilder()
        .subject_name(_name(subject))
        .issuer_name(_name(issuer))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=1))
        .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True)
    )
    if not ca:
        address = x509.IPAddress(ipaddress.ip_address("127.0.0.1"))
        builder = builder.add_extension(x509.SubjectAlternativeName([address]), critical=False)
    return builder.sign(issuer_key, hashes.SHA256())


def _authority(folder, label):
    """A self-signed CA and one certificate it signs (for scheduler, worker and client alike):
    {"ca": path, "cert": path, "key": path} of PEM files in `folder`."""
    ca_key, key = ec.generate_private_key(ec.SECP256R1()), ec.generate_private_key(ec.SECP256R1())
    ca = _issue(f"{label} CA", ca_key, f"{label} CA", ca_key, ca=True)
    cert = _issue(f"{label} node", key, f"{label} CA", ca_key, ca=False)
    files = {"ca": folder / f"{label}_ca.pem", "cert": folder / f"{label}_cert.pem", "key": folder / f"{label}_key.pem"}
    files["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    files["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    files["key"].write_bytes(
        key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    )
    return files


def _tls_arguments(files):
    return ["--tls-ca-file", str(files["ca"]), "--tls-cert", str(files["cert"]), "--tls-key", str(files["key"])]


def _settings(files):
    """Dask's configuration of a client with these certificates."""
    return {
        f"{TLS}.ca-file": str(files["ca"]),
        f"{TLS}.client.cert": str(files["cert"]),
        f"{TLS}.client.key": str(files["key"]),
    }


@contextlib.contextmanager
def _started_cluster(folder, files):
    """(tls:// address, scheduler process, a client) of a scheduler and one single-thread worker
    that speak TLS only, with the certificate `files`."""
    scheduler_file = folder / "scheduler.json"
    common = [*_tls_arguments(files), "--no-dashboard"]
    processes = [
        _dask("scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port", "0", *common,
              "--scheduler-file", str(scheduler_file))
    ]  # fmt: skip
    try:
        address = scheduler_address(scheduler_file)
        processes.append(_dask("worker", address, "--nthreads", "1", "--host", "127.0.0.1", *common))
        security = distributed.Security(
            tls_ca_file=str(files["ca"]), tls_client_cert=str(files["cert"]), tls_client_key=str(files["key"])
        )
        with distributed.Client(address, security=security, timeout=60, set_as_default=False) as client:
            client.wait_for_workers(1, timeout=60)
            yield address, processes[0], client
    finally:
        for process in processes:
            process.kill()
            process.wait()


@pytest.fixture(scope="module")
def certificates(tmp_path_factory):
    """The cluster's certificate files and another CA's."""
    folder = tmp_path_factory.mktemp("certificates")
    return _authority(folder, "cluster"), _authority(folder, "foreign")


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory, certificates):
    """(tls:// address, the cluster's certificate files, another CA's, a client)."""
    ours, theirs = certificates
    with _started_cluster(tmp_path_factory.mktemp("tls"), ours) as (address, _, client):
        yield address, ours, theirs, client


def _environment(files):
    """This process's environment with Dask's client TLS settings for `files`."""
    environment = dict(os.environ)
    environment.update(
        DASK_DISTRIBUTED__COMM__TLS__CA_FILE=str(files["ca"]),
        DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT=str(files["cert"]),
        DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY=str(files["key"]),
    )
    return environment


def _sweep_command(tmp_path, address, sweep=SWEEP):
    (tmp_path / "sweep.yaml").write_text(sweep)
    command = [sys.executable, "-m", "stewart_opt.cli", "sweep", str(tmp_path / "sweep.yaml")]
    return [*command, "--out", str(tmp_path / "out"), "--scheduler", address, "--quiet"]


def test_a_sweep_runs_on_a_tls_cluster_with_the_certificates_from_the_environment(tls_cluster, tmp_path):
    address, ours, _, client = tls_cluster
    assert address.startswith("tls://127.0.0.1:")
    command = _sweep_command(tmp_path, address)
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, env=_environment(ours))
    assert done.returncode == 0, done.stderr
    solves = [json.loads(line) for line in (tmp_path / "out" / "solves.jsonl").read_text().splitlines()]
    assert len(solves) == 6 and all(s["success"] for s in solves)  # 2 grid points x 3 starts
    # the solves ran as tasks on this scheduler (batches of map_tasks' worker function)
    prefixes = client.run_on_scheduler(lambda dask_scheduler: sorted(dask_scheduler.task_prefixes))
    assert "dask_batch" in prefixes  # (Dask drops the leading underscore of _dask_batch)


def _refused(tmp_path, capsys, address):
    """The one stderr line of a sweep refused (exit 2) at `address`, nothing written."""
    tmp_path.mkdir(exist_ok=True)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / "sweep.yaml"), "--out", str(out), "--scheduler", address, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0] and address in err[0], err
    assert not out.exists()
    return err[0]


def test_a_tcp_client_at_the_tls_scheduler_is_told_it_speaks_tls(tls_cluster, tmp_path, capsys, monkeypatch):
    address = tls_cluster[0].replace("tls://", "tcp://")
    monkeypatch.setattr(scheduler_probe, "HANDSHAKE_S", 0.5)
    began = time.monotonic()
    line = _refused(tmp_path, capsys, address)
    assert "the listener speaks TLS: a TLS scheduler is tls://HOST:PORT" in line
    assert time.monotonic() - began < 10


def test_a_tls_client_without_certificates_says_which_settings(tls_cluster, tmp_path, capsys):
    with dask.config.set({f"{TLS}.ca-file": None, f"{TLS}.client.cert": None, f"{TLS}.client.key": None}):
        line = _refused(tmp_path, capsys, tls_cluster[0])
    assert "is a TLS address but Dask's configuration names no certificates" in line
    assert "DASK_DISTRIBUTED__COMM__TLS__CA_FILE" in line and f"{TLS}.client.cert" in line


def test_certificates_of_another_ca_are_refused_in_one_line(tls_cluster, tmp_path, capsys):
    address, ours, theirs, _ = tls_cluster
    # the client trusts another CA: the scheduler's certificate is not trusted
    with dask.config.set(_settings(theirs)):
        line = _refused(tmp_path / "a", capsys, address)
    assert "its TLS certificate is not trusted by distributed.comm.tls.ca-file" in line
    # the client trusts the cluster's CA but shows a certificate of another: the scheduler refuses it
    with dask.config.set({**_settings(theirs), f"{TLS}.ca-file": str(ours["ca"])}):
        line = _refused(tmp_path / "b", capsys, address)
    assert "the TLS handshake failed" in line and "scheduler trusts" in line
    # a certificate file that is not there
    with dask.config.set({**_settings(ours), f"{TLS}.client.cert": str(tmp_path / "missing.pem")}):
        line = _refused(tmp_path / "c", capsys, address)
    assert f"Dask's {TLS}.client.cert names '{tmp_path / 'missing.pem'}', not a file" in line
    # a file that holds no certificate
    (tmp_path / "empty.pem").write_text("")
    with dask.config.set({**_settings(ours), f"{TLS}.client.cert": str(tmp_path / "empty.pem")}):
        line = _refused(tmp_path / "d", capsys, address)
    assert f"Dask's TLS configuration ({TLS}.ca-file" in line


def test_a_tls_client_at_a_listener_without_tls_is_told_so(tls_cluster, tmp_path, capsys):
    listener = _Listener(b"SSH-2.0-OpenSSH_9.2\r\n")
    try:
        with dask.config.set(_settings(tls_cluster[1])):
            line = _refused(tmp_path, capsys, listener.address.replace("tcp://", "tls://"))
    finally:
        listener.close()
    assert "the listener does not speak TLS" in line and "tcp://HOST:PORT" in line


def test_a_tls_scheduler_lost_mid_sweep_keeps_the_solves_and_exits_6(certificates, tmp_path):
    ours, _ = certificates
    with _started_cluster(tmp_path, ours) as (address, scheduler, _):
        command = _sweep_command(tmp_path, address, SWEEP.replace("count: 3", "count: 200"))
        sweep = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_environment(ours)
        )
        log = tmp_path / "out" / "solves.jsonl"
        deadline = time.monotonic() + 60
        while _lines(log) < 5 and time.monotonic() < deadline and sweep.poll() is None:
            time.sleep(0.02)
        scheduler.kill()
        _, err = sweep.communicate(timeout=60)
    finished = _lines(log)
    assert 5 <= finished < 400, "the kill came too late to test anything"
    # the scheduler's port is looked at under TLS too (it ended in Dask's own error before)
    assert sweep.returncode == 6, err
    assert len(err.strip().splitlines()) == 1 and "was lost after" in err and str(log) in err
