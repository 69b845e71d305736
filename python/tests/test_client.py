"""glory.Client against a real glory-server started here (the binary cargo builds): a table
computed as a job the client follows, the same table as a local build, fetched by id, and the
errors of a server that is not there."""

import os
import socket
import subprocess
import time
import urllib.request

import numpy as np
import pytest

import glory

REQUEST = dict(distribution="gamma:reff_um=4,veff=0.1", wavelengths_nm="500,600",
               angles_deg="170:180:11", tolerance=1e-2)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(glory_server_bin, tmp_path_factory):
    port = free_port()
    store = tmp_path_factory.mktemp("store")
    env = dict(os.environ)
    env.update(
        # Every table becomes a job (nothing is computed inside the POST), so that the client
        # follows one.
        GLORY_INLINE_SECONDS="0",
        GLORY_WORKERS="1",
        GLORY_SHUTDOWN_GRACE_S="1",
    )
    env.pop("GLORY_AUTH_TOKEN", None)
    proc = subprocess.Popen(
        [glory_server_bin, "--listen", f"127.0.0.1:{port}", "--store", str(store)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(600):
            if proc.poll() is not None:
                pytest.fail(f"glory-server exited: {proc.stderr.read().decode()[-2000:]}")
            try:
                with urllib.request.urlopen(url + "/healthz", timeout=1) as r:
                    if r.status == 200:
                        break
            except OSError:
                time.sleep(0.05)
        else:
            pytest.fail("glory-server did not answer /healthz within 30 s")
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def metric(url, name):
    with urllib.request.urlopen(url + "/metrics", timeout=5) as r:
        text = r.read().decode()
    return sum(float(line.split()[-1]) for line in text.splitlines()
               if line.startswith(name) and not line.startswith("#"))


def test_a_table_from_the_server_follows_its_job(server, cache_dir):
    fractions = []
    client = glory.Client(server, cache=cache_dir)
    t = client.table(**REQUEST, progress=fractions.append)
    assert t.origin == "server"
    here = glory.build_table(**REQUEST, cache=False)
    assert t.id == here.id and t.to_bytes() == here.to_bytes()
    np.testing.assert_array_equal(t.p11, here.p11)
    assert fractions, "the job's progress reaches the callback"
    # Again: from the local cache this time.
    assert client.table(**REQUEST).origin == "cache"
    # By id, without the cache: from the server's store.
    by_id = glory.Client(server, cache=False).table(id=t.id)
    assert by_id.origin == "server" and by_id.to_bytes() == t.to_bytes()


def test_server_errors(server, tmp_path):
    with pytest.raises(glory.InvalidInputError, match="^url: "):
        glory.Client("ftp://nowhere")
    with pytest.raises(glory.InvalidInputError, match="^tolerance: "):
        glory.Client(server, cache=False).table(**{**REQUEST, "tolerance": 5.0})
    with pytest.raises(glory.ServerError, match="404"):
        glory.Client(server, cache=False).table(id="0" * 64)
    closed = f"http://127.0.0.1:{free_port()}"
    with pytest.raises(glory.ServerError, match="cannot reach the server"):
        glory.Client(closed, cache=False).table(**REQUEST)
