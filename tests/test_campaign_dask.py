"""A campaign on a real Dask cluster: a scheduler and two worker processes on loopback
(distributed's LocalCluster with processes), reached through `--scheduler tcp://127.0.0.1:PORT`
as a user would, gives the same per-run results as the local process pool."""
from __future__ import annotations

import json

import pytest

from emc.campaign import runs
from emc.campaign.runs import simulated
from emc.campaign.__main__ import main, run_campaign

distributed = pytest.importorskip("distributed")

def test_a_campaign_on_a_dask_cluster_matches_the_process_pool(tmp_path):
    specs = runs.plan(2, 1, [], seed=3)
    pool = run_campaign(specs, tmp_path / "pool", workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  scheduler_port=0, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        code = main(["--escape", "2", "--hospital", "1", "--seed", "3", "--scheduler", address,
                     "--out", str(tmp_path / "dask"), "--no-progress"])
        with distributed.Client(address) as client:   # the runs were done by the cluster's workers
            assert len(client.scheduler_info()["workers"]) == 2
    on_dask = [json.loads((tmp_path / "dask" / "runs" / f"{s.run}.json").read_text()) for s in specs]
    assert [simulated(r) for r in on_dask] == [simulated(r) for r in pool]
    assert code == (0 if all(r["success"] for r in pool) else 1)
    assert (tmp_path / "dask" / "summary.md").is_file()
