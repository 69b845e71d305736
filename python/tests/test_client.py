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


def test_a_family_from_the_server_is_a_manifest_whose_members_are_tables(server):
    fractions = []
    client = glory.Client(server, cache=False)
    grid = dict(wavelengths_nm="500,600", angles_deg="170:180:11", tolerance=1e-2)
    m = client.family((3, 5), **grid, veff=[0.1], interpolation_tolerance=0.05,
                      progress=fractions.append)
    assert m["format"] == "glory-family/1" and len(m["id"]) == 64
    assert m["reff_range_um"] == [3.0, 5.0]
    (row,) = m["rows"]
    assert row["veff"] == 0.1
    r = row["reff_um"]
    assert r[0] == 3.0 and r[-1] == 5.0 and r == sorted(r) and len(r) >= 3
    assert len(row["member_ids"]) == len(r)
    assert 0.0 <= row["worst_accepted_error"] <= 0.05
    assert fractions, "the family's job reaches the callback"
    # Each member is the single table of its r_eff, as the server stores it and as it is built here.
    for reff, member in zip(r, row["member_ids"]):
        spec = dict(distribution=f"gamma:reff_um={reff},veff=0.1", **grid)
        assert glory.table_id(**spec) == member
    first = client.table(id=row["member_ids"][1])
    here = glory.build_table(distribution=f"gamma:reff_um={r[1]},veff=0.1", **grid, cache=False)
    assert first.to_bytes() == here.to_bytes()
    # The same family again: the same manifest, the stored one.
    assert client.family("3:5", **grid, veff=0.1, interpolation_tolerance=0.05) == m


def test_a_bad_family_is_refused_before_anything_is_sent(server):
    client = glory.Client(server, cache=False)
    with pytest.raises(glory.InvalidInputError, match="interpolation_tolerance"):
        client.family((3, 5), "500", "170:180:11", interpolation_tolerance=5.0)
    with pytest.raises(glory.InvalidInputError, match="reff_um"):
        client.family((5, 3), "500", "170:180:11")
