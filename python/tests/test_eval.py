"""`vfrcas.eval`: the evaluation from Python, its shards merged exactly, and the shards run as
tasks on a local Dask cluster of two workers."""

import os

import pytest

import vfrcas

# a small evaluation: the default model, three configurations
CONFIG = {
    "seed": 7,
    "encounters": 120,
    "configuration": [
        {"name": "unequipped"},
        {"name": "autonomous", "ownship_equipped": True},
        {"name": "remote_pilot_5s", "ownship_equipped": True, "response_delay_s": 5.0},
    ],
}


def without_meta(report):
    r = dict(report)
    r.pop("meta", None)
    return r


def test_a_run_reports_every_configuration():
    r = vfrcas.eval(CONFIG, threads=2)
    names = [c["name"] for c in r["configurations"]]
    assert names == ["unequipped", "autonomous", "remote_pilot_5s"]
    assert all(c["encounters"] == 120 for c in r["configurations"])
    # the unequipped reference has its NMACs, the equipped ownship fewer
    un, auto = r["configurations"][0], r["configurations"][1]
    assert un["nmac_count"] > 0
    assert auto["nmac_count"] < un["nmac_count"]
    assert "unequipped" in vfrcas.report_table(r)


def test_threads_and_toml_give_the_same_report():
    toml = """seed = 7
encounters = 120
[[configuration]]
name = "unequipped"
[[configuration]]
name = "autonomous"
ownship_equipped = true
[[configuration]]
name = "remote_pilot_5s"
ownship_equipped = true
response_delay_s = 5.0
"""
    a = vfrcas.eval(CONFIG, threads=1)
    b = vfrcas.eval(toml, threads=2)
    assert without_meta(a) == without_meta(b)


def test_shards_merge_to_the_one_process_report():
    whole = vfrcas.eval(CONFIG, threads=2)
    shards = [vfrcas.eval(CONFIG, shard=(k, 3), threads=1) for k in (1, 2, 3)]
    merged = vfrcas.merge_reports(shards)
    assert without_meta(merged) == without_meta(whole)


@pytest.mark.parametrize(
    "kwargs, message",
    [({"shard": (4, 3)}, "shard"), ({"config": {"encounters": 10, "sede": 1}}, "sede")],
)
def test_bad_evaluations_say_why(kwargs, message):
    with pytest.raises(ValueError, match=message):
        vfrcas.eval(**kwargs)


def test_dask_runs_the_shards_on_two_workers():
    """The shards of one evaluation as tasks on Dask's distributed scheduler (a local cluster of
    two worker processes), merged: identical to the one-process report."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        if os.environ.get("VFRCAS_REQUIRE_CLIENTS"):
            pytest.fail("dask[distributed] is not installed")
        pytest.skip("dask[distributed] is not installed")
    whole = vfrcas.eval(CONFIG, threads=2)
    n = 4

    def shard(k, n):
        from dask.distributed import get_worker

        return get_worker().address, vfrcas.eval(CONFIG, shard=(k, n), threads=1)

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        workers = sorted(client.scheduler_info()["workers"])
        assert len(workers) == 2
        # shard k on worker k mod 2: both run shards
        futures = [client.submit(shard, k, n, workers=[workers[k % 2]], pure=False)
                   for k in range(1, n + 1)]
        done = client.gather(futures)
    assert {w for w, _ in done} == set(workers)
    shards = [r for _, r in done]
    merged = vfrcas.merge_reports(shards)
    assert without_meta(merged) == without_meta(whole)
    assert sum(s["configurations"][0]["encounters"] for s in shards) == 120
